"""A run has an identity.

2. Two suites started with default settings (both ROS_DOMAIN_ID 42 from scripts/env.sh)
   cross-talked: suite A answered 1 of its own 351 states and 351 of B's. Now the second launch
   on a domain refuses with one line and exit 2 (domain_lock.py), and the first completes.
3. Any local publisher could replace the latched plan (alpha +10 deg re-analysed without a word;
   times +1000 s left the cockpit dark). Now a plan from another writer than the run's player,
   of another run, or whose digest does not match its arrays is refused and counted.
6. The accounting compared counts: 55,341 foreign states 1 s ahead of the player balanced the
   table. Now every message carries (run id, sequence): foreign ones are counted per topic and
   never answered or recorded, and the table counts the bag by identity.

Real launches (reentry-advisory launch), real DDS, counts asserted.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter

import numpy as np

from tests.ros.harness import ROOT
from tests.ros.test_run_accounting import (
    _launch_cmd,
    _node_pid,
    _rows,
    _start_launch,
    _summary,
    _wait_output,
)

WINDOW = ("--start-time", "300", "--end-time", "370", "--rtf", "5")  # 351 states, ~14 s
STATES = 351
ANSWERS = ("/reentry/stability", "/reentry/modes", "/reentry/handling_qualities")


def _finish(p: subprocess.Popen, lines: list[str], timeout: float = 600) -> str:
    try:
        rest, _ = p.communicate(timeout=timeout)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    return "".join(lines) + rest


def _bag_identities(out) -> dict[str, Counter]:
    """(run id, sequence) per topic, read from the bag by the test itself."""
    import reentry_msgs.msg as msgs
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag

    types = {
        "/reentry/flight_state": msgs.FlightState,
        "/reentry/stability": msgs.StabilityAdvisory,
        "/reentry/modes": msgs.ModalState,
        "/reentry/handling_qualities": msgs.HandlingQualities,
        "/reentry/plan": msgs.TrajectoryPlan,
    }
    bag = open_bag(out / "reentry_advisory")
    ids: dict[str, Counter] = {t: Counter() for t in types}
    for m in bag.messages(list(types)):
        msg = deserialize_message(m.data, types[m.topic])
        ids[m.topic][(msg.run_id, getattr(msg, "sequence", -1))] += 1
    return ids


def _run_id(text: str) -> str:
    line = next(ln for ln in text.splitlines() if ln.startswith("launch: ROS_DOMAIN_ID="))
    return line.split(", run ")[1].split(",")[0]


def _assert_own_run_complete(out, text: str) -> dict:
    doc = _summary(out)
    rows = _rows(doc)
    run_id = _run_id(text)
    assert doc["run_id"] == run_id
    ids = _bag_identities(out)
    for topic in ("/reentry/flight_state", *ANSWERS):
        row = rows[topic]
        assert row["published"] == STATES and row["bag"] == STATES, row
        own = {seq for (rid, seq) in ids[topic] if rid == run_id}
        assert own == set(range(STATES)), (topic, len(own))
        assert {rid for rid, _ in ids[topic]} == {run_id}, topic  # nothing foreign recorded
    assert rows["/reentry/flight_state"]["analyzer"] == STATES
    assert rows["/reentry/modes"]["monitor"] == STATES
    return doc


# ---- case 2: two default launches ------------------------------------------------------------


def test_a_second_default_launch_on_the_domain_refuses_and_the_first_completes(domain_id, tmp_path):
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}  # both as scripts/env.sh leaves them
    out_a, out_b = tmp_path / "a", tmp_path / "b"
    a = subprocess.Popen(
        _launch_cmd(out_a, None, *WINDOW, "--no-standby"),
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    lines: list[str] = []
    try:
        _wait_output(a, "launch: ROS_DOMAIN_ID=", lines, 300)
        b = subprocess.run(
            _launch_cmd(out_b, None, "--start-time", "1300", "--end-time", "1370", "--rtf", "5"),
            cwd=ROOT, env=env, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
    finally:
        text = _finish(a, lines)
    err = b.stderr.strip().splitlines()
    print(f"second launch: exit {b.returncode}: {err}")
    assert b.returncode == 2, (b.stdout, b.stderr)
    assert len(err) == 1 and f"ROS_DOMAIN_ID={domain_id} is in use" in err[0], b.stderr
    assert "Traceback" not in b.stderr + b.stdout
    assert not (out_b / "logs").exists() or not list((out_b / "logs").glob("*.log"))
    assert a.returncode == 0 and "LOSS" not in text and "FOREIGN" not in text, text
    _assert_own_run_complete(out_a, text)


def test_the_domain_lock_goes_with_its_holder_even_on_kill_9(tmp_path):
    from reentry_advisory.supervisor.domain_lock import DomainLock

    from reentry_gms.errors import InputError

    code = (
        "import sys, time; from pathlib import Path;"
        "from reentry_advisory.supervisor.domain_lock import DomainLock;"
        f"DomainLock(7, Path({str(tmp_path)!r})).acquire('run-x'); print('held', flush=True);"
        "time.sleep(60)"
    )
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        lock = DomainLock(7, tmp_path)
        try:
            lock.acquire("run-y")
            raise AssertionError("a second holder got the lock")
        except InputError as exc:
            assert f"pid {holder.pid}, run run-x" in str(exc), exc
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait()
        lock.acquire("run-y")  # released by the kernel with the killed process' file
        assert lock.held
        lock.release()
        other = DomainLock(7, tmp_path, namespace="vehicle1")  # its own topics: its own lock
        other.acquire("run-z")
        assert other.held and other.path.name == "domain-7-vehicle1.lock"
        other.release()
    finally:
        if holder.poll() is None:
            holder.kill()
            holder.wait()


# ---- case 3: the spoofed plan ----------------------------------------------------------------


def _spoofs(plan):
    """The received plan altered: alpha +10 deg and times +1000 s, each with its digest
    recomputed (a careful forger), plus one of another run; the run id copied in the first two."""
    from reentry_advisory.ros import conversions

    from reentry_gms.advisory.run_identity import plan_digest

    out = []
    traj = conversions.plan_trajectory(plan)
    for name, change in (
        ("alpha +10 deg", {"alpha": traj.data["alpha"] + np.radians(10.0)}),
        ("times +1000 s", {"t": traj.data["t"] + 1000.0}),
    ):
        data = {**traj.data, **change}
        msg = conversions.plan_msg(type(traj)(data, traj.reference_length, traj.source))
        msg.run_id = plan.run_id
        assert msg.plan_digest == plan_digest(data, traj.reference_length) != plan.plan_digest
        out.append((name, msg))
    foreign = conversions.plan_msg(traj, run_id="run-someone-else")
    out.append(("another run", foreign))
    return out


def test_a_spoofed_plan_is_refused_and_the_run_keeps_its_own(ros, domain_id, tmp_path):
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import TrajectoryPlan

    from tests.ros import suite

    out = tmp_path / "run"
    plans: list = []
    ros.node.create_subscription(TrajectoryPlan, "/reentry/plan", plans.append, qos.LATCHED)
    c = suite.collect(ros)
    p = _start_launch(out, domain_id, *WINDOW)
    lines: list[str] = []
    sent = 0
    try:
        _wait_output(p, "; playing", lines, 400)
        assert ros.spin_until(lambda: plans, 30)
        player_plan = plans[0]
        pub = ros.node.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
        for _name, spoof in _spoofs(player_plan):
            pub.publish(spoof)
            sent += 1
            ros.spin_until(lambda: False, 1.0)
        while p.poll() is None:
            ros.spin_until(lambda: False, 0.2)
        text = _finish(p, lines)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "Traceback" not in text
    assert p.returncode == 0 and "LOSS" not in text, text
    _assert_own_run_complete(out, text)
    for name, file in (
        ("gms_analyzer", "analyzer_summary.json"),
        ("hq_monitor", "hq_summary.json"),
    ):
        s = json.loads((out / file).read_text())
        k = s["counters"]
        refused = {key: int(v) for key, v in k.items() if key.startswith("plans_refused")}
        print(f"{name}: spoofed plans sent {sent}, refused {refused}, replans {s['replans']}")
        # the two forgeries carry the run id and a true digest: only the writer gives them away
        assert refused == {"plans_refused_publisher": 2, "plans_refused_foreign_run": 1}, k
        assert s["replans"] == 0 and k.get("plans_accepted") == 1, s
        assert s["plan_digest"] == player_plan.plan_digest, s
        assert "plans_received" in k and k["plans_received"] == 1, k  # analysed once
    # the answers carry the player's plan and no re-plan: the look-ahead never used a forgery
    assert c.stability and {m.plan_digest for m in c.stability} == {player_plan.plan_digest}
    assert {m.replans for m in c.stability} == {0}
    assert "plan refused" in (out / "logs" / "gms_analyzer.log").read_text()


# ---- case 6: foreign states ------------------------------------------------------------------

FOREIGN_STEP_S = 0.002  # 500 foreign states per mission second: 35,000 over the window


def _assert_table_is_the_bag_by_identity(out, doc: dict) -> dict[str, int]:
    """Each stream's bag cell is the distinct (run id, sequence) pairs of the run's states in the
    bag, read here independently; a LOSS line says exactly how many are missing."""
    rows = _rows(doc)
    ids = _bag_identities(out)
    held = {}
    for topic in ("/reentry/flight_state", *ANSWERS):
        own = {seq for (rid, seq) in ids[topic] if rid == doc["run_id"] and 0 <= seq < STATES}
        row = rows[topic]
        assert row["bag"] == len(own), (row, len(own))
        assert row["published"] >= row["bag"], row
        lines = [ln for ln in doc["loss"] if ln.startswith(f"LOSS: {topic}:") and "bag" in ln]
        if len(own) < STATES:
            assert lines and lines[0].endswith(f"({STATES - len(own)} missing)"), doc["loss"]
        else:
            assert not lines, lines
        held[topic] = len(own)
    return held


def test_foreign_states_ahead_of_the_player_are_counted_never_answered_nor_recorded(
    ros, domain_id, tmp_path
):
    """A second 'player' (another run id) floods the topic with states 1 s ahead of the run's
    own while it plays: nothing foreign is answered or recorded, each node says how many it
    refused, and the table counts the bag by (run id, sequence), so the foreign states cannot
    balance it: what is missing of the run's own is exactly the LOSS line."""
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import FlightState, StabilityAdvisory

    from reentry_gms.io.trajectory_file import load_trajectory
    from reentry_gms.paths import default_trajectory

    traj = load_trajectory(default_trajectory())
    times = 301.0 + np.arange(0.0, 70.0, FOREIGN_STEP_S)  # 1 s ahead of the player's 300..370
    block = traj.at(times)
    block["t"] = times
    foreign = [
        conversions.flight_state_msg(
            {c: v[k] for c, v in block.items()}, traj.reference_length, k, "run-foreign", "f00d"
        )
        for k in range(times.size)
    ]
    out = tmp_path / "run"
    pub = ros.node.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
    seen: list = []
    ros.node.create_subscription(StabilityAdvisory, "/reentry/stability", seen.append, qos.STREAM)
    p = _start_launch(out, domain_id, *WINDOW)
    lines: list[str] = []
    sent = 0
    try:
        _wait_output(p, "; playing", lines, 400)
        t0 = time.monotonic()
        per_batch = int(0.01 / FOREIGN_STEP_S) * 5  # ~5 mission seconds' worth per wall second
        while p.poll() is None and sent < len(foreign) and time.monotonic() - t0 < 60:
            for msg in foreign[sent : sent + per_batch]:
                pub.publish(msg)
            sent = min(sent + per_batch, len(foreign))
            ros.spin_until(lambda: False, 0.01)
        while p.poll() is None:
            ros.spin_until(lambda: False, 0.2)
        text = _finish(p, lines)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "Traceback" not in text and p.returncode in (0, 1), text
    doc = _summary(out)
    held = _assert_table_is_the_bag_by_identity(out, doc)
    rows = _rows(doc)
    refused = doc["foreign"]["/reentry/flight_state"]
    print(
        f"foreign states sent {sent}; the run's {STATES}: answered "
        f"{rows['/reentry/stability']['published']}, in the bag {held}; refused per node "
        f"{refused}; LOSS lines {doc['loss']}"
    )
    assert 0 < refused["gms_analyzer"] <= sent, refused
    assert 0 < refused["mcap_recorder"] <= sent and 0 < refused["rerun_recorder"] <= sent
    assert "launch: FOREIGN: /reentry/flight_state" in text
    assert "other runs' refused: gms_analyzer" in rows["/reentry/flight_state"]["note"], rows
    ids = _bag_identities(out)
    assert {rid for t in ids for rid, _ in ids[t]} == {doc["run_id"]}  # none foreign in the bag
    assert seen and all(m.run_id == doc["run_id"] for m in seen), "an answer to a foreign state"
    assert p.returncode == (1 if doc["loss"] else 0), text


