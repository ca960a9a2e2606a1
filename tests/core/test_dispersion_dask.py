"""The dispersion on Dask distributed: a LocalCluster of 1 and 2 worker processes, and a real
`dask scheduler` with two `dask worker` processes on 127.0.0.1 (separate processes, as a user
starts them), one of which is killed mid-run; every result equal to the in-process run.
An unreachable scheduler: one line, exit code 1."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from reentry_gms.cli import main
from reentry_gms.dispersion.config import load_config
from reentry_gms.dispersion.run import QUIET_DASK, local_cluster, run_dispersion
from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
from reentry_gms.paths import config_dir, default_trajectory
from reentry_gms.stability.model import StabilityModel

SRC = Path(__file__).resolve().parents[2] / "src"
CONFIG = config_dir() / "dispersions" / "ghame_aero_mass.yaml"
N_DRAWS = 24


@pytest.fixture(scope="module")
def short():
    entry = load_trajectory(default_trajectory())
    return Trajectory({k: v[::10].copy() for k, v in entry.data.items()}, entry.reference_length)


@pytest.fixture(scope="module")
def config():
    return load_config(CONFIG, StabilityModel.default().vehicle)


@pytest.fixture(scope="module")
def reference(short, config):
    return run_dispersion(short, config, N_DRAWS, seed=9, chunk_size=24, workers=0)


def _assert_equal(a, b):
    assert np.array_equal(a.values, b.values)
    assert a.p is None and b.p is None  # only the histograms were gathered
    assert np.array_equal(a.p_hist.counts, b.p_hist.counts)
    assert np.array_equal(a.p_hist.below, b.p_hist.below)
    assert np.array_equal(a.p_hist.above, b.p_hist.above)
    assert np.array_equal(a.p_min, b.p_min) and np.array_equal(a.p_min_t, b.p_min_t)
    for k in a.level3_count:
        assert np.array_equal(a.level3_count[k], b.level3_count[k]), k
        assert np.array_equal(a.level3_fraction[k], b.level3_fraction[k]), k


@pytest.mark.parametrize("workers", [1, 2])
def test_local_cluster_equals_in_process(short, config, reference, workers):
    r = run_dispersion(short, config, N_DRAWS, seed=9, chunk_size=5, workers=workers)
    assert r.execution["engine"] == "dask LocalCluster" and r.execution["workers"] == workers
    _assert_equal(r, reference)


def _worker_settings() -> dict:
    import dask

    return {k: dask.config.get(k) for k in QUIET_DASK}


def _quiet(settings: dict) -> bool:
    from dask.utils import parse_timedelta

    def norm(v):
        return parse_timedelta(v) if isinstance(v, str) else v

    return {k: norm(v) for k, v in settings.items()} == {k: norm(v) for k, v in QUIET_DASK.items()}


def test_local_cluster_workers_run_without_the_dashboards_background_work():
    from distributed import Client

    cluster = local_cluster(2)
    try:
        with Client(cluster) as c:
            settings = c.run(_worker_settings)
    finally:
        cluster.close()
    assert len(settings) == 2 and all(_quiet(v) for v in settings.values()), settings


# docs/dispersion.md: the same settings for workers started by hand
QUIET_ENV = {
    "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
    "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL": "5s",
    "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s",
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    return env


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def test_external_scheduler_and_workers_with_a_worker_killed_mid_run(short, config, reference):
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    procs = [
        subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            env=_env(),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
    ]
    try:
        workers = [
            subprocess.Popen(
                [*dask, "worker", address, "--nthreads", "1", "--no-nanny", "--name", name]
                + ["--no-dashboard", "--host", "127.0.0.1"],
                env=_env() | QUIET_ENV,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            for name in ("w1", "w2")
        ]
        procs += workers
        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
            settings = c.run(_worker_settings)
        assert len(settings) == 2 and all(_quiet(v) for v in settings.values()), settings
        killed = []

        def kill_first_worker_after_the_first_chunk(_n):
            if not killed:
                workers[0].send_signal(signal.SIGKILL)
                killed.append(time.monotonic())

        r = run_dispersion(
            short,
            config,
            N_DRAWS,
            seed=9,
            chunk_size=2,
            scheduler=address,
            progress=kill_first_worker_after_the_first_chunk,
            connect_timeout=30,
        )
        assert killed and workers[0].wait(10) == -signal.SIGKILL
        assert r.execution["engine"] == f"dask scheduler {address}"
        assert r.execution["scheduler_address"] == address
        assert r.execution["dashboard"] is None  # started with --no-dashboard
        assert r.execution["workers"] == 2 and r.execution["tasks"] == N_DRAWS // 2
        _assert_equal(r, reference)
        assert workers[1].poll() is None  # the survivor did the rest
    finally:
        for p in reversed(procs):
            _stop(p)
        log = procs[0].stderr.read().decode(errors="replace") if procs[0].stderr else ""
        procs[0].stderr and procs[0].stderr.close()
    assert "Remove worker" in log or "remove worker" in log.lower(), log[-2000:]


def test_dashboard_address_is_printed_and_serves(short, config, tmp_path, capsys):
    import urllib.request

    seen = {}

    def connected(execution):
        seen.update(execution)
        with urllib.request.urlopen(execution["dashboard"], timeout=30) as page:
            seen["status"] = page.status

    run_dispersion(short, config, 2, chunk_size=2, workers=1, dashboard=True, connected=connected)
    assert seen["dashboard"].startswith("http://127.0.0.1:") and seen["status"] == 200
    assert seen["scheduler_address"].startswith("tcp://127.0.0.1:")

    code = main(
        ["dispersion", str(default_trajectory()), "--config", str(CONFIG), "--draws", "2"]
        + ["--out", str(tmp_path / "o"), "--workers", "1", "--no-progress"]
    )
    err = capsys.readouterr().err
    assert code == 0
    assert "Dask: dask LocalCluster at tcp://127.0.0.1:" in err
    assert "dashboard none (the scheduler serves none; --dashboard starts one)" in err


def test_unreachable_scheduler_is_one_line_exit_1(tmp_path, capsys):
    port = _free_port()  # nothing listens there
    code = main(
        ["dispersion", str(default_trajectory()), "--config", str(CONFIG), "--draws", "2"]
        + ["--out", str(tmp_path / "o"), "--scheduler", f"tcp://127.0.0.1:{port}"]
        + ["--connect-timeout", "2", "--no-progress"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert len(err.splitlines()) == 1 and f"tcp://127.0.0.1:{port}" in err, err
    assert not (tmp_path / "o").exists()
