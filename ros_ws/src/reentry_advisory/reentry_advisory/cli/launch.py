"""`reentry-advisory launch`: run the whole entry through the node suite and print a summary."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from reentry_advisory.supervisor.launch_arguments import LaunchArgumentError
from reentry_gms.advisory.liveness import STALL_RANGE_S, STALL_S

NETWORK_WARNING = (
    "launch: warning: --network: the suite's nodes and topics are open to every host on the "
    "network (discovery SUBNET, UDP on every interface, ROS_STATIC_PEERS honoured); DDS here has "
    "no authentication or encryption"
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "launch",
        help="start the node suite (player, analyzer, monitor, recorders) and fly the entry",
        description=(
            "Starts trajectory_player, gms_analyzer, hq_monitor and (unless --no-record) the "
            "recorders as separate processes on their own ROS domain (discovery on localhost), "
            "plays the whole entry, stops the producers, waits until the recorders hold what was "
            "published, stops them, and prints the accounting table (per topic: published, "
            "received by analyzer and monitor, in the bag, in the .rrd; also as "
            "OUT/run_summary.json), the P minimum and the Level-3-or-worse regions. Any "
            "shortfall is a LOSS line and exit code 1. Defaults (rate, real-time factor, ...) "
            "come from the params file, config/advisory.yaml."
        ),
    )
    p.add_argument(
        "--trajectory",
        metavar="NAME|CSV",
        default="",
        help="trajectory CSV, or a shipped one by name: ghame_min_heat (the default: the entry "
        "GHAME flies trimmed), ghame_orbiter049, orbiter049_min_heat (the thesis' Orbiter path)",
    )
    p.add_argument(
        "--rate",
        metavar="HZ",
        type=float,
        default=None,
        help="flight states per mission second (default: params file, 5)",
    )
    p.add_argument(
        "--rtf",
        metavar="X",
        type=float,
        default=None,
        help="real-time factor (default: params file, 100)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        default=Path("bags"),
        help="output directory, created if missing (default bags/)",
    )
    p.add_argument(
        "--no-record", action="store_true", help="do not start the MCAP and Rerun recorders"
    )
    p.add_argument(
        "--domain-id",
        metavar="N",
        type=int,
        default=None,
        help="ROS domain (default: $ROS_DOMAIN_ID if set, else one of its own in 43-101)",
    )
    p.add_argument(
        "--params-file",
        metavar="YAML",
        type=Path,
        default=None,
        help="ROS params file (default config/advisory.yaml)",
    )
    p.add_argument(
        "--start-time", metavar="S", type=float, default=None, help="first mission time to play [s]"
    )
    p.add_argument(
        "--end-time", metavar="S", type=float, default=None, help="last mission time to play [s]"
    )
    p.add_argument(
        "--dispersion-summary",
        metavar="FILE",
        type=Path,
        default=None,
        help="summary.json of `reentry-gms dispersion` of the trajectory: the analyzer "
        "publishes the 5-95 %% P band per bar and the monitor the probability of Level 3 or "
        "worse ahead (a summary of another trajectory or model: one line, exit 2)",
    )
    p.add_argument(
        "--stall-timeout",
        metavar="S",
        type=float,
        default=STALL_S,
        help="gms_analyzer or hq_monitor with no status, or input unanswered, for S seconds of "
        f"wall time has stalled: reported and replaced like a crashed node (default {STALL_S:g})",
    )
    p.add_argument(
        "--record-timeout",
        metavar="S",
        type=float,
        default=300.0,
        help="after the producers stopped, wait at most S seconds for the recorders to hold "
        "everything published (running out is a reported failure; default 300)",
    )
    p.add_argument(
        "--record-topic",
        metavar="NAME",
        action="append",
        default=[],
        help="also record topic NAME in the bag (repeatable; the suite's topics and /rosout are "
        "always recorded). Its type comes from the ROS graph; only messages of known installed "
        "interface packages (std_msgs, sensor_msgs, geometry_msgs, ...) are recorded, anything "
        "else is one line in the output and not recorded",
    )
    p.add_argument(
        "--node-param",
        metavar="NODE:NAME:=VALUE",
        action="append",
        default=[],
        help="an extra ROS parameter for one node (repeatable), e.g. "
        "rerun_recorder:cockpit_period_s:=0.5",
    )
    p.add_argument(
        "--view",
        nargs="?",
        const=-1,
        type=int,
        default=None,
        metavar="PORT",
        help="serve the Rerun web viewer live on 127.0.0.1 (default port 9090; prints the URL)",
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        const=-1,
        type=int,
        default=None,
        metavar="PORT",
        help="start a Foxglove WebSocket server on 127.0.0.1 (default port 8765) publishing the "
        "suite's topics; layout: config/foxglove/reentry_advisory_layout.json",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="a params-file key that no node declares is an error (exit 2, one line naming file "
        "and key) instead of a warning",
    )
    p.add_argument(
        "--no-standby",
        action="store_true",
        help="do not keep a warm standby process of gms_analyzer and hq_monitor (a crashed one "
        "is then restarted cold: seconds of unanswered states; saves two processes' start-up)",
    )
    p.add_argument("-v", "--verbose", action="store_true", help="echo every node's log lines")
    p.add_argument(
        "--network",
        action="store_true",
        help="let DDS discovery reach other hosts (default: this machine only, see docs/nodes.md)",
    )
    p.set_defaults(func=run)


def launch_arguments(args: argparse.Namespace) -> dict[str, str]:
    """The options as the launch file's arguments (launch_arguments.ARGUMENTS)."""

    def text(value) -> str:
        return "" if value is None else str(value)

    def port(value) -> str:
        return "" if value is None else "default" if value == -1 else str(value)

    return {
        "trajectory": args.trajectory,
        "rate": text(args.rate),
        "rtf": text(args.rtf),
        "out": str(args.out),
        "record": "false" if args.no_record else "true",
        "domain_id": text(args.domain_id),
        "params": text(args.params_file),
        "start_time": text(args.start_time),
        "end_time": text(args.end_time),
        "dispersion_summary": text(args.dispersion_summary),
        "record_timeout": repr(float(args.record_timeout)),
        "stall_timeout": repr(float(args.stall_timeout)),
        "record_topic": ",".join(args.record_topic),
        "node_param": ";".join(args.node_param),
        "view": port(args.view),
        "foxglove": port(args.foxglove),
        "strict": str(args.strict).lower(),
        "standby": str(not args.no_standby).lower(),
        "network": str(args.network).lower(),
        "node_output": "screen" if args.verbose else "log",
    }


