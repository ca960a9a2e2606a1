"""QoS profiles of the suite, one per kind of topic (docs/nodes.md states which is used where)."""

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

# Per-sample streams (flight state, stability, modes, handling qualities): reliable, so the
# integration tests can demand zero loss. The depth is also the publisher's history: a reliable
# KEEP_LAST writer overwrites samples a starved reader has not acknowledged yet, which lost 2,485
# flight states to the analyzer in a 100x run on a loaded machine with depth 1000. 20,000 holds
# a whole 10 Hz entry (19,641 states), so a lagging reader (a recorder) lags instead of losing;
# memory is used only for what is unacknowledged.
STREAM = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=20000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# The plan: latched (transient-local, reliable), so a node that starts or restarts late gets it.
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# /clock: reliable keeps replay exact. The depth is the writer's history too: with 100 a lagging
# recorder lost 18 of 1,340 /clock messages of a 100x run on a loaded machine; a whole run's
# /clock (at most clock_max_hz per wall second) fits in STREAM's depth.
CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=STREAM.depth,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# /diagnostics: diagnostic_updater's profile (reliable, volatile, depth 100), as ROS 2 tools and
# diagnostic_aggregator expect: a late joiner (`ros2 topic echo --once`) gets the next, current
# status, never a backlog of old ones. Every status is periodic and carries the node's whole
# state (counters, ``ready``), so what the launcher and the player wait for comes with the next
# one; a recorder misses what a node sent before they matched, which the accounting tells from
# loss by the status's own number (``diagnostics_published``: accounting.DiagStatuses).
DIAGNOSTICS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

# /rosout: the profile rcl's logger publishes with (rcl_qos_profile_rosout_default: reliable,
# transient-local, depth 1000, lifespan 10 s), so a recorder gets the log lines of a node's start.
ROSOUT = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    lifespan=Duration(seconds=10),
)
