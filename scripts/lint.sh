#!/usr/bin/env bash
# Static checks (part of .ci/run): ruff lint, ruff format check, mypy (configs: ruff.toml,
# mypy.ini). Sets up the venv first (scripts/setup.sh). `scripts/lint.sh --fix` applies
# ruff's safe fixes and formats the tree instead of checking.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
BIN="$ROOT/.venv/bin"
PKGS=(src/wbrd_common/wbrd_common src/wbrd_control/wbrd_control src/wbrd_sim/wbrd_sim
      src/wbrd_vision/wbrd_vision src/wbrd_bridge/wbrd_bridge src/wbrd_bag/wbrd_bag
      src/wbrd_tiva_emu/wbrd_tiva_emu)
if [[ "${1:-}" == "--fix" ]]; then
  "$BIN/ruff" check --fix .
  "$BIN/ruff" format .
  exit 0
fi
echo "[lint] ruff check" >&2
"$BIN/ruff" check .
echo "[lint] ruff format --check" >&2
"$BIN/ruff" format --check .
echo "[lint] mypy" >&2
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
"$BIN/mypy" "${PKGS[@]}" benchmarks
echo "[lint] all checks passed" >&2
