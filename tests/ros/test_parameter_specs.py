"""Each node's parameters are written once (``PARAMETERS``: default, description, range,
read-only, choices); config/advisory.yaml and the launch arguments are checked against them
(they had drifted: predictor_dt_s allowed up to 3600 s by its descriptor but 60 s by the
start-up check; the player's rate_hz was 10 in code and 5 in the params file; rerun_recorder
and bag_replay declared parameters without descriptors)."""

from __future__ import annotations

import importlib
import re

import pytest
import yaml

from tests.ros.harness import ROOT

NODES = (
    "trajectory_player",
    "gms_analyzer",
    "hq_monitor",
    "mcap_recorder",
    "rerun_recorder",
    "bag_replay",
    "foxglove_bridge",
)
# Where the params file deliberately differs from a node's own default (docs/nodes.md): make run
# plays at 100x; a player started by hand plays at 1x.
PARAMS_FILE_DIFFERS = {("trajectory_player", "real_time_factor"): (1.0, 100.0)}
FILE_ONLY = {"use_sim_time", "strict_parameters"}  # declared by rclpy / run.py for every node


def _specs(node: str) -> dict:
    package = "recorders" if node.endswith("_recorder") else "nodes"
    return importlib.import_module(f"reentry_advisory.{package}.{node}").PARAMETERS


@pytest.mark.parametrize("node", NODES)
def test_every_parameter_has_one_spec_whose_default_it_satisfies(node):
    from reentry_advisory.ros.parameters import Spec

    specs = _specs(node)
    assert specs
    for name, spec in specs.items():
        assert isinstance(spec, Spec), name
        assert spec.description.strip(), f"{node}.{name}: no description"
        spec.check(name, spec.default)  # the default is in its own range and choices
        if spec.range is not None:
            assert isinstance(spec.default, int | float), f"{node}.{name}: range on a non-number"
            d = spec.descriptor()
            assert d.floating_point_range or d.integer_range, f"{node}.{name}"
        if spec.choices:
            assert spec.descriptor().additional_constraints == " | ".join(spec.choices)


UNIT = re.compile(r"^\[[^\]]+\] ")  # a description starts with its unit: "[s wall] ..."


@pytest.mark.parametrize("node", NODES)
def test_every_numeric_parameter_has_a_range_and_a_unit(node):
    """ros2 param describe shows a unit and a range for every number (window_past_s,
    window_future_s, window_step_s had no range; diagnostics_period_s said only "[s wall]")."""
    missing = []
    for name, spec in _specs(node).items():
        if isinstance(spec.default, int | float) and not isinstance(spec.default, bool):
            if spec.range is None:
                missing.append(f"{node}.{name}: no range")
            if not UNIT.match(spec.description):
                missing.append(f"{node}.{name}: no leading [unit] in {spec.description!r}")
            elif not spec.description[UNIT.match(spec.description).end() :].strip():
                missing.append(f"{node}.{name}: a unit and nothing else")
    assert not missing, missing


def test_diagnostics_period_is_one_spec_with_the_bounds_the_node_checks():
    from reentry_advisory.ros import diagnostics
    from reentry_advisory.ros.parameters import DIAGNOSTICS_PERIOD

    assert DIAGNOSTICS_PERIOD.range == (diagnostics.MIN_PERIOD_S, diagnostics.MAX_PERIOD_S)
    for node in NODES:
        spec = _specs(node).get("diagnostics_period_s")
        assert spec is None or spec is DIAGNOSTICS_PERIOD, node


def test_params_file_gives_only_declared_parameters_within_their_specs():
    from reentry_advisory.ros.parameters import _coerce

    doc = yaml.safe_load((ROOT / "config" / "advisory.yaml").read_text())
    seen = set()
    for section, body in doc.items():
        node = section.removeprefix("/**/")
        assert node in NODES, section
        specs = _specs(node)
        for name, value in body["ros__parameters"].items():
            if name in FILE_ONLY:
                continue
            assert name in specs, f"{section}: {name} is declared by no spec"
            spec = specs[name]
            spec.check(name, _coerce(name, value, spec.default))
            default, given = PARAMS_FILE_DIFFERS.get((node, name), (spec.default, spec.default))
            assert spec.default == default and value == given, (
                f"{section}: {name}: params file {value!r}, node default {spec.default!r}"
            )
            seen.add((node, name))
    assert ("trajectory_player", "rate_hz") in seen and ("gms_analyzer", "predictor_dt_s") in seen


def test_launch_arguments_have_the_players_ranges():
    from reentry_advisory.supervisor.launch_arguments import ARGUMENTS

    player = _specs("trajectory_player")
    assert ARGUMENTS["rtf"][2] == player["real_time_factor"].range
    assert ARGUMENTS["rate"][2] == player["rate_hz"].range


def test_a_value_outside_its_spec_is_one_line_naming_it():
    from reentry_advisory.ros.parameters import Spec

    from reentry_gms.errors import InputError

    with pytest.raises(
        InputError, match=r"parameter predictor_dt_s 61.0: must be in \[0.001, 60\]"
    ):
        _specs("gms_analyzer")["predictor_dt_s"].check("predictor_dt_s", 61.0)
    with pytest.raises(InputError, match="parameter compression: 'gzip' is not one of zstd, lz4"):
        _specs("mcap_recorder")["compression"].check("compression", "gzip")
    assert Spec(1.0, "x", (0.0, 2.0)).check("x", 2.0) == 2.0  # inclusive


@pytest.mark.parametrize("node", NODES)
@pytest.mark.parametrize("flag", [["--help"], ["--ros-args", "--help"]])
def test_help_lists_every_parameter_and_exits_0_without_starting(node, flag):
    """`ros2 run reentry_advisory NODE --help` (and `--ros-args --help`, which rclpy refused with
    an UnknownROSArgsError traceback): the node's parameters with their defaults and ranges,
    exit 0, no node started."""
    import subprocess

    exe = ROOT / "ros_ws" / "install" / "reentry_advisory" / "lib" / "reentry_advisory" / node
    p = subprocess.run([str(exe), *flag], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Traceback" not in p.stderr and p.stdout.startswith(
        f"usage: ros2 run reentry_advisory {node}"
    )
    for name, spec in _specs(node).items():
        line = next(ln for ln in p.stdout.splitlines() if ln.startswith(f"  {name}: "))
        assert spec.description in line and f"default {spec.default!r}" in line, line
        if spec.range is not None:
            assert f"range {spec.range[0]:g}..{spec.range[1]:g}" in line, line
