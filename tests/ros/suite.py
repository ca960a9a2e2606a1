"""Helpers for the node-suite tests: start player/analyzer/monitor as real processes, collect
their messages in the test process, wait for readiness."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from tests.ros.harness import ROOT, NodeProcess

PARAMS = ROOT / "config" / "advisory.yaml"


def node(exe: str, domain_id: int, *params: str) -> NodeProcess:
    """A node executable with the suite's params file, use_sim_time and the given -p overrides."""
    args = ["--params-file", str(PARAMS), "-p", "use_sim_time:=true"]
    for p in params:
        args += ["-p", p]
    return NodeProcess(exe, *args, domain_id=domain_id)


@dataclass
class Collected:
    states: list = field(default_factory=list)
    stability: list = field(default_factory=list)
    modes: list = field(default_factory=list)
    hq: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)  # status name -> latest DiagnosticStatus


def collect(ros) -> Collected:
    """Subscribe the test node to every stream of the suite (and /diagnostics)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState, HandlingQualities, ModalState, StabilityAdvisory

    c = Collected()
    n = ros.node
    n.create_subscription(FlightState, "/reentry/flight_state", c.states.append, qos.STREAM)
    n.create_subscription(StabilityAdvisory, "/reentry/stability", c.stability.append, qos.STREAM)
    n.create_subscription(ModalState, "/reentry/modes", c.modes.append, qos.STREAM)
    n.create_subscription(HandlingQualities, "/reentry/handling_qualities", c.hq.append, qos.STREAM)

    def on_diag(msg):
        for s in msg.status:
            c.diagnostics[s.name] = s

    n.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos.DIAGNOSTICS)
    return c


def counters(c: Collected, name: str) -> dict[str, str]:
    s = c.diagnostics.get(name)
    return {} if s is None else {kv.key: kv.value for kv in s.values}


def call(ros, srv_type, name: str, request=None, timeout: float = 20.0):
    client = ros.node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), f"service {name} not available"
    future = client.call_async(request or srv_type.Request())
    assert ros.spin_until(future.done, timeout), f"service {name} did not answer"
    return future.result()


def wait_readers(ros, pub, *nodes: str, timeout: float = 60.0, namespace: str = "/") -> None:
    """Until each of ``nodes`` is in the graph with a reader of ``pub``'s topic and ``pub`` has
    matched every reader the graph shows (the suite's readiness rule), then 0.5 s more: matching is
    reported on the writer side first. A count alone (``get_subscription_count() >= 1``) is met by
    the test's own collector on the same topic before the node under test has subscribed."""
    from reentry_advisory.ros.readiness import node_subscribed, readers_matched

    n = ros.node
    topic = pub.topic_name
    assert ros.spin_until(
        lambda: (
            all(node_subscribed(n, name, namespace, topic) for name in nodes)
            and readers_matched(n, pub, len(nodes))
        ),
        timeout,
    ), f"{topic}: {', '.join(nodes)} not subscribed and matched within {timeout} s"
    spin_for(ros, 0.5)


def wait_plan_analysed(*procs: NodeProcess, timeout: float = 60.0) -> None:
    for p in procs:
        p.wait_for_line(lambda line: "plan analysed" in line, timeout=timeout)


def spin_for(ros, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    ros.spin_until(lambda: time.monotonic() > deadline, timeout=seconds + 1)


def model():
    """The stability model the nodes run with config/advisory.yaml (its gms_analyzer 'model')."""
    import yaml

    from reentry_gms.paths import config_dir
    from reentry_gms.stability.model import StabilityModel

    doc = yaml.safe_load((config_dir() / "advisory.yaml").read_text())
    return StabilityModel.default(model=doc["/**/gms_analyzer"]["ros__parameters"]["model"])


def states_trajectory(states):
    """The flight states received, as a Trajectory (the batch analysis' input)."""
    import numpy as np
    from reentry_advisory.ros import conversions

    from reentry_gms.io.trajectory_file import Trajectory

    data = {
        c: np.array([getattr(m, f) for m in states], dtype=float)
        for c, f in conversions.FIELD.items()
    }
    return Trajectory(data, float(states[0].reference_length))
