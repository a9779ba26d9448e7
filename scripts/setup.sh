#!/usr/bin/env bash
# Set up everything the project needs on a fresh machine, idempotently:
#   .venv (Python 3.11) <- requirements.lock, the wbrd_interfaces messages (colcon, into
#   .venv), then the src/wbrd_* Python packages (editable).
# A second run with nothing changed returns in well under a second.
# Usage: scripts/setup.sh [--force]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY="${WBRD_PYTHON:-python3}"
cd "$ROOT"

stamp_now() {
  cat requirements.lock scripts/setup.sh scripts/build_interfaces.sh src/*/setup.py src/*/setup.cfg \
    src/*/package.xml src/wbrd_interfaces/CMakeLists.txt src/wbrd_interfaces/msg/*.msg src/wbrd_interfaces/srv/*.srv \
    | sha256sum | cut -d' ' -f1
}
STAMP="$(stamp_now)"
compile_sources() {
  # Byte-compile the project's own modules (editable installs: imported from src/). Python
  # then loads them from __pycache__ instead of compiling every module at every process
  # start, which it otherwise does where PYTHONDONTWRITEBYTECODE is set (~0.15 s per node or
  # run on the 2-core box). Up-to-date files are skipped; an edited file is compiled again at
  # the next set-up (until then Python compiles it from source, as before).
  "$VENV/bin/python" -m compileall -q src >/dev/null 2>&1 || true
}
if [[ "${1:-}" != "--force" && -x "$VENV/bin/python" && -f "$VENV/.wbrd-stamp" \
      && "$(cat "$VENV/.wbrd-stamp")" == "$STAMP" ]]; then
  compile_sources
  exit 0
fi

echo "[setup] creating $VENV with $($PY --version 2>&1)" >&2
"$PY" -c 'import sys; assert sys.version_info[:2] == (3, 11), "WBRD needs Python 3.11 (ROS 2 Jazzy wheels)"'
[[ -x "$VENV/bin/python" ]] || "$PY" -m venv "$VENV"
# setuptools < 80: newer releases break colcon's ament_python builds.
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "setuptools==65.5.0" "wheel==0.48.0"
echo "[setup] installing requirements.lock (ROS 2 Jazzy wheels, numpy, scipy, OpenCV, pybullet, mcap ...)" >&2
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -r requirements.lock
echo "[setup] building the wbrd_interfaces messages (colcon, into .venv)" >&2
mkdir -p "$VENV/.wbrd-build"
bash scripts/build_interfaces.sh "$VENV"
echo "[setup] installing the wbrd Python packages (editable)" >&2
args=()
for pkg in src/wbrd_*; do [[ -f "$pkg/setup.py" ]] && args+=(-e "$pkg"); done
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation "${args[@]}"
compile_sources
echo "$STAMP" > "$VENV/.wbrd-stamp"
echo "[setup] done: $(du -sh "$VENV" | cut -f1) in .venv" >&2
