"""The analyzer's ``look_ahead: predictor`` over real processes: future bars from a 3-DOF
prediction (``reentry_gms.trajectory.dynamics.predict`` from the received state, flown with the
plan's alpha/bank schedule, analysed by the same StabilityModel).

Two short flights (t = 200..260 s of the embedded entry, 5 Hz, real-time factor 12.5; player and
analyzer as executables, the test process collects every stream and the latched plan):

- ``follows``: the embedded trajectory itself, so the flight follows its plan;
- ``departs``: the embedded trajectory with the flight-path angle lowered by 0.5 deg in every row.
  The player publishes that file as the plan and plays its states, but the file's rows are no
  longer a solution of the dynamics: a prediction from a played state departs from the plan
  (it descends faster), by 3.6e-4 in P one second ahead and 4e-3..2e-2 further on (measured).

The node's predictor bars are checked against an independent recomputation in this process:
``StabilityModel.analyze(predict(state, ...))`` from one of the flight states the node received
(the one it predicted from is not in the message, so it is identified by matching), interpolated
linearly at the bar times. The match is to 1e-9 relative: the same code on the same inputs. On the
departing flight the plan's P differs from it by >= 1e-4 on every bar, so a node that filled the
future from the plan fails the test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id

WINDOW = (200.0, 260.0)  # [s] mission time played
RATE = 5.0  # [Hz] the params file's rate
RTF = 12.5  # 60 s of entry in 4.8 s wall
# How many advisories carry a prediction depends on the machine: the analyzer fills the future
# from the plan until its predictor thread's first prediction (from t = 200.2 s, 12 states here
# at real-time factor 25, with or without two busy cores beside; in CI once 61 states, 0.5 s wall,
# which failed a bound of 80 %), and a slow machine refreshes less often. The bounds below leave
# a machine 5x slower than that CI run: half the advisories predicted (the first prediction
# within 2.4 s wall), at least MIN_PREDICTIONS of them (each within 0.96 s wall).
MIN_PREDICTED = 0.5
MIN_PREDICTIONS = 5
N = int(round((WINDOW[1] - WINDOW[0]) * RATE)) + 1  # 301 states
GAMMA_OFFSET = math.radians(-0.5)  # [rad] the departing flight's flight-path-angle change
PERIOD = 1.2  # [s] predictor_period_s: from t = 200.0 s at 5 Hz, predictions start both on the
# CSV's 1 s rows (200.0, 206.0, ...) and between them (201.2, 202.4, ...)
REL_TOL = 1e-9  # node bars vs the core recomputation (same code, same inputs)
I_NOW = 30  # bar index of relative time 0 (window -30..+60 s every 1 s)
REL = np.arange(-30.0, 61.0)
FUT = slice(I_NOW + 1, None)

# Plan-following flight: predicted P vs the plan's P at the same mission times. Measured (core,
# predictions from every 0.2 s state of t = 200..260 s, every bar time the node can produce,
# t0 + 1 .. t0 + 61 s on the 0.2 s grid): max |dP| = 2.0e-7 (t0 = 259.6 s, +60.4 s, P = 0.80;
# relative 2.5e-7), median over states 1.3e-7; at the prediction's own rows 9.2e-8; from a start
# on a CSV row (t0 = 200.0, 201.0, ... s) only 4e-10. The embedded CSV is the optimiser's
# collocation solution sampled every 1 s, and the predictor integrates the Orbiter model of
# record's dynamics (DOP853, rtol 1e-9) under the linearly interpolated controls: started on a
# row it reproduces the optimiser's trajectory to 4e-10 in P over 61 s, so the dynamics drift
# from the collocation is negligible here. The residual is interpolation: (a) a start between
# rows is the player's LINEAR interpolation of a curved trajectory (error ~ dt^2/8 times the
# second derivative), a small departure the dynamics carry and grow over the horizon (9.2e-8 at
# +60 s); (b) the node interpolates P linearly between the prediction's rows (t0 + k s) and the
# plan's between the CSV rows (integer s): two chords of the same curved P(t) on shifted grids
# (the rest, up to 2.0e-7). Observed in the node runs: up to 2.0e-7. Elsewhere in the entry the
# residual is larger (p90 1.2e-5 over the entry, 3e-2 near t = 1690 s), so this tolerance
# holds for this window only.
PLAN_TOL = 5e-7  # 2.5x the measured maximum


def _departing_file(path):
    from reentry_gms.io.trajectory_file import Trajectory, load_trajectory, save_trajectory
    from reentry_gms.paths import default_trajectory

    base = load_trajectory(default_trajectory())
    data = {k: v.copy() for k, v in base.data.items()}
    data["flight_path_angle"] = data["flight_path_angle"] + GAMMA_OFFSET
    return save_trajectory(
        Trajectory(data, base.reference_length), path, {"problem": "gamma - 0.5 deg"}
    )


def _fly(trajectory_file: str | None, dispersion_summary: str | None = None) -> dict:
    """Player + analyzer (look_ahead predictor) as processes; every message collected.
    trajectory_file None: the Orbiter's own path by name (the thesis reproduction's, whose
    window the checks below were made for; not the advisory's default)."""
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import TrajectoryPlan
    from std_srvs.srv import Trigger

    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    c = suite.collect(ros)
    plans: list = []
    ros.node.create_subscription(TrajectoryPlan, "/reentry/plan", plans.append, qos.LATCHED)
    band = [] if dispersion_summary is None else [f"dispersion_summary:={dispersion_summary}"]
    analyzer = suite.node(
        "gms_analyzer", domain_id, "look_ahead:=predictor", f"predictor_period_s:={PERIOD}", *band
    )
    file_param = [f"trajectory_file:={trajectory_file or 'orbiter049_min_heat'}"]
    player = suite.node(
        "trajectory_player",
        domain_id,
        *file_param,
        f"start_time:={WINDOW[0]}",
        f"end_time:={WINDOW[1]}",
        f"real_time_factor:={RTF}",
        "start_paused:=true",
    )
    procs = [player, analyzer]
    try:
        try:
            suite.wait_plan_analysed(analyzer)
        except TimeoutError as exc:
            raise AssertionError(f"{exc}\nplayer:\n{player.output[-2000:]}") from None
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        ok = ros.spin_until(lambda: len(c.stability) >= N and len(c.states) >= N and plans, 60)
        suite.spin_for(ros, 1.2)  # one more /diagnostics report
        assert ok, "\n".join(p.output[-2000:] for p in procs)
        return {
            "states": c.states,
            "stability": c.stability,
            "plan": plans[-1],
            "counters": suite.counters(c, "gms_analyzer"),
        }
    finally:
        for p in procs:
            p.stop()
        ros.close()


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    from reentry_gms.cli import main
    from reentry_gms.paths import config_dir, default_trajectory

    tmp = tmp_path_factory.mktemp("predictor")
    departing = _departing_file(tmp / "departs.csv")
    # the plan-following flight also carries a dispersion band of its plan
    code = main(
        ["dispersion", str(default_trajectory()), "--config"]
        + [str(config_dir() / "dispersions" / "ghame_aero_mass.yaml"), "--draws", "4"]
        + ["--out", str(tmp / "disp"), "--workers", "0", "--no-progress"]
    )
    assert code == 0
    summary = tmp / "disp" / "summary.json"
    return {
        "follows": _fly(None, str(summary)) | {"summary": summary},
        "departs": _fly(str(departing)),
    }


