#!/usr/bin/env bash
# Static checks (part of .ci/run): ruff lint, ruff format check, mypy (configs: ruff.toml,
# mypy.ini). Sets up the venv first (scripts/setup.sh). `scripts/lint.sh --fix` applies
# ruff's safe fixes and formats the tree instead of checking.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
BIN="$ROOT/.venv/bin"
# every Python package of the project (src/<pkg>/<pkg>/; wbrd_interfaces is rosidl only)
PKGS=()
for d in src/wbrd_*/; do
  pkg="$(basename "$d")"
  [[ -d "$d$pkg" ]] && PKGS+=("$d$pkg")
done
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
