"""Run identity (reentry_gms.advisory.run_identity): run ids, plan digests, the run filter and
the plan gate."""

import numpy as np
import pytest

from reentry_gms.advisory.run_identity import (
    DIGEST_HEX,
    PlanGate,
    RunFilter,
    new_run_id,
    plan_digest,
)
from reentry_gms.io.trajectory_file import load_trajectory
from reentry_gms.paths import default_trajectory


@pytest.fixture(scope="module")
def traj():
    return load_trajectory(str(default_trajectory()))


def test_run_ids_differ_and_read_as_strings():
    ids = {new_run_id() for _ in range(200)}
    assert len(ids) == 200
    import yaml

    rid = new_run_id(0.0)
    assert rid.startswith("run-19700101T000000Z-")
    assert isinstance(yaml.safe_load(rid), str)  # a -p run_id:=... value stays a string


def test_plan_digest_is_of_the_arrays(traj):
    d = plan_digest(traj.data, traj.reference_length)
    assert len(d) == DIGEST_HEX and int(d, 16) >= 0
    copy = {c: np.array(v, copy=True) for c, v in traj.data.items()}
    assert plan_digest(copy, traj.reference_length) == d
    spoofed = dict(copy, alpha=copy["alpha"] + np.radians(10.0))
    later = dict(copy, t=copy["t"] + 1000.0)
    one = dict(copy, mach=copy["mach"].copy())
    one["mach"][len(one["mach"]) // 2] = np.nextafter(one["mach"][len(one["mach"]) // 2], 99.0)
    digests = {plan_digest(x, traj.reference_length) for x in (spoofed, later, one)}
    assert d not in digests and len(digests) == 3
    assert plan_digest(copy, traj.reference_length * 2) != d


def test_run_filter_counts_foreign_per_topic():
    f = RunFilter("run-a")
    assert f.own("/reentry/flight_state", "run-a")
    assert not f.own("/reentry/flight_state", "run-b")
    assert not f.own("/reentry/flight_state", "")
    assert not f.own("/reentry/modes", "run-c")
    assert f.foreign == {"/reentry/flight_state": 2, "/reentry/modes": 1}
    assert f.describe() == "/reentry/flight_state 2, /reentry/modes 1"
    anyone = RunFilter("")  # started by hand: any run
    assert anyone.own("/reentry/flight_state", "run-b") and not anyone.foreign


def _gate_check(gate, digest, writers, seq, run_id="run-a", claimed=None):
    return gate.check(run_id, digest if claimed is None else claimed, digest, writers, seq)


def test_plan_gate_first_plan_repeat_and_replan():
    gate = PlanGate("run-a")
    player = [("aa" * 16, True)]
    v = _gate_check(gate, "d1", player, 1)
    assert v.accept and v.key == "plans_accepted" and not v.replan
    v = _gate_check(gate, "d1", player, 1)
    assert v.accept and v.repeat
    v = _gate_check(gate, "d2", player, 2)
    assert v.accept and v.replan and gate.replans == 1 and gate.digest == "d2"
    assert "d1 -> d2" in v.reason


def test_plan_gate_refuses_another_run_a_false_digest_and_other_writers():
    gate = PlanGate("run-a")
    player = [("aa" * 16, True)]
    assert _gate_check(gate, "d1", player, 1).accept
    # another run's plan
    v = _gate_check(gate, "d9", player, 2, run_id="run-b")
    assert not v.accept and v.key == "plans_refused_foreign_run"
    # the arrays changed under the digest (alpha + 10 deg, copied message)
    v = _gate_check(gate, "d9", player, 2, claimed="d1")
    assert not v.accept and v.key == "plans_refused_digest"
    # a second writer on the topic: a new plan cannot be attributed to the player
    v = _gate_check(gate, "d9", [*player, ("bb" * 16, False)], 1)
    assert not v.accept and v.key == "plans_refused_publisher"
    # a second writer named trajectory_player (another process): not the one pinned
    v = _gate_check(gate, "d9", [("cc" * 16, True)], 1)
    assert not v.accept and v.key == "plans_refused_publisher"
    # a writer gone from the graph before the plan was judged: its sample number gives it away
    v = _gate_check(gate, "d9", player, 1)
    assert not v.accept and v.key == "plans_refused_publisher"
    assert gate.digest == "d1" and gate.replans == 0
    assert sum(gate.refused.values()) == 5
    # the plan held stays acceptable as a repeat while the spoofer is on the graph
    assert _gate_check(gate, "d1", [*player, ("bb" * 16, False)], 1).repeat


def test_plan_gate_first_plan_needs_the_player_alone():
    gate = PlanGate("run-a")
    v = _gate_check(gate, "d1", [("bb" * 16, False)], 1)
    assert not v.accept
    v = _gate_check(gate, "d1", [], 1)
    assert not v.accept
    assert gate.writer is None


def test_plan_gate_without_a_run_id_takes_any_writer():
    gate = PlanGate("")  # a node started by hand
    v = _gate_check(gate, "d1", [("bb" * 16, False)], 1, run_id="", claimed="")
    assert v.accept and v.key == "plans_accepted"
    v = _gate_check(gate, "d2", [], 1, run_id="run-x")
    assert v.accept and v.replan and gate.replans == 1
    v = _gate_check(gate, "d3", [], 1, claimed="d9")  # a digest given must be true
    assert not v.accept and v.key == "plans_refused_digest"
