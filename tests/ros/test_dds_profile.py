"""config/fastdds_localhost.xml as the suite's processes get it (the launcher's DDS environment,
two processes): a reliable writer's wait for every reader's acknowledgement ends within about a
heartbeat period of its writer, 100 ms. With Fast DDS' default period (3 s) the player's wait at
the end of the trajectory took 2.08-2.90 s in every launch, and each node waited again as it
stopped: a 10 s window took 16.2-16.7 s, 9.1-9.9 s with the profile's period."""

from __future__ import annotations

import subprocess
import sys

from reentry_advisory.ros.processes import stop_process_group

from tests.ros.harness import ROOT, ros_env

READER = """
import rclpy
from rclpy.executors import ExternalShutdownException
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("ack_probe_reader")
node.create_subscription(String, "ack_probe", lambda msg: None, 10)
print("ready", flush=True)
try:
    rclpy.spin(node)
except (ExternalShutdownException, KeyboardInterrupt):
    pass
"""

WRITER = """
import time
import rclpy
from rclpy.duration import Duration
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("ack_probe_writer")
pub = node.create_publisher(String, "ack_probe", 10)
deadline = time.monotonic() + 60
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(1.0)  # the reader's side of the match
for k in range(5):
    pub.publish(String(data=str(k)))
    t0 = time.monotonic()
    acked = pub.wait_for_all_acked(Duration(seconds=10))
    print(f"acked {acked} {time.monotonic() - t0:.3f}", flush=True)
    time.sleep(0.37)  # another phase of the writer's heartbeat each time
"""


def ack_waits(domain_id: int, **env_extra: str) -> list[float]:
    """Seconds each of five publications waited for the reader's acknowledgement."""
    env = ros_env(domain_id, **env_extra)
    reader = subprocess.Popen(
        [sys.executable, "-c", READER], env=env, stdout=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        assert reader.stdout is not None and reader.stdout.readline().strip() == "ready"
        done = subprocess.run(
            [sys.executable, "-c", WRITER], env=env, capture_output=True, text=True, timeout=120
        )
    finally:
        # the suite's stop sequence: in CI a SIGTERM once left this reader running for 10 s
        stop_process_group(reader)
    rows = [line.split() for line in done.stdout.splitlines() if line.startswith("acked ")]
    assert len(rows) == 5 and all(r[1] == "True" for r in rows), (done.stdout, done.stderr)
    return [float(r[2]) for r in rows]


def test_the_suites_writers_are_acknowledged_within_a_heartbeat(domain_id):
    assert ros_env(domain_id)["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(
        ROOT / "config" / "fastdds_localhost.xml"
    )
    waits = ack_waits(domain_id)
    # with Fast DDS' default 3 s period: 3.01, 2.63, 2.63, 2.63, 2.63 s (measured); 0.11 s each now
    assert max(waits) < 1.0, waits
