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

# /diagnostics: diagnostic_updater's depth and reliability, but transient-local (as rcl's /rosout):
# a node's first statuses go out while it may not have discovered the recorders yet, and a
# volatile writer gives a late-matched reader nothing (found: the player's status #1 missing
# from the bag, a LOSS line, at load 8-10). A transient-local writer still serves volatile
# readers (ros2 topic echo, diagnostic_aggregator); a volatile writer elsewhere does not match
# the suite's transient-local readers.
DIAGNOSTICS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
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
