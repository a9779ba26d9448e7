#!/usr/bin/env bash
# Start the WBRD node graph, one process per node, and stop it cleanly.
#
#   ros2_ws/wbrd_graph.sh [MODE] [options]
#
# Each node is started as
#   ros2 run <pkg> <exe> --ros-args -r __ns:=/wbrd --params-file config/<node>.yaml \
#       --params-file config/robot.yaml [--params-file EXTRA] [-p ...]
# where `ros2` is on PATH (a full ROS 2 Jazzy install with this workspace sourced), and
# otherwise as the identical installed executable <prefix>/lib/<pkg>/<exe> with the same
# arguments (prefix = $WBRD_PREFIX, else the project's .venv; that is where pip-only
# machines have no ros2 CLI).
#
# Ctrl-C / SIGTERM stops every node it started, in order (the twin or bridge first, the
# recorder last so nothing recorded is lost), and waits for them. If a node dies, the
# script names it, stops the rest and exits non-zero. When the controller exits 0 (its
# gait is done, exit_when_done) the rest is stopped and the script exits 0.
set -uo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$WS/.." && pwd)"
CONFIG="${WBRD_CONFIG_DIR:-$ROOT/config}"
PREFIX="${WBRD_PREFIX:-$ROOT/.venv}"
NS="/wbrd"

usage() {
  cat <<EOF
usage: $(basename "$0") [MODE] [options]

modes:
  sim      (default) the pybullet twin stands in for the robot and the camera
  hw       the real robot: bridge to the TIVA board on --port, camera on --video-device
  replay   play a recorded bag (--bag) back onto the graph, rosbag-style

options:
  --controller hadrc|pd|pid   control law (default: config/control.yaml)
  --cycles N                  gait cycles (default: config/control.yaml)
  --scenario FILE|NAME        twin scenario: a params file, or a name in config/scenarios/ (sim)
  --measurement image|joint_states
                              sim: camera images through the vision node (default), or
                              noisy ground truth straight to the controller
  --realtime                  sim: pace the twin to the wall clock (real_time_factor 1)
  --port DEV                  hw: serial port of the TIVA board (required in hw mode)
  --video-device DEV          hw: V4L2 camera (default /dev/video0)
  --start                     hw: start the gait on the first valid measurement (otherwise
                              call the service /wbrd/wbrd_controller/start_gait)
  --bag DIR                   replay: bag folder (required in replay mode)
  --rate R                    replay: playback speed factor (default 1.0)
  --params FILE               extra params file for every node (repeatable); key sections
                              "/**/<node name>:" since the nodes run in namespace /wbrd
  --no-record                 do not start the MCAP recorder
  --bag-dir DIR               where the recorder writes (default bags/runs)
  --domain ID                 ROS_DOMAIN_ID (default: \$ROS_DOMAIN_ID, else a random one per run)
  --duration SEC              stop the graph after SEC seconds of wall time
  --no-exit-when-done         keep running after the gait is done
  --log-dir DIR               node logs (default: a fresh directory under /tmp)
  -h, --help                  this text
EOF
}

die_usage() { echo "error: $*" >&2; usage >&2; exit 2; }

MODE="sim"
if [[ $# -gt 0 && "$1" != -* ]]; then MODE="$1"; shift; fi
case "$MODE" in sim|hw|replay) ;; *) die_usage "unknown mode '$MODE'";; esac

CONTROLLER="" CYCLES="" SCENARIO="" MEASUREMENT="image" REALTIME=0.0 PORT="" VIDEO="/dev/video0"
BAG="" RATE="1.0" HW_START=0 RECORD=1 BAG_DIR="$ROOT/bags/runs" DOMAIN="${ROS_DOMAIN_ID:-}" DURATION="" EXIT_DONE=1 LOG_DIR=""
EXTRA=()
need() { [[ $# -ge 2 && -n "$2" ]] || die_usage "$1 needs a value"; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --controller) need "$@"; CONTROLLER="$2"; shift 2;;
    --cycles) need "$@"; CYCLES="$2"; shift 2;;
    --scenario) need "$@"; SCENARIO="$2"; shift 2;;
    --measurement) need "$@"; MEASUREMENT="$2"; shift 2;;
    --realtime) REALTIME=1.0; shift;;
    --port) need "$@"; PORT="$2"; shift 2;;
    --video-device) need "$@"; VIDEO="$2"; shift 2;;
    --start) HW_START=1; shift;;
    --bag) need "$@"; BAG="$2"; shift 2;;
    --rate) need "$@"; RATE="$2"; shift 2;;
    --params) need "$@"; EXTRA+=("$2"); shift 2;;
    --no-record) RECORD=0; shift;;
    --bag-dir) need "$@"; BAG_DIR="$2"; shift 2;;
    --domain) need "$@"; DOMAIN="$2"; shift 2;;
    --duration) need "$@"; DURATION="$2"; shift 2;;
    --no-exit-when-done) EXIT_DONE=0; shift;;
    --log-dir) need "$@"; LOG_DIR="$2"; shift 2;;
    -h|--help) usage; exit 0;;
    *) die_usage "unknown option '$1'";;
  esac
