# Reentry stability advisory: one entry point for set-up, the demo, tests, benchmarks and lint.
SHELL := /bin/bash
.ONESHELL:
.SHELLFLAGS := -eu -o pipefail -c
ROOT := $(CURDIR)
VENV := $(ROOT)/.venv
ENV := set +u; source $(ROOT)/scripts/env.sh; set -u
# Every node, recorder and CLI is a new Python process that imports ~100 of our modules. Where
# PYTHONDONTWRITEBYTECODE is set (as in the image this project is built and tested on) nothing
# caches their bytecode, and each process compiles them again: ~0.45 CPU-s per process. So
# run/test/bench write it first (compileall writes regardless of that variable; ~0.2 s when up
# to date).
BYTECODE := python -m compileall -q -j 0 $(ROOT)/src $(ROOT)/ros_ws/src >/dev/null
STAMP := $(VENV)/.reentry-setup.pip
SETUP_INPUTS := requirements/lock.txt pyproject.toml scripts/setup.sh scripts/build_ws.sh scripts/build_ros2_cli.sh $(shell find ros_ws/src -type f -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: setup run test test-core test-ros bench lint format clean

# make setup: idempotent; everything the suite needs from this repository alone.
setup: ros_ws/install/.setup-done
ros_ws/install/.setup-done: $(SETUP_INPUTS)
	bash scripts/setup.sh
	touch $@

# make run: the whole entry on embedded defaults (launcher: all nodes as separate processes).
run: setup
	$(ENV)
	$(BYTECODE)
	reentry-advisory launch $(RUN_ARGS)

# make test: pytest over tests/ (core unit tests and ROS integration tests). Exit 5 (no tests) fails.
# Two pytest-xdist workers, a test file each at a time: the ROS tests spend much of their time
# waiting on their processes, the core tests fill the other core (each worker has its own ROS
# domains, tests/ros/harness.py). PYTEST_PARALLEL= runs everything in one process. Tests marked
# `alone` (headless Chromium) run after that, in one process with nothing beside them: beside a
# second worker, Chromium's software rendering took 200-411 s (CI: no frame within 400 s), alone
# ~90 s.
PYTEST_PARALLEL ?= -n 2 --dist loadfile
test: setup
	$(ENV)
	$(BYTECODE)
	cd $(ROOT)
	if [ -n "$(PYTEST_PARALLEL)" ]; then
	  rc=0; python -m pytest $(PYTEST_PARALLEL) -m "not alone" $(PYTEST_ARGS) || rc=$$?
	  solo=0; python -m pytest -m alone $(PYTEST_ARGS) || solo=$$?
	  if [ $$rc -eq 5 ]; then rc=$$solo; elif [ $$solo -ne 5 ] && [ $$rc -eq 0 ]; then rc=$$solo; fi
	else
	  rc=0; python -m pytest $(PYTEST_ARGS) || rc=$$?
	fi
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi
	exit $$rc

test-core: setup
	$(ENV)
	$(BYTECODE)
	python -m pytest tests/core $(PYTEST_ARGS)

test-ros: setup
	$(ENV)
	$(BYTECODE)
	python -m pytest tests/ros $(PYTEST_ARGS)

# make bench: the benchmark suite (not part of make test) -> bench/out/results.json
bench: setup
	$(ENV)
	$(BYTECODE)
	python bench/run.py $(BENCH_ARGS)

lint: setup
	$(VENV)/bin/ruff check src tests bench ros_ws/src
	$(VENV)/bin/ruff format --check src tests bench ros_ws/src

format: setup
	$(VENV)/bin/ruff format src tests bench ros_ws/src
	$(VENV)/bin/ruff check --fix src tests bench ros_ws/src

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log ros_tools bench/out
