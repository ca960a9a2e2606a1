"""Warm standby: a node process started ahead, prepared, and promoted at once when the node dies.

A cold restart of gms_analyzer pays Python's imports, the stability model (the USSA76 splines,
the aero deck and its extension) and a new DDS participant's discovery before it answers: 18.2 s
of mission time at 1x under load ~14 (tests/ros/test_launcher_faults.py). The launcher therefore
keeps one spare process per restartable node (a launch action like the node's), started with
``REENTRY_STANDBY=1`` in its environment. ``run_node`` then, after ``rclpy.init``:

1. prepares (``factory.prepare()``: for the analyzer and the monitor every StabilityModel
   variant, built and evaluated once, kept in this module's cache);
2. creates a hidden node ``_<name>_standby`` (leading underscore: not listed by ``ros2 node
   list``; no parameters, services, rosout or /clock) so that this process' DDS participant is
   created and discovered now, not after the kill; it has no topics, publishes nothing and is
   never spun, so waiting costs no CPU;
3. prints ``standby: ready`` and waits for a signal: ``PROMOTE_SIGNAL`` (SIGUSR1, sent through
   launch's SignalProcess: the node of the real name is created in the same, already discovered
   participant, then the hidden node is destroyed) or SIGINT/SIGTERM (retired, or the launch
   process died: exit 0).
"""

from __future__ import annotations

import os
import signal
import time

STANDBY_ENV = "REENTRY_STANDBY"
READY_TEXT = "standby: ready"
PROMOTE_SIGNAL = signal.SIGUSR1
POLL_S = 0.02  # [s] between looks at the signals received (a sleep: no CPU while waiting)

_MODELS: dict = {}
_RECEIVED: list[int] = []  # signals a spare received, from its first import on
_DEFAULTS: dict = {}  # the handlers before catch_early_signals


def catch_early_signals() -> None:
    """Record SIGINT/SIGTERM/PROMOTE_SIGNAL from the package's import on (reentry_advisory's
    __init__ calls this in a spare). A run that ends while its spares still import the node's
    modules signals them then; under the default handler they would die with -SIGINT instead
    of retiring with 0."""
    for sig in (PROMOTE_SIGNAL, signal.SIGINT, signal.SIGTERM):
        _DEFAULTS.setdefault(sig, signal.signal(sig, lambda num, _f: _RECEIVED.append(num)))


def requested() -> bool:
    """True if this process was started as a standby (the variable is not inherited further)."""
    return os.environ.pop(STANDBY_ENV, "") == "1"


def stability_model(name: str):
    """``StabilityModel.default(model=name)``, built once per process."""
    if name not in _MODELS:
        from reentry_gms.stability.model import StabilityModel

        _MODELS[name] = StabilityModel.default(model=name)
    return _MODELS[name]


def prepare_stability_models() -> None:
    """Build every model variant and evaluate one state of the embedded entry with each (the
    first evaluation builds lazily what the later ones reuse): whichever ``model`` parameter
    the promoted node reads, its model is ready."""
    from reentry_gms.advisory.evaluation import evaluate_samples
    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import advisory_trajectory
    from reentry_gms.stability.model import MODELS

    traj = load_trajectory(advisory_trajectory())
    sample = traj.at(float(traj.t[len(traj.t) // 4]))
    for name in MODELS:
        evaluate_samples(stability_model(name), [sample], [traj.reference_length])


def standby_node_name(name: str) -> str:
    """The hidden node a standby of ``name`` shows in the graph while it waits."""
    return f"_{name}_standby"


def hold(name: str, prepare=None):
    """Prepare, join the DDS graph hidden, and wait for the launcher's go line.

    Returns the hidden node (destroy it once the real node exists: the participant lives while
    the context has a node) or None if retired (SIGINT or SIGTERM)."""
    import rclpy

    received = _RECEIVED  # what arrived since the package's import
    waited = (PROMOTE_SIGNAL, signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.signal(sig, lambda num, _f: received.append(num)) for sig in waited}
    previous.update(_DEFAULTS)  # restore what was there before the early handlers
    try:
        t0 = time.monotonic()
        if prepare is not None and not received:
            prepare()
        hidden = rclpy.create_node(
            standby_node_name(name),
            use_global_arguments=False,  # no parameters of the real node, no use_sim_time
            enable_rosout=False,
            start_parameter_services=False,
        )
        print(
            f"[{name}] {READY_TEXT} (pid {os.getpid()}, prepared in "
            f"{time.monotonic() - t0:.1f} s); waiting for the launcher's signal",
            flush=True,
        )
        # A Python handler runs in the main thread whichever thread the kernel delivered the
        # signal to (DDS threads included), so a sleep loop sees it; signal.pause would not.
        while not received:
            time.sleep(POLL_S)
    finally:
        # A retired spare keeps its handlers to the end: the launch's stop may signal it twice
        # (SIGINT, then again), and the second, under the default handler, would end it with
        # -SIGINT instead of 0 (a spare still preparing when the run ends sees both).
        if not received or received[0] == PROMOTE_SIGNAL:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    if received[0] != PROMOTE_SIGNAL:
        hidden.destroy_node()
        return None
    print(f"[{name}] standby: promoted", flush=True)
    return hidden