class Core:
    """Independent recomputation of the predictor bars (and the plan's P) for one flight."""

    def __init__(self, flown: dict):
        from reentry_advisory.ros import conversions

        from reentry_gms.trajectory.dynamics import predict

        self.model = suite.model()
        self.predict = predict
        plan = flown["plan"]
        self.ref = float(plan.reference_length)
        self.pt = np.asarray(plan.mission_time, float)
        self.alpha = np.asarray(plan.alpha, float)
        self.bank = np.asarray(plan.bank, float)
        pa = self.model.analyze(conversions.plan_trajectory(plan))
        self.plan_t, self.plan_p, self.plan_valid = pa.t, pa.p, pa.valid
        self.states = flown["states"]
        self.state_dicts = [conversions.flight_state_dict(s) for s in self.states]
        self._cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def prediction(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, P, valid) of the analysed prediction from received state i, as the node makes it."""
        if i not in self._cache:
            traj = self.predict(
                self.state_dicts[i],
                horizon=60.0 + PERIOD,  # window_future_s + predictor_period_s
                dt=1.0,
                alpha_of_t=lambda t: float(np.interp(t, self.pt, self.alpha)),
                bank_of_t=lambda t: float(np.interp(t, self.pt, self.bank)),
                reference_length=self.ref,
            )
            a = self.model.analyze(traj)
            self._cache[i] = (np.asarray(a.t), np.asarray(a.p), np.asarray(a.valid, bool))
        return self._cache[i]

    def bars(self, i: int, times: np.ndarray):
        """Prediction i at mission times: (covered, P linear between rows, valid of both rows)."""
        t, p, valid = self.prediction(i)
        covered = (times >= t[0]) & (times <= t[-1])
        hi = np.clip(np.searchsorted(t, times), 1, t.size - 1)
        ok = valid[hi - 1] & valid[hi]
        return covered, np.interp(times, t, np.where(valid, p, 0.0)), ok

    def plan_at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        hi = np.clip(np.searchsorted(self.plan_t, times), 1, self.plan_t.size - 1)
        ok = self.plan_valid[hi - 1] & self.plan_valid[hi]
        return np.interp(times, self.plan_t, np.where(self.plan_valid, self.plan_p, 0.0)), ok

    def source_state(self, msg, tried: list[int]) -> int | None:
        """Index of the received state whose prediction reproduces msg's PREDICTOR bars."""
        from reentry_msgs.msg import StabilityAdvisory as SA

        times = msg.mission_time + REL[FUT]
        src = np.asarray(msg.window_source)[FUT]
        got = np.asarray(msg.window_p)[FUT]
        upto = next(k for k, s in enumerate(self.states) if s.sequence == msg.sequence)
        order = [i for i in reversed(tried) if i <= upto]
        order += [i for i in range(upto, max(upto - 150, -1), -1) if i not in order]
        for i in order:
            covered, p, _ = self.bars(i, times)
            if np.array_equal(covered, src == SA.SOURCE_PREDICTOR) and np.all(
                np.abs(got[covered] - p[covered]) <= REL_TOL * np.abs(p[covered]) + 1e-15
            ):
                return i
        return None


