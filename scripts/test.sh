#!/usr/bin/env bash
# The test command: sets up what it needs on a fresh machine (scripts/setup.sh: the venv;
# scripts/setup_firmware.sh: the ARM toolchain, QEMU and cmocka from Debian's packages, as
# root), builds and unit-tests the firmware (make -C firmware all: host tests with the golden
# vectors and the fuzz, the TM4C1294 image with its size check, the QEMU image), then runs the
# whole pytest suite, the firmware's conformance suite in QEMU included.
# Under CI=true (or WBRD_NO_SKIPS=1) a missing toolchain fails the run (scripts/firmware_toolchain.sh)
# and every pytest skip is a failure (tests/no_skips.py).
# Extra arguments go to pytest (e.g. -k control, -x).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
rc=0
bash scripts/firmware_toolchain.sh || rc=$?
if [[ $rc -eq 0 ]]; then
  echo "[test] firmware: make -C firmware all (host unit tests, TM4C1294 and QEMU images)" >&2
  make -s -C firmware all
  export WBRD_REQUIRE_FIRMWARE=1      # the firmware tests must run, not skip
elif [[ $rc -ne 1 ]]; then
  exit "$rc"                          # CI=true without the toolchain: a failure, not a skip
fi
bash scripts/setup_node.sh || { rc=$?; [[ $rc -eq 1 ]] || exit "$rc"; }   # Node.js + Foxglove's client (CI: required)
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
export FASTDDS_BUILTIN_TRANSPORTS=UDPv4 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/fastdds.xml"   # writer heartbeat 0.1 s
export MPLBACKEND=Agg
exec "$ROOT/.venv/bin/python" -m pytest "$@"
