"""The suite's launch arguments: one list for ``ros2 launch reentry_advisory
reentry_advisory.launch.py`` and ``reentry-advisory launch`` (which passes its options as these
arguments to the same launch file), and their conversion to ``LaunchOptions``.

Arguments are typed: rtf:=20 and rtf:=20.0 are the same; a value that is not a number, or out of
range, is one error naming the argument. An empty value means "the params file's"."""

from __future__ import annotations

import math
from pathlib import Path

from reentry_gms.advisory.liveness import STALL_RANGE_S, STALL_S
from reentry_gms.errors import InputError

# name: (default, description, (lowest, highest) for numbers or None)
ARGUMENTS = {
    "rtf": ("", "real-time factor: mission seconds per wall second ('' = params file)",
            (0.01, 10000.0)),
    "rate": ("", "flight states per mission second ('' = params file)", (0.1, 1000.0)),
    "trajectory": ("", "trajectory CSV or a shipped name: ghame_min_heat, ghame_orbiter049, "
                   "orbiter049_min_heat ('' = ghame_min_heat)", None),
    "start_time": ("", "first mission time played [s] ('' = params file)", (-1e9, 1e9)),
    "end_time": ("", "last mission time played [s] (-1 = end of the file)", (-1e9, 1e9)),
    "out": ("bags", "output directory of the recordings, logs and summaries", None),
    "record": ("true", "start the MCAP and Rerun recorders (true|false)", None),
    "namespace": ("", "namespace of every node and topic (e.g. vehicle1)", None),
    "params": ("", "ROS params file ('' = share/reentry_advisory/config/advisory.yaml)", None),
    "dispersion_summary": (
        "",
        "summary.json of `reentry-gms dispersion` of the trajectory ('' = the params file's)",
        None,
    ),
    "record_timeout": ("300", "most seconds the recorders may take to catch up at the end",
                       (1e-3, 1e6)),
    "stall_timeout": (repr(STALL_S), "[s wall] gms_analyzer or hq_monitor with no status, or input "
                      "unanswered, this long has stalled: reported, replaced like a crashed node",
                      STALL_RANGE_S),
    "record_topic": ("", "extra topics for the bag, comma-separated", None),
    "node_param": ("", "extra node parameters NODE:NAME:=VALUE, ';'-separated", None),
    "view": ("", "Rerun web viewer live: '' no, 'default' port 9090, or a port", None),
    "foxglove": ("", "Foxglove WebSocket server: '' no, 'default' port 8765, or a port", None),
    "strict": ("false", "a params-file key no node declares is an error (true|false)", None),
    "standby": ("true", "keep a warm standby of gms_analyzer and hq_monitor (true|false)", None),
    "network": ("false", "DDS discovery beyond this machine (true|false)", None),
    "domain_id": ("", "ROS domain ('' = $ROS_DOMAIN_ID, else one of its own)", (0, 232)),
    "node_output": ("screen", "where node output goes besides OUT/logs: screen | log", None),
}  # fmt: skip

NODES = ("trajectory_player", "gms_analyzer", "hq_monitor", "mcap_recorder", "rerun_recorder")


class LaunchArgumentError(InputError):
    """A launch argument of the wrong type or out of range; str() names it."""


def number(args: dict[str, str], name: str) -> float | None:
    text = args[name].strip()
    if not text:
        return None
    lo, hi = ARGUMENTS[name][2]
    try:
        value = float(text)
    except ValueError:
        raise LaunchArgumentError(f"launch argument {name}:={text!r} is not a number") from None
    if not (math.isfinite(value) and lo <= value <= hi):
        raise LaunchArgumentError(f"launch argument {name}:={text} is outside [{lo:g}, {hi:g}]")
    return value


def flag(args: dict[str, str], name: str) -> bool:
    text = args[name].strip().lower()
    if text not in ("true", "false"):
        raise LaunchArgumentError(f"launch argument {name}:={args[name]!r} must be true or false")
    return text == "true"


def port(args: dict[str, str], name: str) -> tuple[bool, int | None]:
    """(asked for, port or None for the default)."""
    text = args[name].strip()
    if text in ("", "false"):
        return False, None
    if text in ("default", "true"):
        return True, None
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise LaunchArgumentError(f"launch argument {name}:={text!r}: a TCP port is 1..65535")
    return True, int(text)


def node_params(items: list[str], what: str = "--node-param") -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for item in items:
        node, sep, param = item.partition(":")
        if not sep or node not in NODES or ":=" not in param or param.startswith(":="):
            raise LaunchArgumentError(
                f"{what} {item}: expected NODE:NAME:=VALUE, NODE one of {', '.join(NODES)}"
            )
        out.setdefault(node, []).append(param)
    return out


def record_topics(names: list[str]) -> list[str]:
    """Topic names as absolute names (relative ones are in the suite's root namespace); one
    error line naming a name that is not a valid ROS topic name."""
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name

    out = []
    for name in names:
        full = name if name.startswith("/") else "/" + name
        try:
            validate_full_topic_name(full)
        except InvalidTopicNameException as exc:
            reason = str(exc).splitlines()[0].rstrip(":")
            raise LaunchArgumentError(f"--record-topic {name!r}: {reason}") from None
        out.append(full)
    return out


def trajectory(text: str) -> str:
    """The trajectory argument as a path: a shipped name (config/trajectories/NAME.csv, the
    core's one definition, ``resolve_trajectory``) or a path as given; '' stays ''."""
    from reentry_gms.io.trajectory_file import resolve_trajectory

    text = text.strip()
    if not text:
        return ""
    try:
        return str(resolve_trajectory(text))
    except InputError as exc:
        raise LaunchArgumentError(f"trajectory {exc}") from None


def options(args: dict[str, str]):
    """LaunchOptions from the launch configurations (strings)."""
    from reentry_advisory.supervisor.launcher import LaunchOptions

    rtf, rate = number(args, "rtf"), number(args, "rate")
    params = args["params"].strip()
    if params and not Path(params).is_file():
        raise LaunchArgumentError(f"{params}: params file: no such file")
    disp = args["dispersion_summary"].strip()
    if disp and not Path(disp).expanduser().is_file():
        raise LaunchArgumentError(f"launch argument dispersion_summary:={disp}: no such file")
    domain = number(args, "domain_id")
    view, view_port = port(args, "view")
    fox, fox_port = port(args, "foxglove")
    output = args["node_output"].strip()
    if output not in ("screen", "log"):
        raise LaunchArgumentError(f"launch argument node_output:={output!r}: screen or log")
    return LaunchOptions(
        trajectory=trajectory(args["trajectory"]),
        rate_hz=rate,
        rtf=rtf,
        out=Path(args["out"]).expanduser(),
        record=flag(args, "record"),
        domain_id=None if domain is None else int(domain),
        params_file=Path(params) if params else None,
        start_time=number(args, "start_time"),
        end_time=number(args, "end_time"),
        dispersion_summary=Path(disp).expanduser() if disp else None,
        record_timeout_s=number(args, "record_timeout") or 300.0,
        stall_timeout_s=number(args, "stall_timeout") or STALL_S,
        node_params=node_params([p for p in args["node_param"].split(";") if p.strip()]),
        record_topics=record_topics([t for t in args["record_topic"].split(",") if t.strip()]),
        strict=flag(args, "strict"),
        standby=flag(args, "standby"),
        network=flag(args, "network"),
        view=view,
        view_port=view_port,
        foxglove=fox,
        foxglove_port=fox_port,
        namespace=args["namespace"].strip().strip("/"),
        node_output=output,
    )