# ---- kill -9 of the analyzer: the table counts the bag by identity ---------------------------


def test_after_kill_9_of_the_analyzer_the_table_counts_what_the_bag_holds(domain_id, tmp_path):
    out = tmp_path / "run"
    p = _start_launch(out, domain_id, *WINDOW, standby=True)
    lines: list[str] = []
    try:
        _wait_output(p, "; playing", lines, 400)
        time.sleep(4.0)
        os.kill(_node_pid("gms_analyzer", domain_id), signal.SIGKILL)
        text = _finish(p, lines)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "Traceback" not in text
    doc = _summary(out)
    held = _assert_table_is_the_bag_by_identity(out, doc)
    print(f"after kill -9 of gms_analyzer: in the bag {held}; LOSS lines {doc['loss']}")
    assert doc["restarts"].get("gms_analyzer") == 1, doc["restarts"]
    # The summary covers both of the analyzer's processes (found: the advisories and the P
    # minimum of the promoted standby alone, "P minimum: no valid P received"): its advisory
    # count is the table's, its P minimum the lowest valid P in the bag, at that state's time.
    published = _rows(doc)["/reentry/stability"]["published"]
    assert f"analyzer: {published} advisories," in text, text
    from rclpy.serialization import deserialize_message
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_msgs.msg import StabilityAdvisory

    answers = [
        deserialize_message(m.data, StabilityAdvisory)
        for m in open_bag(out / "reentry_advisory").messages(["/reentry/stability"])
    ]
    low = min((a for a in answers if a.valid), key=lambda a: a.p)
    assert f"P minimum {low.p:.6g} at t = {low.mission_time:.1f} s" in text, text


