"""Localhost means localhost. What was found: the suite's sockets bound 0.0.0.0;
a participant using only the eth0 address discovered hq_monitor and received /diagnostics;
ROS_STATIC_PEERS passed through the launcher; the headless render viewer listened on 0.0.0.0.

The DDS test uses this machine's own non-loopback address only (traffic to it stays on this
host): a probe participant whose Fast DDS profile allows only that address (unicast, no
multicast, initial peer that address) must not discover a suite node started as the launcher
starts it, while a loopback probe does (the positive control on the suite side), and the same
eth0 probe does discover a node that is reachable on eth0 (the positive control on the probe
side: the probe can see what is there to see).
"""

from __future__ import annotations

import ipaddress
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.ros.harness import ROOT, NodeProcess

PROBE = Path(__file__).with_name("dds_probe.py")


def non_loopback_ipv4() -> str | None:
    """This machine's first global IPv4 address (e.g. eth0's), None if it has none."""
    out = subprocess.run(
        ["ip", "-4", "-o", "addr", "show", "scope", "global"], capture_output=True, text=True
    ).stdout
    m = re.search(r"inet (\d+\.\d+\.\d+\.\d+)/", out)
    return m.group(1) if m else None


def interface_only_profile(path: Path, address: str) -> Path:
    """A Fast DDS profile that uses ``address`` alone: UDPv4 allowlist, unicast locators, initial
    peer; no multicast (nothing is sent to a group, so nothing leaves this host)."""
    loc = f"<locator><udpv4><address>{address}</address></udpv4></locator>"
    path.write_text(
        f"""<?xml version="1.0" encoding="UTF-8"?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>only_this_interface</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>{address}</address></interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="interface_only" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>only_this_interface</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>{loc}</initialPeersList>
        <metatrafficUnicastLocatorList>{loc}</metatrafficUnicastLocatorList>
      </builtin>
      <defaultUnicastLocatorList>{loc}</defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
"""
    )
    return path


def interface_env(domain_id: int, profile: Path) -> dict[str, str]:
    from reentry_advisory.supervisor.dds import node_env

    env = node_env(domain_id)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # the profile alone decides
    return env


def udp_sockets(pid: int) -> list[str]:
    """Local addresses of the UDP sockets of process ``pid`` (ss -uanp)."""
    out = subprocess.run(["ss", "-uanp"], capture_output=True, text=True).stdout
    return [ln.split()[3] for ln in out.splitlines() if f"pid={pid}," in ln]


