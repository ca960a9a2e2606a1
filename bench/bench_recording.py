"""Recording benchmarks: MCAP bag writing and the Rerun review's logging cost per advisory step.

1. ``mcap_bag.BagWriter`` throughput [messages/s] on recorded-size CDR payloads (a 1:1:1:1:1 mix of
   Clock, FlightState, StabilityAdvisory with its 91-bar window, ModalState, HandlingQualities,
   serialized once by rclpy), flushing every 1 s; reference: rosbags' rosbag2 Writer (MCAP
   storage) writing the same bytes in the same run.
2. End to end over DDS: the ``mcap_recorder`` node process receiving a burst of StabilityAdvisory
   messages from this process [messages/s, first to last log time].
3. ``rerun_review.ReviewRecording`` cost per advisory step (advisory + modes + HQ) [ms], batched
   as the recorder does (cockpit once per mission second at 10 steps per second); reference:
   the same content logged one ``rr.log`` call per entity per step (cockpit every step), which
   is what the notes measured at ~1.15 ms for a smaller step.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from run import summarize

ROOT = Path(__file__).resolve().parents[1]


def _payloads() -> list[tuple[str, str, bytes]]:
    sys.path.insert(0, str(ROOT))
    from rclpy.serialization import serialize_message

    from tests.ros.test_recording import _messages

    types = {
        "/clock": "rosgraph_msgs/msg/Clock",
        "/reentry/flight_state": "reentry_msgs/msg/FlightState",
        "/reentry/stability": "reentry_msgs/msg/StabilityAdvisory",
        "/reentry/modes": "reentry_msgs/msg/ModalState",
        "/reentry/handling_qualities": "reentry_msgs/msg/HandlingQualities",
    }
    msgs = _messages(7)
    return [(t, types[t], serialize_message(msgs[t])) for t in types]


def _bagwriter_rate(payloads, n: int) -> float:
    from reentry_advisory.bag import mcap_bag

    with tempfile.TemporaryDirectory() as tmp:
        w = mcap_bag.BagWriter(Path(tmp) / "bag", flush_interval=1.0)
        for topic, typ, _ in payloads:
            w.add_topic(topic, typ, [mcap_bag.qos(depth=1000)])
        t0 = time.perf_counter()
        for k in range(n):
            topic, _, data = payloads[k % len(payloads)]
            w.write(topic, data, 10**9 + k * 1000)
        w.close()
        return n / (time.perf_counter() - t0)


def _rosbags_rate(payloads, n: int) -> float:
    from reentry_advisory.bag import mcap_bag
    from rosbags.rosbag2 import StoragePlugin, Writer

    with tempfile.TemporaryDirectory() as tmp:
        w = Writer(Path(tmp) / "bag", version=9, storage_plugin=StoragePlugin.MCAP)
        w.open()
        conns = {
            topic: w.add_connection(
                topic,
                typ,
                msgdef=mcap_bag.message_definition(typ),
                rihs01=mcap_bag.type_hash(typ),
                offered_qos_profiles=[mcap_bag.qos(depth=1000)],
            )
            for topic, typ, _ in payloads
        }
        t0 = time.perf_counter()
        for k in range(n):
            topic, _, data = payloads[k % len(payloads)]
            w.write(conns[topic], 10**9 + k * 1000, data)
        w.close()
        return n / (time.perf_counter() - t0)


def _recorder_rate(n: int) -> dict:
    """Burst of n StabilityAdvisory messages to a real mcap_recorder process over DDS."""
    from reentry_advisory.bag.mcap_bag import open_bag
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import StabilityAdvisory

    from tests.ros.harness import NodeProcess, RosTestContext, new_domain_id
    from tests.ros.test_recording import _messages

    domain = new_domain_id()
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        rec = NodeProcess(
            "mcap_recorder", "-p", f"output_path:={bag}", "-p", "topics:=[/reentry/stability]",
            domain_id=domain,
        )  # fmt: skip
        ros = RosTestContext(domain, "bench_recording")
        try:
            rec.wait_for_line(lambda ln: "topics to" in ln, timeout=30)
            pub = ros.node.create_publisher(StabilityAdvisory, "/reentry/stability", qos.STREAM)
            ros.spin_until(lambda: pub.get_subscription_count() > 0, timeout=20)
            ros.spin_until(lambda: False, timeout=0.5)
            msg = _messages(3)["/reentry/stability"]
            t0 = time.perf_counter()
            for k in range(n):
                msg.sequence = k
                pub.publish(msg)
                if k % 200 == 199:
                    ros.executor.spin_once(timeout_sec=0.0)
            t_pub = time.perf_counter() - t0
            ros.spin_until(lambda: False, timeout=3.0)
        finally:
            rec.stop()
            ros.close()
        b = open_bag(bag)
        got = b.counts.get("/reentry/stability", 0)
        span = (b.end_ns - b.start_ns) / 1e9
        return {"received": got, "sent": n, "rate": got / span if span > 0 else float("nan"),
                "publish_rate": n / t_pub}  # fmt: skip


def _review_step_ms(steps, batched: bool) -> float:
    import rerun as rr

    from reentry_gms.review import recording as rv

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.rrd"
        if batched:
            # the compaction at close is once per file, not per step (docs/recording.md)
            r = rv.ReviewRecording(path, cockpit_period_s=1.0, compact=False)
            t0 = time.perf_counter()
            for a, m, h, f in steps:
                r.log_flight(f)
                r.log_advisory(a)
                r.log_modes(m)
                r.log_hq(h)
            r.close()
            return (time.perf_counter() - t0) / len(steps) * 1e3
        rec = rr.RecordingStream("bench", recording_id="naive")
        rec.set_log_time_enabled(False)
        rec.save(path)
        t0 = time.perf_counter()
        for a, m, _h, f in steps:
            rec.set_time("mission_time", duration=a.mission_time)
            rec.set_time("xi", sequence=int(a.xi))
            wt, wp = a.window_time, a.window_p
            for name, mask in (("past", wt < 0), ("now", wt == 0), ("ahead", wt > 0)):
                rec.log(f"cockpit/{name}", rr.BarChart(wp[mask], abscissa=wt[mask]))
            rec.log("stability/p", rr.Scalars(a.p))
            for key, *_ in rv.FLIGHT_SERIES:
                rec.log(f"flight/{key}", rr.Scalars(getattr(f, key)))
            rec.log("cockpit/readout", rr.TextDocument(f"T+ {a.mission_time:.1f} s"))
            for mode in m.modes:
                r_ = mode.roots
                rec.log(f"roots/{mode.name}", rr.Points2D(np.c_[r_.real, r_.imag]))
        rec.disconnect()
        return (time.perf_counter() - t0) / len(steps) * 1e3


def run(ctx) -> list[dict]:
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    reps = 3 if ctx.quick else 5
    n = 20_000 if ctx.quick else 100_000
    payloads = _payloads()
    ours, ref = [], []
    for _ in range(reps):  # interleaved: the machine is shared
        ours.append(_bagwriter_rate(payloads, n))
        ref.append(_rosbags_rate(payloads, n))
    out = [
        summarize(
            ours,
            "msg/s",
            "mcap_bag.BagWriter: serialized suite messages (5-topic mix, mean "
            f"{np.mean([len(p[2]) for p in payloads]):.0f} B), zstd, flush every 1 s",
            reference={
                "name": "rosbags rosbag2 Writer (MCAP storage), same bytes",
                "median": float(np.median(ref)),
            },
            ratio=float(np.median(ours) / np.median(ref)),
            ratio_definition="ours / reference (higher is faster)",
        )  # fmt: skip
    ]
    e2e = [_recorder_rate(5000 if ctx.quick else 20_000) for _ in range(1 if ctx.quick else 3)]
    out.append(
        summarize(
            [e["rate"] for e in e2e],
            "msg/s",
            "mcap_recorder node over DDS: StabilityAdvisory burst, first to last log time",
            notes=f"received/sent: {[(e['received'], e['sent']) for e in e2e]}; publisher "
            f"rate {np.median([e['publish_rate'] for e in e2e]):.0f} msg/s",
        )
    )
    from reentry_gms.review import steps as review_steps

    steps = review_steps.synthetic_steps(300 if ctx.quick else 1000, dt=0.1)
    batched, naive = [], []
    for _ in range(reps):
        batched.append(_review_step_ms(steps, True))
        naive.append(_review_step_ms(steps, False))
    out.append(
        summarize(
            batched,
            "ms/step",
            "rerun_review.ReviewRecording per advisory step (advisory+modes+HQ+flight state, "
            "10 steps/s, "
            "cockpit once per mission second)",
            reference={
                "name": "one rr.log per entity per step, cockpit every step",
                "median": float(np.median(naive)),
            },
            ratio=float(np.median(naive) / np.median(batched)),
            ratio_definition="reference / ours (higher: ours cheaper)",
        )  # fmt: skip
    )
    return out


if __name__ == "__main__":
    from run import BenchContext

    for e in run(BenchContext(ROOT, "--quick" in sys.argv)):
        print(e)
