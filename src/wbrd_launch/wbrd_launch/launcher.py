"""The graph launcher: parses the options of ``ros2_ws/wbrd_graph.sh`` (which execs it:
``python -m wbrd_launch.launcher [MODE] [options]``), takes every node's command line from
``wbrd_launch.graph_plan`` and runs them (``wbrd_launch.process_supervisor``), or with ``--dry-run``
prints them. Pure (no rclpy).
"""

from __future__ import annotations

import os
import random
import re
import shlex
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from wbrd_common import config as cfg
from wbrd_common import scenarios

from . import bag_rescue, graph_plan, lifeline, scenario_list
from .graph_plan import GraphOptions

PROG_ENV = "WBRD_GRAPH_PROG"  # the wrapper script's name, for the usage text
NUMBER = re.compile(r"^[0-9]+([.][0-9]+)?$")
WHOLE = re.compile(r"^[0-9]+$")
# Defaults for every node (the caller's environment wins): localhost-only discovery, and
# Fast DDS over UDP: its shared-memory files outlive a killed process, UDP on loopback does not.
DDS_DEFAULTS = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
HW_DOMAIN = 0  # hw mode's default ROS domain: ROS's own default (see default_domain)
FASTDDS_PROFILE = "fastdds.xml"  # in config/: writer heartbeat 0.1 s (see the file)


