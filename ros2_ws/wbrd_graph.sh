#!/usr/bin/env bash
# Start the WBRD node graph, one process per node (`ros2 run <pkg> <exe>`, or the identical
# installed executable on pip-only machines), and stop it cleanly:
#
#   ros2_ws/wbrd_graph.sh [sim|hw|replay] [options]     (--help lists them; --dry-run prints
#                                                        every node's command line)
#
# A thin wrapper: the launcher (python -m wbrd_launch.launcher) holds the node table, the
# options and the process work. `exec`, so this script's pid IS the launcher's: Ctrl-C,
# SIGTERM, kill -9 or closing the terminal reach it directly, and no node outlives it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="$ROOT/.venv/bin/python"   # pip-only machines (scripts/setup.sh)
[[ -x "$PY" ]] || PY="python3"  # a full ROS 2 install with this workspace sourced
export WBRD_GRAPH_PROG="$(basename "$0")"
exec "$PY" -m wbrd_launch.launcher "$@"
