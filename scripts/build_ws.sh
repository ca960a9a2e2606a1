#!/usr/bin/env bash
# colcon build of ros_ws against .venv. Serialised with flock, so concurrent callers never clash.
# --symlink-install: edits to the nodes' Python take effect without a rebuild (new executables
# in setup.py still need one).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${REENTRY_VENV:-$ROOT/.venv}"
cd "$ROOT/ros_ws"
set +u; . "$VENV/local_setup.sh"; set -u
exec flock "$ROOT/ros_ws/.colcon.lock" colcon --log-base log build --symlink-install \
  --event-handlers console_cohesion- summary+ \
  --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF "$@"