done

case "$CONTROLLER" in ""|hadrc|pd|pid) ;; *) die_usage "--controller must be hadrc, pd or pid";; esac
case "$MEASUREMENT" in image|joint_states) ;; *) die_usage "--measurement must be image or joint_states";; esac
[[ -z "$CYCLES" || "$CYCLES" =~ ^[0-9]+$ ]] || die_usage "--cycles must be a whole number"
[[ "$RATE" =~ ^[0-9]+([.][0-9]+)?$ ]] || die_usage "--rate must be a positive number"
[[ "$RATE" == *.* ]] || RATE="$RATE.0"   # a double parameter
[[ -z "$DURATION" || "$DURATION" =~ ^[0-9]+([.][0-9]+)?$ ]] || die_usage "--duration must be a number of seconds"
if [[ "$MODE" == hw ]]; then
  [[ -n "$PORT" ]] || die_usage "hw mode needs --port DEV (the TIVA board's serial port)"
  [[ -e "$PORT" ]] || die_usage "serial port '$PORT' does not exist"
fi
if [[ "$MODE" == replay ]]; then
  [[ -n "$BAG" ]] || die_usage "replay mode needs --bag DIR"
  [[ -e "$BAG" ]] || die_usage "bag '$BAG' does not exist"
fi
if [[ -n "$SCENARIO" && ! -f "$SCENARIO" ]]; then
  [[ -f "$CONFIG/scenarios/$SCENARIO.yaml" ]] || die_usage "scenario '$SCENARIO' is neither a file nor a name in $CONFIG/scenarios/"
fi
[[ -z "$SCENARIO" || ! -f "$SCENARIO" ]] || SCENARIO="$(cd "$(dirname "$SCENARIO")" && pwd)/$(basename "$SCENARIO")"
for f in ${EXTRA[@]+"${EXTRA[@]}"}; do
  [[ -f "$f" ]] || die_usage "params file '$f' does not exist"
done
if [[ -z "$DOMAIN" ]]; then DOMAIN=$(( (RANDOM % 100) + 1 )); fi
[[ "$DOMAIN" =~ ^[0-9]+$ && "$DOMAIN" -le 232 ]] || die_usage "--domain must be 0..232"

export ROS_DOMAIN_ID="$DOMAIN"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# Fast DDS shared-memory files outlive a killed process; UDP on loopback does not.
export FASTDDS_BUILTIN_TRANSPORTS="${FASTDDS_BUILTIN_TRANSPORTS:-UDPv4}"
export PYTHONUNBUFFERED=1
export WBRD_CONFIG_DIR="$CONFIG"
# A child of another venv's Python must run its own venv set-up (DESIGN.md).
unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
[[ -n "$LOG_DIR" ]] || LOG_DIR="$(mktemp -d /tmp/wbrd_graph.XXXXXX)"
mkdir -p "$LOG_DIR"

USE_ROS2=0
command -v ros2 >/dev/null 2>&1 && USE_ROS2=1

# ------------------------------------------------------------------ node table
NAMES=() PIDS=()
declare -A PID_NAME=()

node_cmd() {  # pkg exe node_config_file [-p k:=v ...]
  local pkg="$1" exe="$2" own="$3"; shift 3
  local cmd
  if [[ "$USE_ROS2" == 1 ]]; then
    cmd=(ros2 run "$pkg" "$exe")
  else
    local path="$PREFIX/lib/$pkg/$exe"
    if [[ ! -x "$path" ]]; then
      echo "error: $path not found: run scripts/setup.sh (or build with colcon and source install/setup.bash)" >&2
      return 1
    fi
    cmd=("$path")
  fi
  # Order matters (rclpy applies parameter sections in the order their keys first appear,
  # and `-p` lands in the "/**" section): the node's own file ("/**/<node>") first, then
  # robot.yaml ("/**"), then extra files, then -p. So: extra files override the config
  # files, and -p overrides everything.
  cmd+=(--ros-args -r "__ns:=$NS" --params-file "$CONFIG/$own" --params-file "$CONFIG/robot.yaml")
  for f in ${EXTRA[@]+"${EXTRA[@]}"}; do cmd+=(--params-file "$f"); done
  cmd+=("$@")
  printf '%q ' "${cmd[@]}"
}

start_node() {  # name pkg exe own-config [args...]
  local name="$1"; shift
  local cmdline
  cmdline="$(node_cmd "$@")" || { stop_all; exit 1; }
  echo "[graph] starting $name: $cmdline" >&2
  # own process group, so stopping it reaches `ros2 run`'s child too
  setsid bash -c "exec $cmdline" > >(tee -a "$LOG_DIR/$name.log" | sed -u "s/^/[$name] /") 2>&1 &
  local pid=$!
  NAMES+=("$name"); PIDS+=("$pid"); PID_NAME[$pid]="$name"
}

alive() { kill -0 "$1" 2>/dev/null; }

