"""The real trajectory_player's clock at a low state rate: each state goes out when it is due, on a
loop timer whose period is the state interval (trajectory_player.tick_period: one wake per state
at 1x instead of one per 10 ms), first and again after a pause and resume. A tick out of step
with the states (a period other than the interval) sends states up to a whole interval late.
Faster than one state per TICK_S, bursts of BURST_STATES states: fewer wakes in every node and
bigger batches for the analyzer, no due state held back longer than MAX_BURST_TICK_S."""

from __future__ import annotations

import contextlib
import itertools
import time

import numpy as np

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id


def _n_states(rate: float, window: tuple[float, float]) -> int:
    """States the player plays over ``window`` [s mission] at rate_hz ``rate``, both ends in."""
    return int(round((window[1] - window[0]) * rate)) + 1


RATE, RTF = 10.0, 1.0  # one state per 100 ms of wall time
WINDOW = (200.0, 204.0)  # [s] mission time: 41 states
N = _n_states(RATE, WINDOW)


def _lateness(rx: list[tuple[float, float]], rtf: float) -> np.ndarray:
    """[s] each state's receipt against the first's, less its mission-time offset / rtf."""
    wall = np.array([w for w, _ in rx])
    mission = np.array([t for _, t in rx])
    return (wall - wall[0]) - (mission - mission[0]) / rtf


@contextlib.contextmanager
def _playing(rate: float, rtf: float, window: tuple[float, float]):
    """A real trajectory_player playing ``window`` [s mission] at rate_hz ``rate`` and ``rtf``
    to this process' reader; yields (ros, rx, player), rx the (receipt [s monotonic],
    mission_time) of every state in order."""
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    rx: list[tuple[float, float]] = []
    ros.node.create_subscription(
        FlightState,
        "/reentry/flight_state",
        lambda m: rx.append((time.monotonic(), m.mission_time)),
        qos.STREAM,
    )
    player = suite.node(
        "trajectory_player", domain_id, f"start_time:={window[0]}", f"end_time:={window[1]}",
        f"rate_hz:={rate}", f"real_time_factor:={rtf}", "min_subscribers:=1",
        "exit_at_end:=true", "end_ack_timeout_s:=5.0",
    )  # fmt: skip
    try:
        yield ros, rx, player
    finally:
        player.stop()
        ros.close()


def test_states_go_out_when_due_at_1x_before_and_after_a_pause():
    from reentry_advisory.nodes.trajectory_player import TICK_S, tick_period
    from std_srvs.srv import Trigger

    assert tick_period(RATE * RTF) == 1.0 / (RATE * RTF) > TICK_S  # one tick per state here

    with _playing(RATE, RTF, WINDOW) as (ros, rx, player):
        assert ros.spin_until(lambda: len(rx) >= 15, 60), player.output
        assert suite.call(ros, Trigger, "/trajectory_player/pause").success
        suite.spin_for(ros, 0.45)  # not a whole number of intervals
        paused_at = len(rx)
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        assert ros.spin_until(lambda: len(rx) >= N, 30), player.output
        assert player.wait(30) == 0, player.output

    times = [t for _, t in rx]
    assert times == sorted(times) and len(times) == len(set(times)) == N, times
    first, resumed = _lateness(rx[:paused_at], RTF), _lateness(rx[paused_at:], RTF)
    # a tick every other interval: half the states 0.1 s late (checked by hand)
    for part in (first, resumed):
        assert float(np.percentile(part[1:], 75)) < 0.05, part


def test_tick_period_rule():
    from reentry_advisory.nodes.trajectory_player import (
        BURST_STATES,
        BURST_TICK_S,
        MAX_BURST_TICK_S,
        TICK_S,
        tick_period,
    )

    for states_per_s in (0.2, 5.0, 50.0, 1.0 / TICK_S):
        assert tick_period(states_per_s) == 1.0 / states_per_s
    for states_per_s in (101.0, 150.0, 250.0, 500.0, 1000.0, 5000.0):
        tick = tick_period(states_per_s)
        assert BURST_TICK_S <= tick <= MAX_BURST_TICK_S
        # BURST_STATES a burst where the bounds allow it
        assert tick * states_per_s >= BURST_STATES or tick == MAX_BURST_TICK_S
    assert tick_period(250.0) == BURST_STATES / 250.0  # 5 Hz, 50x: 80 ms


