"""Foundation: the workspace layout `ros2 run` relies on, and a node process talking over DDS."""

from __future__ import annotations

import os

import yaml

from tests.ros.harness import EXE_DIR, INSTALL, NodeProcess


def test_ament_index_marker_and_executable_layout():
    marker = (
        INSTALL
        / "reentry_advisory"
        / "share"
        / "ament_index"
        / "resource_index"
        / "packages"
        / "reentry_advisory"
    )
    assert marker.is_file(), "ament resource index marker missing: ros2 run cannot find the package"
    assert (INSTALL / "reentry_advisory" / "share" / "reentry_advisory" / "package.xml").is_file()
    exe = EXE_DIR / "trajectory_player"
    assert exe.is_file() and os.access(exe, os.X_OK)
    from ament_index_python.packages import get_package_prefix

    assert get_package_prefix("reentry_advisory") == str(INSTALL / "reentry_advisory")
    assert get_package_prefix("reentry_msgs") == str(INSTALL / "reentry_msgs")


def test_generated_messages_import_and_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message
    from reentry_msgs.msg import FlightState

    msg = FlightState(mission_time=12.5, speed=7500.0, sequence=3)
    back = deserialize_message(serialize_message(msg), FlightState)
    assert back == msg


def test_player_process_publishes_flight_states_over_dds(ros, domain_id, synthetic_trajectory_csv):
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    got: list[FlightState] = []
    ros.node.create_subscription(FlightState, "/reentry/flight_state", got.append, qos.STREAM)
    player = NodeProcess(
        "trajectory_player",
        "-p",
        f"trajectory_file:={synthetic_trajectory_csv}",
        "-p",
        "real_time_factor:=20.0",
        "-p",
        "start_paused:=false",
        domain_id=domain_id,
    )
    try:
        assert ros.spin_until(lambda: len(got) >= 20, timeout=30), player.output
    finally:
        player.stop()
    assert got[0].reference_length == 71.14
    seqs = [m.sequence for m in got]
    assert seqs == sorted(seqs)
    assert all(m.speed > 0 for m in got)


def test_params_file_is_honoured(ros, domain_id, synthetic_trajectory_csv, tmp_path):
    """--ros-args --params-file sets the node's parameters (here: start time and rate)."""
    from reentry_advisory.ros import qos
    from reentry_msgs.msg import FlightState

    params = tmp_path / "player.yaml"
    params.write_text(
        yaml.safe_dump(
            {
                "trajectory_player": {
                    "ros__parameters": {
                        "trajectory_file": str(synthetic_trajectory_csv),
                        "start_time": 40.0,
                        "rate_hz": 4.0,
                        "real_time_factor": 10.0,
                    }
                }
            }
        )
    )
    got: list[FlightState] = []
    ros.node.create_subscription(FlightState, "/reentry/flight_state", got.append, qos.STREAM)
    player = NodeProcess("trajectory_player", "--params-file", str(params), domain_id=domain_id)
    try:
        assert ros.spin_until(lambda: len(got) >= 5, timeout=30), player.output
    finally:
        player.stop()
    assert got[0].mission_time >= 40.0
    steps = {round(b.mission_time - a.mission_time, 6) for a, b in zip(got, got[1:], strict=False)}
    assert steps == {0.25}


def test_missing_trajectory_file_exits_2_naming_the_file(domain_id, tmp_path):
    missing = tmp_path / "nope.csv"
    p = NodeProcess("trajectory_player", "-p", f"trajectory_file:={missing}", domain_id=domain_id)
    assert p.wait(timeout=30) == 2
    assert str(missing) in p.output


def test_core_bar_sources_equal_the_message_constants():
    """The core's window (reentry_gms.advisory.window) names bar sources with the values of
    StabilityAdvisory.SOURCE_*: the node copies them into the message unchanged."""
    from reentry_msgs.msg import StabilityAdvisory as SA

    from reentry_gms.advisory import window

    for name in ("HISTORY", "NOW", "PLAN", "PREDICTOR"):
        assert getattr(window, f"SOURCE_{name}") == getattr(SA, f"SOURCE_{name}"), name
