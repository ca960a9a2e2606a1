"""The ROS 2 side of the reentry advisory: thin rclpy nodes over the reentry_gms core library.

Laid out by concept (the import direction is checked by tests/core/test_layering.py):

- ``nodes/``: the node executables (trajectory_player, gms_analyzer, hq_monitor, bag_replay,
  foxglove_bridge);
- ``recorders/``: mcap_recorder and rerun_recorder and their shared runtime (the Rerun review
  they log is the core's ``reentry_gms.review``);
- ``ros/``: the helper layer every process uses (conversions, QoS, parameters, diagnostics,
  readiness, the node main, warm standby);
- ``bag/``: rosbag2-compatible MCAP bags without ROS (schemas, writer, reader, recover);
- ``supervisor/``: the run's supervision inside launch (start order, standby, liveness, the
  ordered stop, the accounting);
- ``live/``: live viewing (Rerun web viewer, Foxglove), no ROS import;
- ``cli/``: the ``reentry-advisory`` command and its verbs.
"""

import os as _os

if _os.environ.get("REENTRY_STANDBY") == "1":  # a warm spare: see standby.catch_early_signals
    from reentry_advisory.ros import standby as _standby

    _standby.catch_early_signals()
