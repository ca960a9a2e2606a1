"""The advisory's default path (ghame_min_heat, GHAME's own entry) flown by real processes: every
Level the monitor publishes equals the core's rating of the same states (analyze), every sample
rated (trimmed, above 10 psf), and the verdict counts every root of the 6-DOF Jacobian."""

from __future__ import annotations

import numpy as np

from tests.ros import suite
from tests.ros.harness import RosTestContext, new_domain_id

WINDOW = (1000.0, 1040.0)  # [s] of ghame_min_heat: trimmed, qbar above 10 psf; 201 states at 5 Hz
N = int(round((WINDOW[1] - WINDOW[0]) * 5.0)) + 1


def test_every_level_on_the_default_path_is_the_cores():
    from std_srvs.srv import Trigger

    domain_id = new_domain_id()
    ros = RosTestContext(domain_id)
    c = suite.collect(ros)
    analyzer = suite.node("gms_analyzer", domain_id)
    monitor = suite.node("hq_monitor", domain_id, "debounce_s:=0.0")
    player = suite.node(  # no trajectory_file: the advisory's default
        "trajectory_player", domain_id, f"start_time:={WINDOW[0]}", f"end_time:={WINDOW[1]}",
        "start_paused:=true",
    )  # fmt: skip
    procs = [player, analyzer, monitor]
    try:
        suite.wait_plan_analysed(analyzer, monitor)
        assert suite.call(ros, Trigger, "/trajectory_player/resume").success
        ok = ros.spin_until(lambda: len(c.hq) >= N and len(c.states) >= N, 90)
        suite.spin_for(ros, 0.5)
        assert ok, "\n".join(p.output[-2000:] for p in procs)
    finally:
        for p in procs:
            p.stop()
        ros.close()
    assert [m.sequence for m in c.hq] == list(range(N))
    assert all(s.flyable for s in c.states), [s.unflyable_reason for s in c.states][:3]
    batch = suite.model().analyze(suite.states_trajectory(c.states))
    assert batch.valid.all()
    for hq, modes, r in zip(c.hq, c.modes, batch.results, strict=True):
        assert hq.assessed and r.hq_assessed, r.hq_reason
        assert hq.overall_level == r.overall_level
        assert {ml.name: ml.level for ml in hq.modes} == {k: m.level for k, m in r.modes.items()}
        assert all(ml.level >= 1 for ml in hq.modes)  # every mode rated
        names, roots = r.named_roots
        assert list(modes.root_modes) == list(names) and len(names) == 9  # the 6-DOF Jacobian
        assert np.allclose(modes.all_roots_real, [z.real for z in roots], rtol=0, atol=1e-12)
        assert hq.unstable == r.verdict.unstable and hq.verdict == r.verdict.text
    levels = sorted({hq.overall_level for hq in c.hq})
    print(f"ghame_min_heat {WINDOW[0]:.0f}-{WINDOW[1]:.0f} s: {N} states, overall Levels {levels}")