def tcp_listeners(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port`` (ss -tln)."""
    out = subprocess.run(["ss", "-tln"], capture_output=True, text=True).stdout
    return [a for a in (ln.split()[3] for ln in out.splitlines()[1:]) if a.endswith(f":{port}")]


def _is_loopback(addr: str) -> bool:
    host = addr.rsplit(":", 1)[0].strip("[]")
    return ipaddress.ip_address(host).is_loopback


def _probe(env: dict[str, str], *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(PROBE), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=str(ROOT),
    )


def _result(p: subprocess.Popen) -> dict:
    out, err = p.communicate(timeout=120)
    lines = [ln for ln in out.splitlines() if ln.startswith("{")]
    assert lines, (out, err)
    return json.loads(lines[-1])


def test_a_participant_on_the_eth0_address_does_not_discover_the_suite(tmp_path, domain_id):
    from reentry_advisory.supervisor.dds import node_env

    address = non_loopback_ipv4()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address")
    eth_profile = interface_only_profile(tmp_path / "only_eth.xml", address)
    # The suite node as the launcher starts it (its environment, config/fastdds_localhost.xml).
    suite = NodeProcess(
        "trajectory_player", "-p", "start_paused:=true",
        domain_id=domain_id, env=node_env(domain_id),
    )  # fmt: skip
    # A node reachable on the eth0 address: what the probe must be able to find.
    reachable = NodeProcess(
        "trajectory_player", "-p", "start_paused:=true", "-r", "__node:=eth0_player",
        domain_id=domain_id, env=interface_env(domain_id, eth_profile),
    )  # fmt: skip
    try:
        for n in (suite, reachable):
            n.wait_for_line(lambda ln: "(paused)" in ln, timeout=90)
        loop = _probe(node_env(domain_id), "--want", "trajectory_player", "--plan",
                      "--duration", "40", "--after", "0")  # fmt: skip
        eth = _probe(interface_env(domain_id, eth_profile), "--want", "eth0_player",
                     "--avoid", "trajectory_player", "--plan",
                     "--duration", "40", "--after", "15")  # fmt: skip
        seen_loop, seen_eth = _result(loop), _result(eth)
        sockets = udp_sockets(suite.proc.pid)
    finally:
        suite.stop()
        reachable.stop()
    print(f"loopback probe: {seen_loop}")
    print(f"eth0 probe ({address}): {seen_eth}")
    print(f"suite node UDP sockets: {sockets}")
    # Positive controls: the loopback probe finds the suite and receives its plan; the eth0
    # probe finds the node reachable on eth0 and receives that one's plan.
    assert seen_loop["want_s"] is not None and seen_loop["plans_received"] == 1, seen_loop
    assert "eth0_player" not in seen_loop["nodes"]
    assert seen_eth["want_s"] is not None and seen_eth["plans_received"] == 1, seen_eth
    # The finding: the eth0 probe never sees the suite node, in 15 s past its own discovery.
    assert seen_eth["avoid_s"] is None and "trajectory_player" not in seen_eth["nodes"], seen_eth
    assert seen_eth["watched_s"] >= seen_eth["want_s"] + 15
    # No socket of the suite node is bound beyond loopback (was: 0.0.0.0 and the eth0 address).
    assert sockets and all(_is_loopback(a) for a in sockets), sockets


def test_launcher_environment_keeps_dds_on_this_machine(monkeypatch):
    from reentry_advisory.supervisor.dds import node_env

    monkeypatch.setenv("ROS_STATIC_PEERS", "192.0.2.99")
    monkeypatch.setenv("ROS_DISCOVERY_SERVER", "192.0.2.99:11811")
    monkeypatch.setenv("ROS_LOCALHOST_ONLY", "1")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", "/elsewhere/open.xml")
    env = node_env(7)
    for gone in ("ROS_STATIC_PEERS", "ROS_DISCOVERY_SERVER", "ROS_LOCALHOST_ONLY"):
        assert gone not in env
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].endswith("config/fastdds_localhost.xml")
    net = node_env(7, network=True)  # asked for: the caller's peers and profile pass
    assert net["ROS_STATIC_PEERS"] == "192.0.2.99"
    assert net["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert net["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/elsewhere/open.xml"


def test_launch_network_option_warns(tmp_path):
    """`launch --network` says what it opens before anything starts (here a missing params
    file: exit 2 right after the warning, no node started)."""
    p = subprocess.run(
        [str(ROOT / "bin" / "reentry-advisory"), "launch", "--network", "--out", str(tmp_path),
         "--params-file", str(tmp_path / "missing.yaml")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2, p.stderr
    warning, error = p.stderr.strip().splitlines()
    assert "--network" in warning and "no authentication" in warning
    assert "missing.yaml" in error


def test_headless_render_viewer_listens_on_loopback_only():
    """The viewer `render` spawns: every TCP listener on 127.0.0.1. Control: the SDK's own
    ViewerClient.spawn listens on 0.0.0.0 (what was found), so the check can fail."""
    from reentry_advisory.cli import render as cli_render
    from rerun.experimental import ViewerClient

    problem = cli_render.renderer_problem()
    if problem:
        pytest.skip(problem)
    exe = cli_render.rerun_cli()
    os.environ.setdefault("WGPU_BACKEND", "vulkan")
    listeners = {}
    for label, spawn in (
        ("render", lambda: cli_render.spawn_viewer(ViewerClient, exe)),
        ("sdk default", lambda: ViewerClient.spawn(headless=True, port=cli_render._free_port(),
                                                    hide_welcome_screen=True,
                                                    executable_path=exe)),
    ):  # fmt: skip
        viewer = spawn()
        try:
            viewer.get_state()  # answers once its gRPC server is up
            listeners[label] = tcp_listeners(int(viewer.url.rsplit(":", 1)[1].split("/")[0]))
        finally:
            viewer.quit()
    print(f"viewer TCP listeners: {listeners}")
    assert listeners["render"] and all(_is_loopback(a) for a in listeners["render"])
    assert any(not _is_loopback(a) for a in listeners["sdk default"])
