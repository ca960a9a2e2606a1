"""`replay` and transient-local topics.

What was found: replay republished only the last recorded message of each transient-local topic
(86 of 2,920 messages of /diagnostics and /rosout dropped without a word). A real bag (BagWriter)
holds 400 /rosout lines, 150 /diagnostics arrays and 2 plans, all offered transient-local, beside
a timed stream of 100 states; `reentry-advisory replay` runs as a user runs it, the test reads
with transient-local readers over real DDS and counts per topic: recorded = republished =
received, in order.
"""

from __future__ import annotations

import subprocess

import numpy as np

from tests.ros.harness import ROOT, ros_env

N_ROSOUT, N_DIAG, N_PLAN, N_STATES = 400, 150, 2, 100


def _bag(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rcl_interfaces.msg import Log
    from rclpy.serialization import serialize_message
    from reentry_advisory.bag import mcap_bag
    from reentry_advisory.ros.conversions import plan_msg
    from reentry_msgs.msg import FlightState

    from reentry_gms.io.trajectory_file import COLUMNS, Trajectory

    bag = tmp_path / "latched"
    w = mcap_bag.BagWriter(bag)
    latched = [mcap_bag.qos(depth=1000, transient_local=True)]
    w.add_topic("/rosout", "rcl_interfaces/msg/Log", latched)
    w.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", latched)
    w.add_topic("/reentry/plan", "reentry_msgs/msg/TrajectoryPlan", latched)
    w.add_topic("/reentry/flight_state", "reentry_msgs/msg/FlightState", [mcap_bag.qos(depth=1000)])
    t0 = 10**9
    tt = np.linspace(0.0, 5.0, 6)
    for k in range(N_PLAN):
        plan = plan_msg(Trajectory({c: tt + k for c in COLUMNS}, 71.14), source=f"plan-{k}")
        w.write("/reentry/plan", serialize_message(plan), t0 + k)
    for k in range(N_ROSOUT):
        log = Log(name="recorded_node", msg=f"line {k}", level=20)
        w.write("/rosout", serialize_message(log), t0 + 10 + k * 1_000_000)
    for k in range(N_DIAG):
        arr = DiagnosticArray(status=[DiagnosticStatus(name="recorded", message=f"d {k}")])
        w.write("/diagnostics", serialize_message(arr), t0 + 20 + k * 2_000_000)
    for k in range(N_STATES):
        fs = FlightState(sequence=k, mission_time=0.2 * k)
        w.write("/reentry/flight_state", serialize_message(fs), t0 + 30 + k * 3_000_000)
    w.close()
    return bag


def test_replay_republishes_every_message_of_transient_local_topics(ros, domain_id, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rcl_interfaces.msg import Log
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState, TrajectoryPlan

    bag = _bag(tmp_path)
    latched = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=5000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    got: dict[str, list] = {"/rosout": [], "/diagnostics": [], "/reentry/plan": [], "states": []}
    n = ros.node
    n.create_subscription(
        Log, "/rosout", lambda m: m.name == "recorded_node" and got["/rosout"].append(m.msg),
        latched,
    )  # fmt: skip
    n.create_subscription(
        DiagnosticArray, "/diagnostics",
        lambda m: got["/diagnostics"].extend(s.message for s in m.status if s.name == "recorded"),
        latched,
    )  # fmt: skip
    n.create_subscription(
        TrajectoryPlan, "/reentry/plan", lambda m: got["/reentry/plan"].append(m.source), latched
    )
    n.create_subscription(
        FlightState, "/reentry/flight_state", lambda m: got["states"].append(m.sequence), qos.STREAM
    )
    p = subprocess.Popen(
        [str(ROOT / "bin" / "reentry-advisory"), "replay", str(bag), "--rate", "5",
         "--wait-for-subscribers", "1"],
        env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        ok = ros.spin_until(
            lambda: (
                len(got["states"]) >= N_STATES
                and len(got["/rosout"]) >= N_ROSOUT
                and len(got["/diagnostics"]) >= N_DIAG
            ),
            timeout=60,
        )
        out = p.communicate(timeout=30)[0]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    counts = {t: len(v) for t, v in got.items()}
    print(f"recorded /rosout {N_ROSOUT}, /diagnostics {N_DIAG}, plan {N_PLAN}, states "
          f"{N_STATES}; received {counts}")  # fmt: skip
    assert ok and p.returncode == 0, (counts, out)
    assert got["/rosout"] == [f"line {k}" for k in range(N_ROSOUT)]
    assert got["/diagnostics"] == [f"d {k}" for k in range(N_DIAG)]
    assert got["/reentry/plan"] == [f"plan-{k}" for k in range(N_PLAN)]
    assert got["states"] == list(range(N_STATES))
    assert f"/rosout {N_ROSOUT}" in out and f"/diagnostics {N_DIAG}" in out, out