def _check_flight(flown: dict) -> tuple[Core, list[tuple[object, int]]]:
    """Checks common to both flights; returns the core and (message, source state) pairs."""
    from reentry_msgs.msg import StabilityAdvisory as SA

    stab = flown["stability"]
    assert [m.sequence for m in stab] == list(range(N))
    assert [m.sequence for m in flown["states"]] == list(range(N))
    core = Core(flown)
    matched: list[tuple[object, int]] = []
    tried: list[int] = []
    seen_prediction = False
    for m in stab:
        assert m.look_ahead == "predictor"
        assert all(math.isfinite(x) for x in [m.p, *m.window_p, m.window_min_p])
        src = np.asarray(m.window_source)
        assert src[I_NOW] == SA.SOURCE_NOW
        fut = src[FUT]
        assert set(fut.tolist()) <= {SA.SOURCE_PREDICTOR, SA.SOURCE_PLAN}
        times = m.mission_time + REL[FUT]
        got_p, got_valid = np.asarray(m.window_p)[FUT], np.asarray(m.window_valid)[FUT]
        if not (fut == SA.SOURCE_PREDICTOR).any():
            # Only before the first prediction exists: the plan fills the future.
            assert not seen_prediction, f"t = {m.mission_time}: prediction lost"
            plan_p, plan_valid = core.plan_at(times)
            assert np.array_equal(got_valid, plan_valid)
            assert np.allclose(got_p, plan_p, rtol=0, atol=1e-9)
            continue
        seen_prediction = True
        assert fut[0] == SA.SOURCE_PREDICTOR  # a prediction always covers +1 s once it exists
        i = core.source_state(m, tried)
        assert i is not None, (
            f"t = {m.mission_time} s: predictor bars match no core prediction from a received state"
        )
        if i not in tried:
            tried.append(i)
        covered, p, valid = core.bars(i, times)
        assert np.array_equal(got_valid[covered], valid[covered])  # valid where the model is
        assert valid[covered].all()  # and it is, over this window
        # The bars the prediction does not reach (it lagged): the plan's P, SOURCE_PLAN.
        plan_p, plan_valid = core.plan_at(times)
        assert np.allclose(got_p[~covered], plan_p[~covered], rtol=0, atol=1e-9)
        assert np.array_equal(got_valid[~covered], plan_valid[~covered])
        matched.append((m, i))
    assert len(matched) >= MIN_PREDICTED * N, f"only {len(matched)} of {N} advisories predicted"
    assert int(flown["counters"].get("predictions", "0")) >= MIN_PREDICTIONS
    assert int(flown["counters"].get("predictor_failed", "0")) == 0
    return core, matched


