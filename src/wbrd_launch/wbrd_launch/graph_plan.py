"""What a run of the node graph starts: the node table per graph mode and each node's exact
command line. Pure data and functions (no rclpy, no processes).

The launcher (``wbrd_launch.launcher``, behind ``ros2_ws/wbrd_graph.sh``), its ``--dry-run``,
``ros2_ws/launch/wbrd.launch.py`` and the tests all build their command lines here, so the
node table, the namespace, the parameter-file order and the scenario lookup have one source.

A *graph mode* (run kind) is what the graph stands for: ``sim`` (the pybullet twin stands in
for the robot and the camera), ``hw`` (the real robot through the bridge), ``hil`` (the hw
graph with the twin behind the serial link as robot + board: ``wbrd_sim`` serves the board
protocol on a pty at ``--port`` and the bridge drives it; with ``--board`` the board is the
firmware, in QEMU, under the TM4C1294 emulator or a LaunchPad, and the twin taps the link) or ``replay`` (a recorded bag
played back). It is not the controller's supervisor mode (``contract.MODES``).

Each node runs as::

    ros2 run <pkg> <exe> --ros-args -r __ns:=<contract.NAMESPACE> \\
        --params-file <config>/<node>.yaml --params-file <config>/robot.yaml \\
        [--params-file EXTRA ...] [-p key:=value ...]

with ``ros2 run <pkg> <exe>`` where ``ros2`` is on PATH (a full ROS 2 install with the
workspace sourced) and otherwise the identical installed executable ``<prefix>/lib/<pkg>/<exe>``
(prefix: ``$WBRD_PREFIX``, else the checkout's ``.venv``; pip-only machines have no ros2 CLI).
"""

from __future__ import annotations

import os
import shutil
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from wbrd_common import config as cfg
from wbrd_common import contract

Params = List[str]  # "key:=value" strings, each passed as `-p key:=value`


@dataclass(frozen=True)
class GraphOptions:
    """The choices of one run (the launcher's command-line options). ``None`` = the value
    in ``config/`` applies (the node's params files), so no default is repeated here."""

    controller: Optional[str] = None  # hadrc | pd | pid
    cycles: Optional[int] = None
    scenario: Optional[str] = None  # sim: resolved scenario file
    # sim: image | joint_states (None: config/sim.yaml); hw: image (None) | joint_states (no camera)
    measurement: Optional[str] = None
    realtime: bool = False  # sim: real_time_factor 1
    exit_when_done: bool = True  # sim: the controller exits 0 after its cycles
    port: Optional[str] = None  # hw: the TIVA board's serial port
    board: Optional[str] = None  # hil: the firmware board (qemu | tm4c-emu | a serial device)
    firmware: Optional[str] = None  # hil --board qemu | tm4c-emu: the ELF (e.g. a HIL=1 build)
    bringup: bool = False  # hil: no controller, no bridge: wbrd_bringup drives --port
    video_device: Optional[str] = None  # hw: V4L2 camera
    calibration_file: Optional[str] = None  # hw: the rig's camera calibration (None: none found)
    frames_every: Optional[int] = None  # hw, hil: camera frames into the bag (config/vision.yaml)
    start: bool = False  # hw: start the gait on the first valid measurement
    bag: Optional[str] = None  # replay: bag folder
    rate: Optional[float] = None  # replay: playback speed factor
    loop: bool = False  # replay: start again at the end
    start_offset: Optional[float] = None  # replay: s after the bag's first message
    play_duration: Optional[float] = None  # replay: s of the bag to play
    topics: Optional[str] = None  # replay: regex of topics to play
    exclude: Optional[str] = None  # replay: regex of topics not to play
    remap: Tuple[str, ...] = ()  # replay: FROM:=TO topic renames
    start_paused: bool = False  # replay: start paused (services resume / play_next)
    clock: bool = False  # replay: publish /clock from the bag's time
    wait_for: Tuple[str, ...] = ()  # replay: subscribers to wait for (topic:NAME[=N], node:NAME[=all])
    foxglove: bool = False  # every mode: live Foxglove WebSocket bridge
    foxglove_port: Optional[int] = None  # its port (None: config/recorder.yaml)
    record: bool = True  # start the MCAP recorder
    bag_dir: Optional[str] = None  # recorder output (None: config/recorder.yaml)
    params_files: Tuple[str, ...] = ()  # extra params files for every node