def test_identity_count_and_losses_go_by_the_players_states():
    """The table's rule on its own: foreign, duplicated and unknown-sequence messages never fill
    a missing state; recorded cells are held against the player's states."""
    from reentry_advisory.supervisor import accounting as acc

    ids = Counter({("run-a", k): 1 for k in range(10) if k != 4})
    ids[("run-a", 3)] += 2  # duplicated
    ids[("run-b", 4)] = 5  # another run's state 4
    ids[("run-a", 100)] = 1  # a sequence the player never published
    ic = acc.identity_count(ids, "run-a", 10)
    assert (ic.own, ic.duplicates, ic.foreign, ic.outside) == (9, 2, 5, 1)
    row = acc.Row("/reentry/stability", published=9, bag=ic.own, rrd=10, expected=10)
    lines = [loss.line() for loss in acc.losses([row])]
    assert lines == [
        "LOSS: /reentry/stability: 10 expected, 9 published (1 missing)",
        "LOSS: /reentry/stability: 10 expected, 9 in the bag (1 missing)",
    ]


def test_a_replan_from_the_runs_own_player_is_taken_counted_and_shown(ros, domain_id):
    """gms_analyzer and hq_monitor of run "run-t" and a 'trajectory_player' node of that run: its
    second, different plan is a re-plan (logged, counted on /diagnostics, ``replans`` in the
    advisories that follow, re-analysed), while a plan of run "run-u" from it is refused."""
    import rclpy
    from reentry_advisory.ros import conversions, qos
    from reentry_msgs.msg import FlightState, TrajectoryPlan

    from reentry_gms.io.trajectory_file import Trajectory, load_trajectory
    from reentry_gms.paths import default_trajectory
    from tests.ros import suite

    traj = load_trajectory(default_trajectory())
    replanned = Trajectory(
        {**traj.data, "alpha": traj.data["alpha"] + np.radians(1.0)}, traj.reference_length
    )
    c = suite.collect(ros)
    run = ("run_id:=run-t", "use_sim_time:=false", "diagnostics_period_s:=0.2")
    analyzer = suite.node("gms_analyzer", domain_id, *run)
    monitor = suite.node("hq_monitor", domain_id, *run)
    player = rclpy.create_node("trajectory_player", context=ros.node.context)
    try:
        plan_pub = player.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
        state_pub = player.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        suite.wait_readers(ros, plan_pub, "gms_analyzer", "hq_monitor")
        suite.wait_readers(ros, state_pub, "gms_analyzer")
        first = conversions.plan_msg(traj, run_id="run-t")
        plan_pub.publish(first)
        suite.wait_plan_analysed(analyzer, monitor)

        def state(k, plan):
            return conversions.flight_state_msg(
                traj.at(500.0 + k), traj.reference_length, k, "run-t", plan.plan_digest
            )

        state_pub.publish(state(0, first))
        assert ros.spin_until(lambda: len(c.stability) >= 1, 20), analyzer.output
        second = conversions.plan_msg(replanned, run_id="run-t")
        plan_pub.publish(second)
        analyzer.wait_for_line(lambda line: "re-plan" in line, timeout=30)
        # only after the re-plan is taken: the plan topic keeps the last plan (depth 1), so a
        # plan published right behind it could replace it before the nodes take it
        plan_pub.publish(conversions.plan_msg(replanned, run_id="run-u"))
        assert ros.spin_until(
            lambda: sum("plan analysed" in line for line in list(analyzer.lines)) >= 2, 60
        ), analyzer.output
        state_pub.publish(state(1, second))
        assert ros.spin_until(lambda: len(c.stability) >= 2, 20), analyzer.output

        def counted():
            k = suite.counters(c, "gms_analyzer")
            return k.get("replans") == "1" and k.get("plans_refused_foreign_run") == "1"

        assert ros.spin_until(counted, 20), suite.counters(c, "gms_analyzer")
        k = suite.counters(c, "gms_analyzer")
        print(f"analyzer: replans {k.get('replans')}, plan_digest {k.get('plan_digest')}")
        assert k["plan_digest"] == second.plan_digest != first.plan_digest
        assert [m.replans for m in c.stability] == [0, 1]
        # the look-ahead bars are from the new plan: alpha + 1 deg moves P ahead
        a, b = c.stability
        assert not np.allclose(np.asarray(a.window_p)[-30:], np.asarray(b.window_p)[-30:])
    finally:
        player.destroy_node()
        analyzer.stop()
        monitor.stop()
