#!/usr/bin/env bash
# The main job: set up (first run only), then the twin walks through the whole node graph
# (wbrd_sim -> camera images -> wbrd_camera -> joint_states -> wbrd_controller -> command
# + pumps -> wbrd_sim), every topic recorded to an MCAP bag; at the end a report of the
# run (tracking error, energy, distance advanced) and a plot.
# Extra arguments go to ros2_ws/wbrd_graph.sh (e.g. --controller pd --cycles 1).
# `scripts/walk_twin.sh hil [...]`: the same walk in hardware-in-the-loop: the hw graph
# (camera node, controller, bridge on a serial port, recorder) with the twin behind the
# serial link as robot + board (graph mode hil, gait started on the first measurement).
# `scripts/walk_twin.sh hil --board qemu|tm4c-emu|/dev/ttyACM0`: the board is the firmware
# (QEMU image, the TM4C1294 image under wbrd_tiva_emu, a LaunchPad) and the twin the plant,
# applying what the board reports it applied (docs/hardware.md, "HIL on the firmware board").
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
BAGS="${WBRD_BAGS:-$ROOT/bags/runs}"   # where the runs go (tests point it elsewhere)
mkdir -p "$BAGS"
before="$(ls -1 "$BAGS" 2>/dev/null | sort)"
set +e
if [[ "${1:-}" == "hil" ]]; then
  shift
  bash ros2_ws/wbrd_graph.sh hil --start --bag-dir "$BAGS" "$@"
else
  bash ros2_ws/wbrd_graph.sh sim --bag-dir "$BAGS" "$@"
fi
rc=$?
set -e
bag="$(comm -13 <(echo "$before") <(ls -1 "$BAGS" | sort) | tail -1)"
if [[ -n "$bag" ]]; then
  echo "[walk] report of $BAGS/$bag:" >&2
  "$ROOT/.venv/lib/wbrd_bag/wbrd_report" "$BAGS/$bag" || true
fi
exit "$rc"
