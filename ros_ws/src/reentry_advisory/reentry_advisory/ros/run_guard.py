"""A node's side of the run identity (reentry_gms.advisory.run_identity): the ``run_id``
parameter, foreign messages counted per topic, and the plan taken only from the run's player.

Usage in a consumer::

    self.runs = RunGuard(self, self.diag, p["run_id"])
    if not self.runs.own("/reentry/flight_state", msg.run_id): continue   # counted, not answered
    verdict = self.runs.plan(msg, info, traj)     # in a plan callback taking (msg, info)
    if not verdict.accept or verdict.repeat: return
"""

from __future__ import annotations

import time

from rclpy.node import Node

from reentry_advisory.ros import parameters
from reentry_gms.advisory.run_identity import PlanGate, PlanVerdict, RunFilter, plan_digest

PLAYER = "trajectory_player"
PLAN_TOPIC = "reentry/plan"
# [s wall] how long a plan callback waits for the graph to name the plan's writers (rmw learns
# node names from ros_discovery_info, which can trail the DDS match by a few ms)
GRAPH_WAIT_S = 2.0

RUN_ID_SPEC = parameters.Spec(
    "", "the launch's run id: only its messages are answered ('' = any run)", read_only=True
)


def plan_writers(node: Node, topic: str = PLAN_TOPIC) -> list[tuple[str, bool]]:
    """Every writer of ``topic`` in the graph as (gid hex, is this namespace's trajectory_player);
    waits up to GRAPH_WAIT_S while a writer's node is not named yet."""
    name = node.resolve_topic_name(topic)
    ns = node.get_namespace()
    deadline = time.monotonic() + GRAPH_WAIT_S
    while True:
        infos = node.get_publishers_info_by_topic(name)
        known = all(i.node_name and not i.node_name.startswith("_") for i in infos)
        if (infos and known) or time.monotonic() > deadline:
            break
        time.sleep(0.02)
    return [
        (bytes(i.endpoint_gid).hex(), i.node_name == PLAYER and i.node_namespace == ns)
        for i in infos
    ]


class RunGuard:
    """Run filter and plan gate of one node, reporting on its NodeDiagnostics."""

    def __init__(self, node: Node, diag, run_id: str) -> None:
        self.node = node
        self.diag = diag
        self.filter = RunFilter(run_id)
        self.gate = PlanGate(run_id)
        diag.set("run_id", run_id or "none (any run)")
        diag.set("foreign", "none")

    @property
    def foreign(self) -> dict[str, int]:
        return dict(self.filter.foreign)

    def summary(self) -> dict:
        """The run identity's part of a node's summary file: its run, what it refused, the plan."""
        return {
            "run_id": self.filter.run_id,
            "foreign": self.foreign,
            "replans": self.gate.replans,
            "plan_digest": self.gate.digest,
        }

    def own(self, topic: str, run_id: str) -> bool:
        if self.filter.own(topic, run_id):
            return True
        self.diag.count(f"foreign {topic}")
        if self.filter.foreign[topic] == 1:
            self.node.get_logger().warning(
                f"{topic}: messages of another run ({run_id!r}) on this node's topic: "
                "counted, not answered"
            )
            self.diag.problem("foreign_run", f"{topic}: run {run_id!r}")
        self.diag.set("foreign", self.filter.describe())
        return False

    def plan(self, msg, info: dict, traj) -> PlanVerdict:
        """Judge a received plan (its trajectory ``traj`` already checked); count and log it."""
        verdict = self.gate.check(
            msg.run_id,
            msg.plan_digest,
            plan_digest(traj.data, traj.reference_length),
            plan_writers(self.node),
            int(info.get("publication_sequence_number") or 0),
        )
        if not verdict.accept:
            self.diag.problem(verdict.key, f"plan refused: {verdict.reason}")
            self.node.get_logger().error(f"plan refused: {verdict.reason}")
        elif verdict.replan:
            self.diag.count("replans")
            self.node.get_logger().warning(f"{verdict.reason}: analysing the new plan")
        elif not verdict.repeat:
            self.diag.count("plans_accepted")
        self.diag.set("plan_digest", self.gate.digest or "none")
        self.diag.set("replans", self.gate.replans)
        return verdict