def dds_defaults(config: Path) -> Dict[str, str]:
    """DDS_DEFAULTS plus ``FASTRTPS_DEFAULT_PROFILES_FILE`` = config/fastdds.xml (if present)."""
    out = dict(DDS_DEFAULTS)
    profile = Path(config) / FASTDDS_PROFILE
    if profile.is_file():
        out["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return out


def usage(prog: Optional[str] = None) -> str:
    prog = prog or os.environ.get(PROG_ENV) or "python -m wbrd_launch.launcher"
    modes = "\n".join(f"  {m.name:<8} {m.description}" for m in graph_plan.GRAPH_MODES.values())
    return f"""usage: {prog} [MODE] [options]

graph modes:
{modes}

options:
  --controller hadrc|pd|pid   control law (default: config/control.yaml)
  --cycles N                  gait cycles (default: config/control.yaml)
  --scenario FILE|NAME        twin scenario: a params file, or a name in config/scenarios/ (sim, hil)
  --measurement image|joint_states
                              sim: camera images through the vision node, or noisy ground
                              truth straight to the controller (default: config/sim.yaml);
                              hw: the camera node (image, the default), or none: another
                              process publishes joint_states (wbrd_board_emulator
                              --joint-states, a motion-capture system)
  --realtime                  sim, hil: pace the twin to the wall clock (real_time_factor 1)
  --port DEV                  hw: serial port of the TIVA board (required in hw mode, but not
                              checked by --dry-run: config/bridge.yaml's port is printed then);
                              hil: where the twin links its pty (default: a fresh /tmp path)
  --board qemu|tm4c-emu|DEV   hil: the board is the firmware (QEMU lm3s6965evb image, the TM4C1294
                              image under wbrd_tiva_emu, or a LaunchPad's serial port) and the
                              twin the plant, applying what the board reports it applied
  --firmware ELF              hil --board qemu|tm4c-emu: the image it runs (default
                              firmware/build/<target>/; a HIL=1 build gets the twin's cup vacuum)
  --bringup                   hil: the twin (and --board) with the camera node, no controller and
                              no bridge: run wbrd_bringup --port PORT against it, as on the robot
  --video-device DEV          hw: V4L2 camera (default: config/vision.yaml)
  --start                     hw, hil: arm and start the gait at the first measurement where the
                              arm preconditions hold (otherwise: wbrd_ctl arm, then wbrd_ctl start)
  --bag DIR                   replay: bag folder (required in replay mode)
  --rate R                    replay: playback speed factor (default: as recorded)
  --loop                      replay: start again at the end
  --start-offset SEC          replay: start SEC s after the bag's first message
  --play-duration SEC         replay: play only SEC s of the bag
  --topics REGEX              replay: play only topics matching REGEX
  --exclude REGEX             replay: do not play topics matching REGEX
  --remap FROM:=TO            replay: rename a played topic (absolute names; repeatable)
  --start-paused              replay: start paused (services ~/resume, ~/play_next of wbrd_player)
  --clock                     replay: publish /clock from the bag's time (for use_sim_time nodes)
  --wait-for WHAT             replay: wait for these subscribers before playing (repeatable):
                              topic:NAME[=N] or node:NAME[=all]; the recorder is always waited for
  --foxglove                  also start the live Foxglove bridge (ws://127.0.0.1:8765)
  --foxglove-port PORT        its port (default: config/recorder.yaml)
  --profile NAME|FILE         a profile: a params file in config/profiles/ (first_walk: duty cap
                              100 at the controller, the bridge and the board, 1.5x slower gait,
                              Ts 8 s, one cycle); given before any --params, which win over it
  --params FILE               extra params file for every node (repeatable; --params-file,
                              as in ros2 run, is the same); key sections "/**/<node name>:"
                              since the nodes run in namespace /wbrd
  --no-record                 do not start the MCAP recorder
  --bag-dir DIR               where the recorder writes (default: config/recorder.yaml)
  --domain ID                 ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID; else hw: 0, ROS's default,
                              where processes started by hand meet the graph; other modes: a
                              random one per run). The launcher prints what to export to join.
  --duration SEC              stop the graph after SEC seconds of wall time
  --no-exit-when-done         keep running after the gait is done
  --log-dir DIR               node logs (default: a fresh directory under /tmp)
  --dry-run                   print every node's command line (start order) and exit
  --list-scenarios            list the twin scenarios (--scenario NAME) and exit
  -h, --help                  this text
"""


class UsageError(ValueError):
    """Bad command-line arguments (exit 2 with the usage text)."""


@dataclass(frozen=True)
class RunSettings:
    """A parsed command line: the graph mode, the plan's options, and the launcher's own."""

    mode: str
    options: GraphOptions
    config: Path
    domain: Optional[int] = None  # None: $ROS_DOMAIN_ID, else random per run
    duration: Optional[float] = None
    log_dir: Optional[str] = None
    dry_run: bool = False
    help: bool = False
    list_scenarios: bool = False


_VALUED = (
    "--controller",
    "--cycles",
    "--scenario",
    "--profile",
    "--measurement",
    "--port",
    "--video-device",
    "--board",
    "--firmware",
    "--bag",
    "--rate",
    "--params",
    "--params-file",  # = --params (the ros2 run spelling)
    "--bag-dir",
    "--domain",
    "--duration",
    "--log-dir",
)
_FLAGS = ("--realtime", "--start", "--no-record", "--no-exit-when-done", "--dry-run", "--bringup")
# replay and Foxglove options (repeatable ones collect into a list)
_VALUED += ("--start-offset", "--play-duration", "--topics", "--exclude", "--foxglove-port")
_REPEATED = ("--remap", "--wait-for")
_FLAGS += ("--loop", "--start-paused", "--clock", "--foxglove")


def parse_args(argv: Sequence[str], environ: Optional[Dict[str, str]] = None) -> RunSettings:
    """The command line as RunSettings; UsageError with the message of the first problem."""
    env = os.environ if environ is None else environ
    args = list(argv)
    mode = "sim"
    if args and not args[0].startswith("-"):
        mode = args.pop(0)
    if mode not in graph_plan.GRAPH_MODES:
        raise UsageError(f"unknown mode '{mode}'")
    val: Dict[str, Any] = {}  # option -> value (a list for the repeated ones)
    params: List[str] = []
    flags = set()
    while args:
        a = args.pop(0)
        if a in ("-h", "--help"):
            return RunSettings(mode, GraphOptions(), cfg.config_dir(), help=True)
        if a == "--list-scenarios":
            return RunSettings(mode, GraphOptions(), cfg.config_dir(), list_scenarios=True)
        if a in _FLAGS:
            flags.add(a)
        elif a in _VALUED or a in _REPEATED:
            if not args or not args[0]:
                raise UsageError(f"{a} needs a value")
            v = args.pop(0)
            if a in ("--params", "--params-file"):
                params.append(v)
            elif a in _REPEATED:
                val.setdefault(a, []).append(v)
            else:
                val[a] = v
        else:
            raise UsageError(f"unknown option '{a}'")
    return _validate(mode, val, params, flags, env)


def _validate(mode, val, params, flags, env) -> RunSettings:
    config = cfg.config_dir()
    if val.get("--controller") not in (None, "hadrc", "pd", "pid"):
        raise UsageError("--controller must be hadrc, pd or pid")
    if val.get("--measurement") not in (None, "image", "joint_states"):
        raise UsageError("--measurement must be image or joint_states")
    cycles = val.get("--cycles")
    if cycles is not None and not WHOLE.match(cycles):
        raise UsageError("--cycles must be a whole number")
    rate = val.get("--rate")
    if rate is not None and not NUMBER.match(rate):
        raise UsageError("--rate must be a positive number")
    duration = val.get("--duration")
    if duration is not None and not NUMBER.match(duration):
        raise UsageError("--duration must be a number of seconds")
    for opt in ("--start-offset", "--play-duration"):
        if val.get(opt) is not None and not NUMBER.match(val[opt]):
            raise UsageError(f"{opt} must be a number of seconds")
    for opt in ("--topics", "--exclude"):
        if val.get(opt) is not None:
            try:
                re.compile(val[opt])
            except re.error as exc:
                raise UsageError(f"{opt} is not a regular expression: {exc}") from None
    for r in val.get("--remap", []):
        if ":=" not in r:
            raise UsageError(f"--remap {r!r} must be FROM:=TO")
    for w in val.get("--wait-for", []):
        if not re.match(r"^(topic:[^=,]+(=[0-9]+)?|node:[^=,]+(=all)?)$", w):
            raise UsageError(f"--wait-for {w!r} must be topic:NAME[=N] or node:NAME[=all]")
    fox_port = val.get("--foxglove-port")
    if fox_port is not None and not (WHOLE.match(fox_port) and 1 <= int(fox_port) <= 65535):
        raise UsageError("--foxglove-port must be 1..65535")
    port, bag = val.get("--port"), val.get("--bag")
    if mode == "hw" and "--dry-run" not in flags:  # a dry run prints, it needs no hardware
        if not port:
            raise UsageError("hw mode needs --port DEV (the TIVA board's serial port)")
        if not os.path.exists(port):
            raise UsageError(f"serial port '{port}' does not exist")
    board = val.get("--board")
    if board is not None:
        if mode != "hil":
            raise UsageError("--board is a hil option")
        if board not in ("qemu", "tm4c-emu") and not os.path.exists(board):
            raise UsageError(f"--board must be qemu, tm4c-emu or a serial port ('{board}' does not exist)")
    firmware = val.get("--firmware")
    if firmware is not None:
        if board not in ("qemu", "tm4c-emu"):
            raise UsageError("--firmware goes with --board qemu or tm4c-emu")
        if not os.path.isfile(firmware):
            raise UsageError(f"firmware image '{firmware}' does not exist")
    if "--bringup" in flags and mode != "hil":
        raise UsageError("--bringup is a hil option")
    if mode == "hil" and not port:
        port = os.path.join(tempfile.gettempdir(), f"wbrd_hil.{os.getpid()}.tiva")
    if mode == "replay":
        if not bag:
            raise UsageError("replay mode needs --bag DIR")
        if not os.path.exists(bag):
            raise UsageError(f"bag '{bag}' does not exist")
    scenario = val.get("--scenario")
    if scenario is not None:
        try:
            scenario = str(scenarios.resolve_scenario(scenario, config).resolve())
        except cfg.ConfigError as exc:
            raise UsageError(str(exc)) from None
    for f in params:
        if not os.path.isfile(f):
            raise UsageError(f"params file '{f}' does not exist")
    if val.get("--profile") is not None:
        try:
            params.insert(0, str(scenarios.resolve_profile(val["--profile"], config).resolve()))
        except cfg.ConfigError as exc:
            raise UsageError(str(exc)) from None
    domain = val.get("--domain", env.get("ROS_DOMAIN_ID") or None)
    if domain is not None and not (WHOLE.match(domain) and int(domain) <= 232):
        raise UsageError("--domain must be 0..232")
    options = GraphOptions(
        controller=val.get("--controller"),
        cycles=int(cycles) if cycles else None,
        scenario=scenario,
        measurement=val.get("--measurement"),
        realtime="--realtime" in flags,
        exit_when_done="--no-exit-when-done" not in flags,
        port=port,
        video_device=val.get("--video-device"),
        board=board,
        bringup="--bringup" in flags,
        firmware=_abs(firmware),
        start="--start" in flags,
        bag=_abs(bag),
        rate=float(rate) if rate else None,
        record="--no-record" not in flags,
        bag_dir=_abs(val.get("--bag-dir")),
        params_files=tuple(str(_abs(f)) for f in params),
        loop="--loop" in flags,
        start_offset=_float(val.get("--start-offset")),
        play_duration=_float(val.get("--play-duration")),
        topics=val.get("--topics"),
        exclude=val.get("--exclude"),
        remap=tuple(val.get("--remap", [])),
        start_paused="--start-paused" in flags,
        clock="--clock" in flags,
        wait_for=tuple(val.get("--wait-for", [])),
        foxglove="--foxglove" in flags,
        foxglove_port=int(fox_port) if fox_port else None,
    )
    return RunSettings(
        mode,
        options,
        config,
        domain=int(domain) if domain is not None else None,
        duration=float(duration) if duration else None,
        log_dir=val.get("--log-dir"),
        dry_run="--dry-run" in flags,
    )


def _float(text: Optional[str]) -> Optional[float]:
    return None if text is None else float(text)


def _abs(path: Optional[str]) -> Optional[str]:
    """Absolute, so a printed command line works from any directory."""
    return None if path is None else str(Path(path).absolute())


def node_env(config: Path, domain: int, environ: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    """The environment of every node of a run (and the lifeline to this launcher)."""
    env = dict(os.environ if environ is None else environ)
    # A child of another venv's Python must run its own venv set-up (the ros wheels'
    # bootstrapper re-executes a Python once to set LD_LIBRARY_PATH, unless this is set).
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env.pop(PROG_ENV, None)
    env["ROS_DOMAIN_ID"] = str(domain)
    for key, value in dds_defaults(config).items():
        env.setdefault(key, value)
    env["PYTHONUNBUFFERED"] = "1"
    env["WBRD_CONFIG_DIR"] = str(config)
    env.update(lifeline.launcher_env())
    return env


def default_domain(mode: str) -> int:
    """The ROS domain of a run given neither ``--domain`` nor ``$ROS_DOMAIN_ID``: in hw mode
    ROS's default, 0, where a process started by hand without ROS_DOMAIN_ID meets the graph
    (``wbrd_board_emulator --joint-states``, a motion-capture system, a ros2 CLI); otherwise a
    random one per run, so two twins on one machine do not hear each other."""
    return HW_DOMAIN if mode == "hw" else random.randint(1, 100)


def join_hint(domain: int, config: Path) -> str:
    """The exports a process started by hand needs to meet the graph's nodes."""
    env = {"ROS_DOMAIN_ID": str(domain), **dds_defaults(config)}
    return " ".join(f"export {k}={shlex.quote(v)};" for k, v in env.items())


def dry_run_text(settings: RunSettings) -> str:
    """What ``--dry-run`` prints: comment lines, then one command line per node (start order)."""
    nodes = graph_plan.plan(settings.mode, settings.options, config=settings.config)
    env = {"WBRD_CONFIG_DIR": str(settings.config), **dds_defaults(settings.config)}
    if settings.domain is not None:
        env["ROS_DOMAIN_ID"] = str(settings.domain)
    env = [f"{k}={v}" for k, v in env.items()]
    lines = [
        f"# graph mode {settings.mode}: {len(nodes)} nodes in start order "
        f"(stop in reverse: {', '.join(n.name for n in graph_plan.stop_order(nodes))})",
        f"# environment: {' '.join(shlex.quote(e) for e in env)}",
    ]
    return "\n".join(lines + [shlex.join(n.argv) for n in nodes]) + "\n"


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .process_supervisor import ProcessSupervisor, missing_executables

    try:
        s = parse_args(sys.argv[1:] if argv is None else argv)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        print(usage(), file=sys.stderr, end="")
        return 2
    if s.help:
        print(usage(), end="")
        return 0
    if s.list_scenarios:
        print(scenario_list.listing(s.config), end="")
        return 0
    if s.dry_run:
        print(dry_run_text(s), end="")
        return 0
    nodes = graph_plan.plan(s.mode, s.options, config=s.config)
    for path in missing_executables(nodes):
        print(
            f"error: {path} not found: run scripts/setup.sh (or build with colcon and source "
            "install/setup.bash)",
            file=sys.stderr,
        )
        return 1
    domain = s.domain if s.domain is not None else default_domain(s.mode)
    log_dir = Path(s.log_dir or tempfile.mkdtemp(prefix="wbrd_graph."))
    log_dir.mkdir(parents=True, exist_ok=True)
    sup = ProcessSupervisor(
        nodes,
        graph_plan.graph_mode(s.mode).ends_run,
        node_env(s.config, domain),
        log_dir,
        duration=s.duration,
    )
    if s.options.record:
        bag_dir = Path(str(graph_plan.with_defaults(s.options, s.config).bag_dir))
        try:
            bag_dir.mkdir(parents=True, exist_ok=True)
        except OSError:
            pass  # the recorder reports it in one line and acts on its on_failure option
        since = time.time()
        # the recorder died (killed, crashed): its bag recovered before the launcher exits
        sup.after_failure["wbrd_recorder"] = lambda: bag_rescue.rescue(bag_dir, since, sup.say)
    sup.say(
        f"graph mode={s.mode} ROS_DOMAIN_ID={domain} namespace={graph_plan.contract.NAMESPACE} logs={log_dir}"
    )
    sup.say(f"other processes join this graph with: {join_hint(domain, s.config)}")
    return sup.run()


if __name__ == "__main__":
    raise SystemExit(main())
