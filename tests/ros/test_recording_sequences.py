"""Both recorders audit the sequence numbers of what they take (advisory/sequences.py): a stream
with messages missing between them is a warning with the numbers and a count in the summary file,
even where no launcher counts the run (a standalone replay into `ros2 run` recorders: in CI,
stop 30, a rerun_recorder held 817 of 1201 advisories and said nothing)."""

from __future__ import annotations

import json

from tests.ros import suite
from tests.ros.harness import NodeProcess
from tests.ros.test_recording import _messages, _publishers

N = 60
GAPS = {"/reentry/stability": set(range(20, 30)), "/reentry/modes": {40}}
SEQUENCED = (
    "/reentry/flight_state",
    "/reentry/stability",
    "/reentry/modes",
    "/reentry/handling_qualities",
)


def test_both_recorders_count_the_messages_missing_between_sequence_numbers(
    ros, domain_id, tmp_path
):
    summaries = {name: tmp_path / f"{name}.json" for name in ("mcap_recorder", "rerun_recorder")}
    mcap = NodeProcess(
        "mcap_recorder", "-p", f"output_path:={tmp_path / 'bag'}",
        "-p", f"summary_file:={summaries['mcap_recorder']}", domain_id=domain_id,
    )  # fmt: skip
    rerun = NodeProcess(
        "rerun_recorder", "-p", f"output_path:={tmp_path / 'r.rrd'}",
        "-p", f"summary_file:={summaries['rerun_recorder']}", domain_id=domain_id,
    )  # fmt: skip
    try:
        pubs = _publishers(ros)
        for topic in SEQUENCED:
            suite.wait_readers(ros, pubs[topic], "mcap_recorder", "rerun_recorder")
        for k in range(N):
            for topic, msg in _messages(k).items():
                if topic in SEQUENCED and k not in GAPS.get(topic, ()):
                    pubs[topic].publish(msg)
            ros.executor.spin_once(timeout_sec=0.004)
        # a stop signal drains what is queued first (recorders/runtime.run_recorder)
        codes = {rec.exe: rec.stop(timeout=30) for rec in (mcap, rerun)}
    finally:
        for rec in (mcap, rerun):
            if rec.proc.poll() is None:
                rec.proc.kill()
    assert codes == {"mcap_recorder": 0, "rerun_recorder": 0}, mcap.output + rerun.output
    for rec in (mcap, rerun):
        seqs = json.loads(summaries[rec.exe].read_text())["sequences"]
        for topic in SEQUENCED:
            missing = len(GAPS.get(topic, ()))
            assert seqs[topic] == {
                "messages": N - missing,
                "missing": missing,
                "jumps": 0,
                "epochs": 0,
            }, (rec.exe, topic, seqs)
        out = rec.output
        assert (
            "sequence gaps: /reentry/stability: 10 missing between the sequence numbers of the "
            "50 taken (lost, or never answered)" in out
        ), out
        assert "sequence gaps: /reentry/modes: 1 missing" in out, out
        assert "sequence gaps: /reentry/flight_state" not in out, out
