"""The supervisor's own ROS node: /diagnostics of the suite, the graph (who is subscribed, which
standby waits), the params file's ``/**`` keys against what the nodes declared, the player's
resume service. A mixin of ``launcher.Launcher``."""

from __future__ import annotations

import os
import time

from reentry_advisory.ros.readiness import node_subscribed
from reentry_advisory.ros.standby import standby_node_name
from reentry_advisory.supervisor.dds import apply_env, dds_env
from reentry_advisory.supervisor.launched import LaunchError


class SuiteGraph:
    def _ros_init(self) -> None:
        apply_env(os.environ, dds_env(self.opts.network))  # before this process' participant
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from reentry_advisory.ros import qos

        ctx = rclpy.Context()
        rclpy.init(
            context=ctx,
            domain_id=self.domain_id,
            args=["--ros-args", "--disable-rosout-logs"],
            signal_handler_options=SignalHandlerOptions.NO,  # the launcher's own handlers
        )
        node = rclpy.create_node("advisory_launcher", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        node.create_subscription(
            DiagnosticArray, f"{self.ns}/diagnostics", self._on_diag, qos.DIAGNOSTICS
        )
        self._create_liveness_publisher(node)
        self.ros = (rclpy, ctx, node, ex)

    def _on_diag(self, msg) -> None:
        for s in msg.status:
            self.diag[s.name] = {kv.key: kv.value for kv in s.values}
        if msg.status:
            self._heard(msg.status[0].name, self.diag[msg.status[0].name])

    def _poll_interrupt(self) -> None:
        """A first stop signal, seen in the supervisor's thread: the run stops in order."""
        if self.interrupted and not self.stopping:
            raise KeyboardInterrupt("stop signal")

    def _spin(self, seconds: float) -> None:
        self._poll_interrupt()
        if self.ros is None:
            time.sleep(seconds)
            return
        _, _, _, ex = self.ros
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=max(0.0, min(0.05, deadline - time.monotonic())))

    def _subscribed(self, node_name: str) -> bool:
        _, _, node, _ = self.ros
        return node_subscribed(node, node_name, self.ns)

    def _spare_ready(self, name: str) -> bool:
        """The standby's hidden node is in the graph: prepared, its participant discovered."""
        if self.ros is None:
            return False
        _, _, node, _ = self.ros
        return standby_node_name(name) in {n for n, _ in node.get_node_names_and_namespaces()}

    def _wait_ready(self, recorders: list[str]) -> None:
        deadline = time.monotonic() + self.opts.ready_timeout_s
        need = ("gms_analyzer", "hq_monitor", *recorders)
        while True:
            self._check_alive()
            pending = [n for n in need if not self._subscribed(n)]
            pending += [
                f"{n} (plan analysis)"
                for n in ("gms_analyzer", "hq_monitor")
                if self.diag.get(n, {}).get("ready") != "true"
            ]
            self._supervise_spares(time.monotonic())
            pending += [f"{n} (warm standby)" for n in self.spares if not self._spare_ready(n)]
            if not pending:
                return
            if time.monotonic() > deadline:
                raise LaunchError(
                    f"launch: not ready after {self.opts.ready_timeout_s:.0f} s: "
                    f"waiting for {', '.join(pending)}"
                )
            self._spin(0.2)

    def _declared_parameters(self, name: str) -> set[str] | None:
        """The parameter names node ``name`` declared (its list_parameters service), or None
        if it does not answer within 10 s."""
        from rcl_interfaces.srv import ListParameters

        _, _, node, ex = self.ros
        client = node.create_client(ListParameters, f"{self.ns}/{name}/list_parameters")
        try:
            if not client.wait_for_service(timeout_sec=10.0):
                return None
            future = client.call_async(ListParameters.Request(depth=0))  # 0: recursive
            deadline = time.monotonic() + 10.0
            while not future.done() and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.1)
            return set(future.result().result.names) if future.done() else None
        finally:
            node.destroy_client(client)

    def _check_wildcard_keys(self) -> None:
        """The params file's ``/**`` keys that no node of the run declared: one warning line
        naming file and keys; with --strict a LaunchError (exit 2) before the entry is played.
        (Each node checks the sections with its own name itself: run.check_unknown_parameters.)"""
        from reentry_advisory.ros.parameters import WILDCARD, unknown_keys
        from reentry_advisory.ros.run import check_params_file

        doc = check_params_file(str(self.params))
        if WILDCARD not in doc:
            return
        declared: set[str] = set()
        for name in self.children:
            names = self._declared_parameters(name)
            if names is None:
                self.log(f"launch: warning: {name} did not list its parameters; {WILDCARD} of "
                         f"{self.params} not checked")  # fmt: skip
                return
            declared |= names
        unknown = [k.split(": ", 1)[1] for k in unknown_keys(doc, None, declared)]
        if not unknown:
            return
        text = (
            f"{self.params}: unknown parameter(s) in {WILDCARD} (no node declares them): "
            + ", ".join(unknown)
        )
        if self.opts.strict:
            raise LaunchError(f"launch: error: {text}", exit_code=2)
        self.log(f"launch: warning: {text} (ignored; --strict makes this an error)")

    def _resume_player(self) -> None:
        from std_srvs.srv import Trigger

        rclpy, _, node, ex = self.ros
        client = node.create_client(Trigger, f"{self.ns}/trajectory_player/resume")
        deadline = time.monotonic() + 30.0
        while not client.wait_for_service(timeout_sec=0.5):
            self._check_alive()
            if time.monotonic() > deadline:
                raise LaunchError("launch: trajectory_player's resume service did not appear")
        future = client.call_async(Trigger.Request())
        while not future.done():
            self._check_alive()
            ex.spin_once(timeout_sec=0.1)
        if not future.result().success:
            raise LaunchError(f"launch: resume refused: {future.result().message}")