@dataclass(frozen=True)
class NodeRule:
    """One row of a graph mode's node table: which executable, whether it runs for these
    options, and its ``-p`` arguments."""

    executable: str
    params: Callable[[GraphOptions], Params] = lambda o: []
    when: Callable[[GraphOptions], bool] = lambda o: True


@dataclass(frozen=True)
class GraphMode:
    """A graph mode (run kind): its node table in start order (stopped in reverse: the
    twin or bridge first, the recorder last so nothing recorded is lost)."""

    name: str
    description: str
    nodes: Tuple[NodeRule, ...]
    sim_time: bool = False  # every node but the twin follows /clock
    ends_run: Tuple[str, ...] = ()  # nodes whose exit 0 ends the run with 0


@dataclass(frozen=True)
class NodeLaunch:
    """One node of a plan: its name (= executable = config key), package and exact argv."""

    name: str
    package: str
    argv: Tuple[str, ...] = field(default_factory=tuple)


def _flag(b: bool) -> str:
    return "true" if b else "false"


def _opt(key: str, value) -> Params:
    return [] if value is None else [f"{key}:={value}"]


def _recorder(o: GraphOptions) -> Params:
    return [f"output_dir:={o.bag_dir}"]


def _controller(o: GraphOptions) -> Params:
    return _opt("controller", o.controller) + _opt("cycles", o.cycles)


def _armed_start(o: GraphOptions) -> Params:
    """hw and hil: nothing moves before an arm (``require_arm``); ``--start`` is the operator's
    arm + start given on the command line (the controller arms itself at the first measurement
    where every precondition holds, then starts)."""
    return ["require_arm:=true"] + (["auto_start:=true"] if o.start else [])


def _str(key: str, value: Optional[str]) -> Params:
    """A string parameter, quoted as YAML (a regex like ``[ab]`` must not become a list)."""
    import json

    return [] if value is None else [f"{key}:={json.dumps(value)}"]


def _player(o: GraphOptions) -> Params:
    """The player's options; with the recorder on it waits for the recorder to subscribe to
    every played topic (and for what --wait-for names), never for just any subscriber."""
    wait = (("node:wbrd_recorder=all",) if o.record else ()) + tuple(o.wait_for)
    return (
        _opt("bag", o.bag)
        + _opt("rate", o.rate)
        + (["loop:=true"] if o.loop else [])
        + _opt("start_offset", o.start_offset)
        + _opt("duration", o.play_duration)
        + _str("topics", o.topics)
        + _str("exclude", o.exclude)
        + (_str("remap", ",".join(o.remap)) if o.remap else [])
        + (["start_paused:=true"] if o.start_paused else [])
        + (["clock:=true"] if o.clock else [])
        + _str("wait_for", ",".join(wait))
    )


RECORDER = NodeRule("wbrd_recorder", _recorder, when=lambda o: o.record)
# The live Foxglove bridge (--foxglove) joins every graph mode; started first, stopped last.
FOXGLOVE = NodeRule("wbrd_foxglove", lambda o: _opt("port", o.foxglove_port), when=lambda o: o.foxglove)