def run(args: argparse.Namespace) -> int:
    from reentry_advisory.ros import parameters
    from reentry_advisory.supervisor.launch_arguments import node_params, record_topics, trajectory
    from reentry_advisory.supervisor.preflight import prepare_out
    from reentry_advisory.supervisor.suite_launch import run_launch

    if args.network:
        print(NETWORK_WARNING, file=sys.stderr)

    args.rate = None if args.rate is None else parameters.check_rate("--rate", args.rate)
    args.rtf = None if args.rtf is None else parameters.check_rtf("--rtf", args.rtf)
    for flag in ("view", "foxglove"):
        port = getattr(args, flag)
        if port not in (None, -1) and not 1 <= port <= 65535:
            raise LaunchArgumentError(f"--{flag} {port}: a TCP port is 1..65535")
    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        raise LaunchArgumentError(f"--domain-id {args.domain_id}: must be in 0..232")
    if args.params_file is not None and not args.params_file.is_file():
        raise LaunchArgumentError(f"{args.params_file}: params file: no such file")
    for flag in ("start_time", "end_time"):
        value = getattr(args, flag)
        if value is not None and not math.isfinite(value):
            raise LaunchArgumentError(f"--{flag.replace('_', '-')} {value}: not a finite time")
    if not args.record_timeout > 0:
        raise LaunchArgumentError(f"--record-timeout {args.record_timeout}: must be > 0")
    lo, hi = STALL_RANGE_S
    if not lo <= args.stall_timeout <= hi:  # also nan
        raise LaunchArgumentError(
            f"--stall-timeout {args.stall_timeout}: must be in [{lo:g}, {hi:g}] s"
        )
    for item in args.node_param:
        if ";" in item:
            raise LaunchArgumentError(f"--node-param {item}: one parameter each (no ';')")
    node_params(args.node_param)
    record_topics(args.record_topic)
    trajectory(args.trajectory)
    from reentry_advisory.supervisor.dds import domain_id_from_env

    domain_id_from_env()  # a bad exported ROS_DOMAIN_ID: one line, before anything starts
    prepare_out(args.out)
    code, _ = run_launch(launch_arguments(args))
    return code
