"""Message <-> core conversions. No computation here beyond copying and unit-free reshaping."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from builtin_interfaces.msg import Time

from reentry_gms.trajectory_io import COLUMNS, Trajectory
from reentry_msgs.msg import FlightState, TrajectoryPlan

# FlightState / TrajectoryPlan field for each trajectory column (t is mission_time).
FIELD = {c: ("mission_time" if c == "t" else c) for c in COLUMNS}


def stamp(t: float) -> Time:
    """ROS Time for a mission time t [s] (mission time starts at ROS time 0)."""
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nsec)


def seconds(time_msg: Time) -> float:
    """[s] of a builtin_interfaces/Time."""
    return time_msg.sec + time_msg.nanosec * 1e-9


def flight_state_msg(sample: Mapping[str, float], reference_length: float, sequence: int) -> FlightState:
    """FlightState from one interpolated trajectory sample (a mapping column -> value, SI)."""
    msg = FlightState()
    msg.stamp = stamp(float(sample["t"]))
    msg.sequence = int(sequence) & 0xFFFFFFFF
    msg.reference_length = float(reference_length)
    for column, field in FIELD.items():
        setattr(msg, field, float(sample[column]))
    return msg


def flight_state_dict(msg: FlightState) -> dict[str, float]:
    """The trajectory-column mapping of a FlightState (inverse of flight_state_msg)."""
    return {column: float(getattr(msg, field)) for column, field in FIELD.items()}


def plan_msg(traj: Trajectory, source: str = "") -> TrajectoryPlan:
    msg = TrajectoryPlan()
    msg.stamp = stamp(float(traj.t[0]))
    msg.source = source or traj.source
    msg.reference_length = float(traj.reference_length)
    for column, field in FIELD.items():
        setattr(msg, field, np.asarray(traj.data[column], dtype=float))
    return msg


def plan_trajectory(msg: TrajectoryPlan) -> Trajectory:
    data = {column: np.asarray(getattr(msg, field), dtype=float) for column, field in FIELD.items()}
    return Trajectory(data, float(msg.reference_length), source=msg.source)