stop_pid() {  # pid name: SIGINT, then SIGTERM, then SIGKILL, waiting in between
  local pid="$1" name="$2" i
  alive "$pid" || { wait "$pid" 2>/dev/null; return; }
  kill -INT -- "-$pid" 2>/dev/null || kill -INT "$pid" 2>/dev/null
  for i in $(seq 50); do alive "$pid" || break; sleep 0.1; done
  if alive "$pid"; then
    echo "[graph] $name ignored SIGINT, sending SIGTERM" >&2
    kill -TERM -- "-$pid" 2>/dev/null || kill -TERM "$pid" 2>/dev/null
    for i in $(seq 30); do alive "$pid" || break; sleep 0.1; done
  fi
  if alive "$pid"; then
    echo "[graph] $name did not stop, killing it" >&2
    kill -KILL -- "-$pid" 2>/dev/null || kill -KILL "$pid" 2>/dev/null
  fi
  wait "$pid" 2>/dev/null
}

STOPPING=0
stop_all() {  # in start order reversed: the drivers first, the recorder last
  [[ "$STOPPING" == 1 ]] && return
  STOPPING=1
  local i
  for (( i=${#PIDS[@]}-1; i>=0; i-- )); do
    stop_pid "${PIDS[$i]}" "${NAMES[$i]}"
  done
  echo "[graph] stopped; logs in $LOG_DIR" >&2
}

on_signal() { echo "[graph] $1: stopping the graph" >&2; stop_all; exit "$2"; }
trap 'on_signal SIGINT 130' INT
trap 'on_signal SIGTERM 143' TERM

# ------------------------------------------------------------------ the graph
SIM_TIME=()
[[ "$MODE" == sim ]] && SIM_TIME=(-p use_sim_time:=true)
echo "[graph] mode=$MODE ROS_DOMAIN_ID=$ROS_DOMAIN_ID namespace=$NS logs=$LOG_DIR" >&2

# Started in this order, stopped in the reverse one.
if [[ "$RECORD" == 1 ]]; then
  mkdir -p "$BAG_DIR"
  start_node wbrd_recorder wbrd_bag wbrd_recorder recorder.yaml "${SIM_TIME[@]}" -p "output_dir:=$BAG_DIR"
fi

CTRL_ARGS=("${SIM_TIME[@]}")
[[ -n "$CONTROLLER" ]] && CTRL_ARGS+=(-p "controller:=$CONTROLLER")
[[ -n "$CYCLES" ]] && CTRL_ARGS+=(-p "cycles:=$CYCLES")
case "$MODE" in
  sim)
    CTRL_ARGS+=(-p auto_start:=true -p "exit_when_done:=$([[ $EXIT_DONE == 1 ]] && echo true || echo false)")
    start_node wbrd_controller wbrd_control wbrd_controller control.yaml "${CTRL_ARGS[@]}"
    if [[ "$MEASUREMENT" == image ]]; then
      start_node wbrd_camera wbrd_vision wbrd_camera vision.yaml "${SIM_TIME[@]}" -p source:=topic
    fi
    SIM_ARGS=(-p "measurement:=$MEASUREMENT" -p "real_time_factor:=$REALTIME")
    [[ -n "$SCENARIO" ]] && SIM_ARGS+=(-p "scenario:=$SCENARIO")
    start_node wbrd_sim wbrd_sim wbrd_sim sim.yaml "${SIM_ARGS[@]}"
    ;;
  hw)
    [[ "$HW_START" == 1 ]] && CTRL_ARGS+=(-p auto_start:=true)
    start_node wbrd_controller wbrd_control wbrd_controller control.yaml "${CTRL_ARGS[@]}"
    start_node wbrd_camera wbrd_vision wbrd_camera vision.yaml -p source:=v4l2 -p "device:=$VIDEO"
    start_node wbrd_bridge wbrd_bridge wbrd_bridge bridge.yaml -p "port:=$PORT"
    ;;
  replay)
    start_node wbrd_player wbrd_bag wbrd_player recorder.yaml -p "bag:=$BAG" -p "rate:=$RATE" \
      -p wait_for_subscribers:=10.0
    ;;
esac

# ------------------------------------------------------------------ supervise
START_NS=$(date +%s%N)
LIMIT_NS=""
[[ -n "$DURATION" ]] && LIMIT_NS=$(awk -v d="$DURATION" 'BEGIN { printf "%.0f", d * 1e9 }')
while true; do
  for idx in "${!PIDS[@]}"; do
    pid="${PIDS[$idx]}"
    alive "$pid" && continue
    wait "$pid" 2>/dev/null; rc=$?
    name="${NAMES[$idx]}"
    if [[ "$rc" == 0 && ( "$name" == wbrd_controller || "$name" == wbrd_player ) ]]; then
      echo "[graph] $name finished (exit 0): stopping the graph" >&2
      stop_all; exit 0
    fi
    echo "[graph] node $name exited with code $rc: stopping the rest" >&2
    stop_all
    exit $(( rc == 0 ? 1 : rc ))
  done
  if [[ -n "$LIMIT_NS" ]] && (( $(date +%s%N) - START_NS >= LIMIT_NS )); then
    echo "[graph] --duration $DURATION s reached: stopping the graph" >&2
    stop_all; exit 0
  fi
  sleep 0.2
done
