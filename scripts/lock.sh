#!/usr/bin/env bash
# Regenerate requirements/lock.txt from requirements/base.txt in a scratch venv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
PY="${PYTHON311:-$(ls /root/.pyenv/versions/3.11.*/bin/python3.11 2>/dev/null | head -1)}"
"$PY" -m venv "$TMP/v"
"$TMP/v/bin/pip" install -q -r "$ROOT/requirements/base.txt"
{ sed -n 1,3p "$ROOT/requirements/lock.txt"
  "$TMP/v/bin/pip" freeze | grep -vE '^(rosidl_[a-z_]+|rclpy|rcutils|rmw_[a-z_]+|ament_[a-z_]+|[a-z_]+_(msgs|srvs|interfaces))==' | grep -vE '^(-e|#|wget==)'; } > "$TMP/lock"
mv "$TMP/lock" "$ROOT/requirements/lock.txt"
echo "wrote requirements/lock.txt"