GRAPH_MODES: Dict[str, GraphMode] = {
    m.name: m
    for m in (
        GraphMode(
            "sim",
            "(default) the pybullet twin stands in for the robot and the camera",
            (
                RECORDER,
                NodeRule(
                    "wbrd_controller",
                    lambda o: (
                        _controller(o) + ["auto_start:=true", f"exit_when_done:={_flag(o.exit_when_done)}"]
                    ),
                ),
                NodeRule("wbrd_camera", lambda o: ["source:=topic"], when=lambda o: o.measurement == "image"),
                NodeRule(
                    "wbrd_sim",
                    lambda o: (
                        [f"measurement:={o.measurement}"]
                        + (["real_time_factor:=1.0"] if o.realtime else [])
                        + _opt("scenario", o.scenario)
                    ),
                ),
            ),
            sim_time=True,
            ends_run=("wbrd_controller",),
        ),
        GraphMode(
            "hw",
            "the real robot: bridge to the TIVA board on --port, camera on --video-device",
            (
                RECORDER,
                NodeRule("wbrd_controller", lambda o: _controller(o) + _armed_start(o)),
                NodeRule(
                    "wbrd_camera",
                    lambda o: (
                        ["source:=v4l2"]
                        + _opt("device", o.video_device)
                        + _opt("calibration_file", o.calibration_file)
                        + _opt("frames_every", o.frames_every)
                    ),
                    # --measurement joint_states: another process measures (the board
                    # emulator's joint model, a motion-capture system): no camera node
                    when=lambda o: o.measurement != "joint_states",
                ),
                NodeRule("wbrd_bridge", lambda o: _opt("port", o.port)),
            ),
            ends_run=("wbrd_controller",),
        ),
        GraphMode(
            "hil",
            "hardware-in-the-loop: the hw graph (bridge on --port) with the twin behind the "
            "serial link as robot + board",
            (
                RECORDER,
                NodeRule(
                    "wbrd_controller",
                    lambda o: (
                        _controller(o) + _armed_start(o) + [f"exit_when_done:={_flag(o.exit_when_done)}"]
                    ),
                    when=lambda o: not o.bringup,
                ),
                NodeRule("wbrd_camera", lambda o: ["source:=topic"] + _opt("frames_every", o.frames_every)),
                # the twin before the bridge: it creates the pty the bridge opens (which waits for it)
                NodeRule(
                    "wbrd_sim",
                    lambda o: (
                        ["measurement:=image", f"hil.link:={o.port}"]
                        + _str("hil.board", o.board)
                        + _str("hil.firmware", o.firmware)
                        + (["real_time_factor:=1.0"] if o.realtime else [])
                        + _opt("scenario", o.scenario)
                    ),
                ),
                # the bridge judges actuation ages against the stamps' time base: the twin's
                # sim time (/clock), see wbrd_bridge/admission.py
                # --bringup: no bridge; wbrd_bringup, run by the user, drives --port (one program
                # per port), as on the robot
                NodeRule(
                    "wbrd_bridge",
                    lambda o: _opt("port", o.port) + ["open_timeout:=60.0", "use_sim_time:=true"],
                    when=lambda o: not o.bringup,
                ),
            ),
            ends_run=("wbrd_controller",),
        ),
        GraphMode(
            "replay",
            "play a recorded bag (--bag) back onto the graph, rosbag-style",
            (
                RECORDER,
                NodeRule("wbrd_player", _player),
            ),
            ends_run=("wbrd_player",),
        ),
    )
}


# ------------------------------------------------------------------ places
def repo_root() -> Optional[Path]:
    """The source checkout holding this package (with ``config/`` and ``src/``), if any."""
    for parent in Path(__file__).resolve().parents:
        if (parent / "config" / "robot.yaml").is_file() and (parent / "src").is_dir():
            return parent
    return None


def prefix() -> Path:
    """Where the executables are installed (``<prefix>/lib/<pkg>/<exe>``): ``$WBRD_PREFIX``,
    else the checkout's ``.venv``, else this Python's prefix."""
    env = os.environ.get("WBRD_PREFIX")
    if env:
        return Path(env)
    root = repo_root()
    return root / ".venv" if root is not None else Path(sys.prefix)


def default_bag_dir(config: Optional[Path] = None, params_files: Sequence[str] = ()) -> Path:
    """The recorder's ``output_dir`` from ``config/recorder.yaml`` (and extra params files);
    a relative one is taken relative to the checkout (else the current directory)."""
    params = cfg.load_node_params("wbrd_recorder", params_files, cfg_dir=config)
    out = Path(str(params["output_dir"]))
    return out if out.is_absolute() else (repo_root() or Path.cwd()) / out


def with_defaults(options: GraphOptions, config: Optional[Path] = None, mode: str = "sim") -> GraphOptions:
    """``options`` with what the graph itself must know filled in from the params files
    (config/ and the extra files): in hw the camera's calibration file (``rig_calibration`` of
    config/vision.yaml, when it exists in config/), in hw and hil the camera's ``frames_every``
    (``hw_frames_every``: frames in the bag), the ``measurement`` (it decides whether the camera node
    runs: the twin's setting in sim and hil, ``image`` on the robot, where config/sim.yaml
    has no say) and the recorder's ``output_dir``."""
    o = options
    if mode in ("hw", "hil"):
        camera = cfg.load_node_params("wbrd_camera", o.params_files, cfg_dir=config)
        if o.frames_every is None:  # the camera's frames into the bag (config/vision.yaml)
            o = replace(o, frames_every=int(camera["hw_frames_every"]))
        # hw: the rig's calibration (config/vision.yaml rig_calibration, in config/) if it exists
        name = str(camera["rig_calibration"])
        path = Path(config if config is not None else cfg.config_dir()) / name
        if mode == "hw" and o.calibration_file is None and name and path.is_file():
            o = replace(o, calibration_file=str(path.resolve()))
    if o.measurement is None and mode == "hw":
        o = replace(o, measurement="image")
    elif o.measurement is None:
        sim = cfg.load_node_params("wbrd_sim", o.params_files, cfg_dir=config)
        o = replace(o, measurement=str(sim["measurement"]))
    if o.bag_dir is None:
        o = replace(o, bag_dir=str(default_bag_dir(config, o.params_files)))
    return o