def test_plan_following_flight_predicts_the_plans_p(flights):
    """(1) + (2): predictor bars present, finite, valid, exactly the core's prediction from a
    received state; for a flight that follows its plan they equal the plan's P to PLAN_TOL."""
    core, matched = _check_flight(flights["follows"])
    worst = 0.0
    for m, i in matched:
        times = m.mission_time + REL[FUT]
        covered, _, _ = core.bars(i, times)
        plan_p, plan_valid = core.plan_at(times)
        assert plan_valid[covered].all()
        got = np.asarray(m.window_p)[FUT][covered]
        worst = max(worst, float(np.abs(got - plan_p[covered]).max()))
    assert worst <= PLAN_TOL, f"predicted P departs from the plan's by {worst:.3g}"


def test_departing_flight_bars_are_the_prediction_not_the_plan(flights):
    """(3): on a flight whose states are not a solution of the plan's dynamics the node's bars
    are the core prediction from the received state (1e-9 relative) and differ from the plan's P
    by >= 1e-4 on every predictor bar (on the plan-following flight a start on a CSV row predicts
    the plan's P to 4e-10, so only this flight tells the two apart at 1e-9); predictions are
    refreshed at most once per predictor_period_s (1.2 s), each from a state already received."""
    core, matched = _check_flight(flights["departs"])
    for m, i in matched:
        times = m.mission_time + REL[FUT]
        covered, _, _ = core.bars(i, times)
        plan_p, _ = core.plan_at(times)
        got = np.asarray(m.window_p)[FUT][covered]
        assert np.abs(got - plan_p[covered]).min() >= 1e-4, f"t = {m.mission_time}: the plan's P"
    # On this flight the source state is unique (predictions from neighbouring states differ
    # by far more than 1e-9), so the refresh schedule can be checked.
    t0 = sorted({core.states[i].mission_time for _, i in matched})
    assert len(t0) >= MIN_PREDICTIONS
    assert np.all(np.diff(t0) >= PERIOD - 1e-9)
    lag = [m.mission_time - core.states[i].mission_time for m, i in matched]
    assert min(lag) >= 0.0


def test_predicted_bars_carry_no_band_of_the_plan(flights):
    """With a dispersion summary of the plan, the band belongs to the bars from the flown states
    and the plan; a predicted bar has none (window_band_valid false, 0): the dispersion is of
    the plan, not of the prediction (DispersionBand.at_bars)."""
    from reentry_msgs.msg import StabilityAdvisory as SA

    from reentry_gms.advisory.dispersion_band import DispersionBand

    band = DispersionBand.load(flights["follows"]["summary"])
    predicted = 0
    for m in flights["follows"]["stability"]:
        assert m.has_dispersion
        src = np.asarray(m.window_source)
        ok = np.asarray(m.window_band_valid)
        low, high = np.asarray(m.window_p_low), np.asarray(m.window_p_high)
        pred = src == SA.SOURCE_PREDICTOR
        predicted += int(pred.sum())
        assert not ok[pred].any() and not low[pred].any() and not high[pred].any()
        want_low, want_high, want_ok = band.at(m.mission_time + REL)
        assert want_ok.all() and ok[~pred].all()
        assert np.array_equal(low[~pred], want_low[~pred])
        assert np.array_equal(high[~pred], want_high[~pred])
    assert predicted >= MIN_PREDICTED * N * 60