def _published_ns(ros, msg_type, topic: str) -> list[int]:
    """The DDS source timestamps [ns] (when each was published) of ``topic``'s messages, as
    they come."""
    from reentry_advisory.ros import qos

    out: list[int] = []
    ros.node.create_subscription(
        msg_type, topic, lambda _m, info: out.append(info["source_timestamp"]), qos.STREAM
    )
    return out


def _stretches(*published: list[int]) -> int:
    """Stretches of one topic in the publication order of several topics' messages (each a
    ``_published_ns`` list): 2 per burst when each topic's messages of a burst go out together,
    2 per message when they alternate."""
    order = sorted((ns, i) for i, sent in enumerate(published) for ns in sent)
    return 1 + sum(a[1] != b[1] for a, b in itertools.pairwise(order))


def test_bursts_of_twenty_states_at_5hz_50x():
    """5 Hz at 50x (250 states per wall second): 80 ms bursts of about 20 states (the 40 ms tick
    before sent 10), most states out within MAX_BURST_TICK_S of when they are due; a burst's
    NavSatFix messages after all of its states (the analyzer, woken by the first, finds more of
    the burst waiting)."""
    from reentry_advisory.nodes.trajectory_player import BURST_STATES, MAX_BURST_TICK_S
    from reentry_msgs.msg import FlightState
    from sensor_msgs.msg import NavSatFix

    rate, rtf, window = 5.0, 50.0, (200.0, 300.0)  # 501 states in 2 s of wall time
    n = _n_states(rate, window)
    with _playing(rate, rtf, window) as (ros, rx, player):
        states = _published_ns(ros, FlightState, "/reentry/flight_state")
        fixes = _published_ns(ros, NavSatFix, "/reentry/fix")
        assert ros.spin_until(lambda: len(rx) >= n, 60), player.output
        assert player.wait(30) == 0, player.output
        ros.spin_until(lambda: len(fixes) >= n, 5)
    wall = np.array([w for w, _ in rx])
    starts = np.flatnonzero(np.diff(wall) > 0.03) + 1  # a new burst: 30 ms after the last state
    sizes = np.diff(np.concatenate([[0], starts, [wall.size]]))
    assert float(np.median(sizes)) >= 0.75 * BURST_STATES, sizes
    # each burst's fixes after its states (these two readers matched after the player's: what
    # they did not see is left out)
    assert _stretches(states, fixes) < 0.25 * len(states), (len(states), len(fixes))
    # against the first state, which went out at the first tick: a state due just after a tick
    # waits for the next, up to a whole tick (80 ms) later; none ahead of time
    late = _lateness(rx, rtf)
    assert float(late.min()) > -0.05, late
    assert float(np.percentile(late, 90)) < MAX_BURST_TICK_S + 0.05, late


def test_a_batch_of_states_sends_its_modes_before_its_advisories():
    """A burst the analyzer takes as a batch goes out as all of its ModalState messages, then all
    of its StabilityAdvisory messages: the monitor, which needs only the modes, takes them in a
    wake or two (state by state, modes and advisory alternated, it woke for about every other
    one). In publication order the two topics then alternate once per batch, not once per
    state."""
    from reentry_msgs.msg import ModalState, StabilityAdvisory
    from std_srvs.srv import Trigger

    rate, rtf, window = 5.0, 50.0, (200.0, 300.0)  # 501 states in bursts of about 20
    n = _n_states(rate, window)
    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    modes = _published_ns(ros, ModalState, "/reentry/modes")
    advisories = _published_ns(ros, StabilityAdvisory, "/reentry/stability")
    analyzer = suite.node("gms_analyzer", domain_id)
    player = suite.node(
        "trajectory_player", domain_id, f"start_time:={window[0]}", f"end_time:={window[1]}",
        f"rate_hz:={rate}", f"real_time_factor:={rtf}", "start_paused:=true",
    )  # fmt: skip
    try:
        suite.wait_plan_analysed(analyzer)
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        done = ros.spin_until(lambda: len(modes) >= n and len(advisories) >= n, 60)
        assert done, analyzer.output[-3000:]
    finally:
        for p in (player, analyzer):
            p.stop()
        ros.close()
    assert _stretches(modes, advisories) < 0.5 * n  # alternated state by state: 2 n
