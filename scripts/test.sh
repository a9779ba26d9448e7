#!/usr/bin/env bash
# The test command: sets up what it needs on a fresh machine (scripts/setup.sh), then
# runs the whole suite. Extra arguments go to pytest (e.g. -k control, -x).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
export FASTDDS_BUILTIN_TRANSPORTS=UDPv4 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export MPLBACKEND=Agg
exec "$ROOT/.venv/bin/python" -m pytest "$@"
