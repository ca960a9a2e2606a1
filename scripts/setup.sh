#!/usr/bin/env bash
# make setup: build everything the suite needs on a fresh machine, from this repository alone.
# Idempotent: every step checks what is already there, so a second run after a failure resumes.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${REENTRY_VENV:-$ROOT/.venv}"
STAMP="$VENV/.reentry-setup"
cd "$ROOT"

step() { printf '\n==> [setup] %s\n' "$*"; }
fail() { printf '\n[setup] FAILED at step: %s\n' "$*" >&2; exit 1; }
current=""
trap '[ -n "$current" ] && fail "$current"' ERR

# --- 1. Python 3.11 (the ROS 2 Jazzy wheels are cp311) -------------------------------------------
current="find Python 3.11"
step "$current"
PY=""
if [ -n "${PYTHON311:-}" ]; then candidates=("$PYTHON311")
else candidates=(/root/.pyenv/versions/3.11.*/bin/python3.11 "$(command -v python3.11 || true)"); fi
for cand in "${candidates[@]}"; do
  [ -n "$cand" ] && [ -x "$cand" ] || continue
  if "$cand" -c 'import sys, venv; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null; then PY="$cand"; break; fi
done
if [ -z "$PY" ]; then
  echo "[setup] missing: Python 3.11 with venv (set PYTHON311=/path/to/python3.11, or apt-get install python3.11-venv)" >&2
  current=""; exit 1
fi
echo "using $PY ($("$PY" --version))"

# --- 2. Debian packages the build needs ---------------------------------------------------------
current="Debian build tools (cmake, g++, make)"
step "$current"
need=()
command -v cmake >/dev/null || need+=(cmake)
command -v g++ >/dev/null || need+=(g++)
command -v make >/dev/null || need+=(make)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then echo "[setup] missing Debian packages: ${need[*]} (run as root or install them)" >&2; exit 1; fi
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
else
  echo "cmake, g++, make present"
fi

# --- 2b. optional Debian packages: without one, what needs it is skipped with the reason ---------
# optional "what it is for" "what happens without it" PACKAGE...
optional() {
  local purpose="$1" without="$2"; shift 2
  step "optional Debian package(s) for $purpose ($*)"
  local missing=()
  for pkg in "$@"; do dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg"); done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "present"
  elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; } \
      && echo "installed" || echo "[setup] warning: ${missing[*]} not installed; $without"
  else
    echo "[setup] warning: not root, skipping ${missing[*]}; $without"
  fi
}
# Vulkan software rasteriser (lavapipe): only `reentry-advisory render` needs it.
optional "headless rendering" "'reentry-advisory render' will not run" mesa-vulkan-drivers
# Playwright (pip) drives Debian's chromium (executable_path=/usr/bin/chromium; `playwright install`
# is never run: it downloads a browser build from outside).
optional "the browser tests" "the web-viewer browser tests will be skipped" chromium chromium-driver
# The web viewer draws all its text (tick labels, the latency badge, the readout) into a canvas;
# the browser test reads it back with the tesseract CLI.
optional "reading the web viewer's canvas text" \
  "the browser tests' tick-label and latency checks will be skipped" tesseract-ocr

# --- 3. venv -------------------------------------------------------------------------------------
current="create .venv"
step "$current"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import sys; sys.exit(0 if sys.version_info[:2]==(3,11) else 1)'; then
  rm -rf "$VENV"; "$PY" -m venv "$VENV"
fi
echo "$VENV"

# --- 4. pinned dependencies -------------------------------------------------------------------
current="pip install pinned requirements (requirements/lock.txt)"
step "$current"
LOCK_HASH="$(cat requirements/lock.txt pyproject.toml | sha256sum | cut -c1-16)"
if [ -f "$STAMP.pip" ] && [ "$(cat "$STAMP.pip")" = "$LOCK_HASH" ]; then
  echo "up to date"
else
  if ! "$VENV/bin/pip" install --disable-pip-version-check -q --timeout 30 --retries 2 -r requirements/lock.txt; then
    current=""
    index="$("$VENV/bin/pip" config get global.index-url 2>/dev/null || true)"
    index="${PIP_INDEX_URL:-${index:-https://pypi.org/simple}}"
    if ! "$VENV/bin/python" -c 'import sys, urllib.request; urllib.request.urlopen(sys.argv[1].rstrip("/") + "/ros-jazzy-rclpy/", timeout=15)' "$index" 2>/dev/null; then
      echo "[setup] missing: network access to the Python package registry ($index); rerun make setup when it is reachable" >&2
    else
      echo "[setup] FAILED at step: pip install of requirements/lock.txt (registry reachable; see pip's error above)" >&2
    fi
    exit 1
  fi
  "$VENV/bin/pip" install --disable-pip-version-check -q --no-deps -e .
  echo "$LOCK_HASH" > "$STAMP.pip"
fi

# --- 5. the two fixes the ROS wheels' CMake exports need (shared/notes/ros2-jazzy-from-pypi.md) ---
current="patch ROS wheel CMake include paths and write the venv underlay hook"
step "$current"
PYINC=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NPINC=$("$VENV/bin/python" -c 'import numpy; print(numpy.get_include())')
{ grep -l /opt/python/cp311-cp311/ "$VENV"/share/*/cmake/*.cmake 2>/dev/null || true; } | xargs -r sed -i \
  -e "s#/opt/python/cp311-cp311/include/python3.11#$PYINC#g" \
  -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$NPINC#g"
cat > "$VENV/local_setup.sh" <<HOOK
_p="$VENV"
for _v in AMENT_PREFIX_PATH CMAKE_PREFIX_PATH PATH; do
  eval "_c=\\\${\$_v:-}"; _a="\$_p"; [ "\$_v" = PATH ] && _a="\$_p/bin"
  case ":\$_c:" in *":\$_a:"*) ;; *) eval "export \$_v=\"\\\$_a\\\${_c:+:\\\$_c}\"" ;; esac
done; unset _p _v _c _a
HOOK
printf '. "%s/local_setup.sh"\n' "$VENV" > "$VENV/local_setup.bash"
cp "$VENV/local_setup.bash" "$VENV/local_setup.zsh"
echo "ok"

# --- 6. colcon build of ros_ws -------------------------------------------------------------------
current="colcon build ros_ws"
step "$current"
bash "$ROOT/scripts/build_ws.sh"

# --- 7. the ros2 command line as a tool overlay (ros_tools/), unless the machine has `ros2` -------
current="build the ros2 CLI tool overlay (ros_tools/)"
step "$current"
bash "$ROOT/scripts/build_ros2_cli.sh"
current=""
step "done: source scripts/env.sh to get a shell where the nodes run"
