"""trajectory_player: plays an entry trajectory file as live flight states.

Publishes ``/clock`` (the mission time as ROS time, so every other node can run with
use_sim_time), the whole plan on ``/reentry/plan`` (latched) and one ``/reentry/flight_state`` per
step. Flight states are interpolated from the file at ``rate_hz`` samples per mission second;
``real_time_factor`` mission seconds pass per wall second. Services ``~/pause``, ``~/resume``
(std_srvs/Trigger) and ``~/seek`` (reentry_msgs/Seek).
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from reentry_advisory import conversions, qos
from reentry_gms.errors import InputError
from reentry_gms.paths import default_trajectory
from reentry_gms.trajectory_io import load_trajectory
from reentry_msgs.msg import FlightState, TrajectoryPlan
from reentry_msgs.srv import Seek


class TrajectoryPlayer(Node):
    def __init__(self) -> None:
        super().__init__("trajectory_player")
        self.declare_parameter("trajectory_file", "")
        self.declare_parameter("rate_hz", 10.0)
        self.declare_parameter("real_time_factor", 1.0)
        self.declare_parameter("start_time", 0.0)
        self.declare_parameter("end_time", -1.0)
        self.declare_parameter("loop", False)
        self.declare_parameter("start_paused", False)
        self.declare_parameter("exit_at_end", False)

        path = self.get_parameter("trajectory_file").value or str(default_trajectory())
        self.traj = load_trajectory(path)  # InputError -> main() logs it and exits 2
        self.rate_hz = float(self.get_parameter("rate_hz").value)
        self.rtf = float(self.get_parameter("real_time_factor").value)
        if not (self.rate_hz > 0 and self.rtf > 0):
            raise InputError(f"parameters: rate_hz ({self.rate_hz}) and real_time_factor ({self.rtf}) must be > 0")
        t_first, t_last = float(self.traj.t[0]), float(self.traj.t[-1])
        end = float(self.get_parameter("end_time").value)
        self.t_end = t_last if end < 0 else min(end, t_last)
        self.t_begin = min(max(float(self.get_parameter("start_time").value), t_first), self.t_end)
        self.loop = bool(self.get_parameter("loop").value)
        self.exit_at_end = bool(self.get_parameter("exit_at_end").value)
        self.paused = bool(self.get_parameter("start_paused").value)
        self.finished = False

        self.clock_pub = self.create_publisher(Clock, "/clock", qos.CLOCK)
        self.plan_pub = self.create_publisher(TrajectoryPlan, "/reentry/plan", qos.LATCHED)
        self.state_pub = self.create_publisher(FlightState, "/reentry/flight_state", qos.STREAM)
        self.create_service(Trigger, "~/pause", self._on_pause)
        self.create_service(Trigger, "~/resume", self._on_resume)
        self.create_service(Seek, "~/seek", self._on_seek)

        self.plan_pub.publish(conversions.plan_msg(self.traj, source=path))
        self._restart(self.t_begin)
        # The loop timer runs on wall time; it publishes every sample that is due, so a slow wake-up
        # never drops a sample (it only delays it).
        self.timer = self.create_timer(min(0.01, 0.5 / (self.rate_hz * self.rtf)), self._tick)
        self.get_logger().info(
            f"playing {path}: t {self.t_begin:.1f}..{self.t_end:.1f} s at {self.rate_hz:g} Hz, "
            f"real-time factor {self.rtf:g}{' (paused)' if self.paused else ''}"
        )

    # ---- timing -------------------------------------------------------------------------------
    def _restart(self, t0: float) -> None:
        self.k = 0  # samples published since t0
        self.t0 = t0
        self.wall0 = time.monotonic()

    def _mission_time(self, k: int) -> float:
        return self.t0 + k / self.rate_hz

    def _tick(self) -> None:
        if self.paused or self.finished:
            return
        due = int((time.monotonic() - self.wall0) * self.rtf * self.rate_hz) + 1
        while self.k < due:
            t = self._mission_time(self.k)
            if t > self.t_end + 1e-9:
                self._at_end()
                return
            self._publish(t, self.k)
            self.k += 1

    def _publish(self, t: float, seq: int) -> None:
        clock = Clock()
        clock.clock = conversions.stamp(t)
        self.clock_pub.publish(clock)
        self.state_pub.publish(conversions.flight_state_msg(self.traj.at(t), self.traj.reference_length, seq))

    def _at_end(self) -> None:
        if self.loop:
            self._restart(self.t_begin)
            return
        self.finished = True
        self.get_logger().info(f"end of trajectory at t = {self._mission_time(self.k - 1):.2f} s ({self.k} states)")
        if self.exit_at_end:
            raise SystemExit(0)

    # ---- services -----------------------------------------------------------------------------
    def _on_pause(self, _req, resp):
        if not self.paused:
            self.paused = True
            self.paused_at = self._mission_time(self.k)
        resp.success, resp.message = True, f"paused at t = {self.paused_at:.3f} s"
        return resp

    def _on_resume(self, _req, resp):
        if self.paused:
            self.paused = False
            self._restart(getattr(self, "paused_at", self._mission_time(self.k)))
        resp.success, resp.message = True, f"resumed at t = {self.t0:.3f} s"
        return resp

    def _on_seek(self, req, resp):
        t = float(req.mission_time)
        if not (self.traj.t[0] <= t <= self.t_end):
            resp.success = False
            resp.message = f"mission_time {t} s is outside the trajectory [{self.traj.t[0]}, {self.t_end}] s"
            return resp
        self.finished = False
        self._restart(t)
        self.paused_at = t
        resp.success, resp.message = True, f"seeked to t = {t:.3f} s"
        return resp


def main(args: list[str] | None = None) -> int:
    from reentry_advisory.run import run_node

    return run_node(TrajectoryPlayer, args)


if __name__ == "__main__":
    sys.exit(main())
