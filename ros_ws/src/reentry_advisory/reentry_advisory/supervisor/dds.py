"""The DDS environment of a run: its ROS domain, discovery kept on this machine (or not), and
the environment every node process of the suite gets."""

from __future__ import annotations

import os
from pathlib import Path

from reentry_advisory.ros.lifeline import LIFELINE_ENV
from reentry_gms.errors import InputError
from reentry_gms.paths import config_dir

PACKAGE = "reentry_advisory"
CONSOLE_FORMAT = "[{severity}] [{time}] [{name}]: {message}"


def exe_dir() -> Path:
    """install/reentry_advisory/lib/reentry_advisory (what `ros2 run` looks in)."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE


def default_params_file() -> Path:
    """share/reentry_advisory/config/advisory.yaml through the ament index (the installed copy
    of config/advisory.yaml); the repository's config/ where the package is not installed."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        installed = Path(get_package_share_directory(PACKAGE)) / "config" / "advisory.yaml"
    except PackageNotFoundError:
        installed = None
    return (
        installed
        if installed is not None and installed.is_file()
        else config_dir() / "advisory.yaml"
    )


def own_domain_id() -> int:
    """A domain of its own where ROS_DOMAIN_ID is not set: 43..101 (inside the 0..101 the ROS 2
    docs recommend, away from 0 and env.sh's default 42)."""
    return 43 + os.getpid() % 59


def domain_id_from_env() -> int | None:
    """An exported ROS_DOMAIN_ID (None if unset or empty); not an integer in 0..232: InputError."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None
    if not text.isdigit() or int(text) > 232:
        raise InputError(f"ROS_DOMAIN_ID={text!r}: must be an integer in 0..232")
    return int(text)


def dds_env(network: bool = False) -> dict[str, str | None]:
    """The DDS variables of a run (None: removed from the environment).

    Localhost (the default): config/fastdds_localhost.xml (shared memory and loopback UDP only,
    initial peers 127.0.0.1, no multicast), and no ROS_STATIC_PEERS, discovery server or
    ROS_LOCALHOST_ONLY, whatever the calling shell says. The discovery range is SYSTEM_DEFAULT
    (the profile decides): rmw_fastrtps' LOCALHOST range adds a UDP transport of its own on every
    interface (sockets on 0.0.0.0 and the eth0 address, measured), which the profile's loopback
    allowlist would not cover. Network (``--network``): discovery range SUBNET, the caller's
    FASTRTPS_DEFAULT_PROFILES_FILE or config/fastdds_network.xml (the builtin transports on
    every interface), ROS_STATIC_PEERS as the caller set it."""
    if network:
        profile = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or str(
            config_dir() / "fastdds_network.xml"
        )
        return {
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
            "FASTRTPS_DEFAULT_PROFILES_FILE": profile,
        }
    return {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
        "FASTRTPS_DEFAULT_PROFILES_FILE": str(config_dir() / "fastdds_localhost.xml"),
        "ROS_LOCALHOST_ONLY": None,
        "FASTDDS_DEFAULT_PROFILES_FILE": None,
        "ROS_STATIC_PEERS": None,
        "ROS_DISCOVERY_SERVER": None,
        "ROS_SUPER_CLIENT": None,
    }


def apply_env(env: dict | os._Environ, changes: dict[str, str | None]) -> None:
    for key, value in changes.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value


def node_env(domain_id: int, network: bool = False) -> dict[str, str]:
    env = dict(os.environ)  # keeps the ROS wheels' bootstrap variables (see notes)
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        PYTHONUNBUFFERED="1",
        RCUTILS_LOGGING_BUFFERED_STREAM="0",
        RCUTILS_CONSOLE_OUTPUT_FORMAT=CONSOLE_FORMAT,
    )
    env[LIFELINE_ENV] = str(os.getpid())  # the child dies with this process (lifeline.py)
    apply_env(env, dds_env(network))
    return env