def package_of(executable: str) -> str:
    """The package installing ``executable`` (``contract.EXECUTABLES``)."""
    for pkg, exes in contract.EXECUTABLES.items():
        if executable in exes:
            return pkg
    raise KeyError(f"no package in contract.EXECUTABLES installs {executable!r}")


def executable_path(package: str, executable: str, prefix_dir: Optional[Path] = None) -> Path:
    """``<prefix>/lib/<pkg>/<exe>``: where ``ros2 run`` finds an executable."""
    return Path(prefix_dir if prefix_dir is not None else prefix()) / "lib" / package / executable


# ------------------------------------------------------------------ command lines
def ros_args(
    executable: str,
    params: Sequence[str] = (),
    params_files: Sequence[str] = (),
    config: Optional[Path] = None,
) -> List[str]:
    """The ``--ros-args`` part of a node's command line."""
    config = Path(config if config is not None else cfg.config_dir())
    # Order matters (rclpy applies parameter sections in the order their keys first appear,
    # and `-p` lands in the "/**" section): the node's own file ("/**/<node>") first, then
    # robot.yaml ("/**"), then extra files, then -p. So: extra files override the config
    # files, and -p overrides everything.
    out = [
        "--ros-args",
        "-r",
        f"__ns:={contract.NAMESPACE}",
        "--params-file",
        str(config / contract.NODE_CONFIG[executable]),
        "--params-file",
        str(config / "robot.yaml"),
    ]
    for f in params_files:
        out += ["--params-file", str(f)]
    for p in params:
        out += ["-p", p]
    return out


def node_command(
    package: str, executable: str, use_ros2: Optional[bool] = None, prefix_dir: Optional[Path] = None
) -> List[str]:
    """``ros2 run <pkg> <exe>`` with ``ros2`` on PATH, else ``<prefix>/lib/<pkg>/<exe>``."""
    if use_ros2 is None:
        use_ros2 = shutil.which("ros2") is not None
    if use_ros2:
        return ["ros2", "run", package, executable]
    return [str(executable_path(package, executable, prefix_dir))]


def graph_mode(name: str) -> GraphMode:
    try:
        return GRAPH_MODES[name]
    except KeyError:
        raise ValueError(f"unknown graph mode {name!r} ({', '.join(GRAPH_MODES)})") from None


def plan(
    mode: str,
    options: GraphOptions = GraphOptions(),
    config: Optional[Path] = None,
    use_ros2: Optional[bool] = None,
    prefix_dir: Optional[Path] = None,
) -> List[NodeLaunch]:
    """Every node of graph mode ``mode`` for ``options``, in start order, with its exact argv."""
    m = graph_mode(mode)
    options = with_defaults(options, config, mode)
    out = []
    for rule in (FOXGLOVE,) + m.nodes:
        if not rule.when(options):
            continue
        pkg = package_of(rule.executable)
        params = ["use_sim_time:=true"] if m.sim_time and rule.executable != "wbrd_sim" else []
        params += rule.params(options)
        argv = node_command(pkg, rule.executable, use_ros2, prefix_dir) + ros_args(
            rule.executable, params, options.params_files, config
        )
        out.append(NodeLaunch(rule.executable, pkg, tuple(argv)))
    return out


def stop_order(nodes: Sequence[NodeLaunch]) -> List[NodeLaunch]:
    """Start order reversed: the twin or bridge first, the recorder last."""
    return list(reversed(nodes))


def command_lines(mode: str, options: GraphOptions = GraphOptions(), **kw) -> List[List[str]]:
    """The argv of every node of ``mode`` (start order), e.g. for a script of one's own."""
    return [list(n.argv) for n in plan(mode, options, **kw)]
