"""The cockpit says when the plan is not flyable by GHAME (no ROS processes): a FlightState as
the player builds it (conversions.flight_state_msg with the plan's flyability), through the
recorder's flight_step, puts "plan not flyable: ... lift surplus X m/s^2" in the readout and a
WARN entry in the advisory log where the stretch begins; a flyable state clears it."""

from __future__ import annotations

import numpy as np


def _state(traj, fy, t: float, seq: int):
    from reentry_advisory.ros import conversions

    sample = traj.at(t)
    sample.update({c: v[0] for c, v in fy.at(traj.t, np.array([t])).columns().items()})
    return conversions.flight_state_msg(sample, traj.reference_length, seq)


def test_readout_and_log_say_plan_not_flyable(tmp_path):
    from reentry_advisory.recorders.rerun_recorder import flight_step

    from reentry_gms.io.trajectory_file import load_trajectory, resolve_trajectory
    from reentry_gms.review.recording import AdvisoryStep, ReviewRecording
    from reentry_gms.stability.rigid_body import RigidBody
    from reentry_gms.trajectory.path_following import plan_flyability

    traj = load_trajectory(resolve_trajectory("ghame_orbiter049"))  # trims from 1483 s only
    fy, note = plan_flyability(traj, RigidBody.default())
    assert note == ""
    review = ReviewRecording(tmp_path / "r.rrd", cockpit_period_s=0.0)
    logged = {}
    real_log = review.rec.log
    review.rec.log = lambda entity, arch, **kw: (
        logged.__setitem__(entity, arch),
        real_log(entity, arch, **kw),
    )
    texts = []  # the flyability entries of the advisory log
    review.text = lambda t, m, level="INFO": "flyable" in m and texts.append((t, m, level))
    wt = np.arange(-30.0, 61.0)

    def readout_at(t: float, seq: int):
        state = _state(traj, fy, t, seq)
        review.log_flight(flight_step(state))
        adv = AdvisoryStep(t, 1e4, 0.8, True, wt, np.full(wt.size, 0.8), np.ones(wt.size, bool))
        review.log_advisory(adv)
        return state, str(logged["cockpit/readout"].text.as_arrow_array().to_pylist()[0])

    state, readout = readout_at(1200.0, 0)
    assert not state.flyable and state.unflyable_reason.startswith("plan not flyable: elevon")
    assert f"**{state.unflyable_reason}**" in readout
    assert texts == [(1200.0, state.unflyable_reason, "WARN")]
    _, readout = readout_at(1201.0, 1)
    assert len(texts) == 1  # one entry per stretch, not per state
    state, readout = readout_at(1600.0, 2)
    assert state.flyable and state.unflyable_reason == ""
    assert "plan not flyable" not in readout
    assert texts[-1] == (1600.0, "plan flyable again", "INFO")
    review.close()
