"""wbrd_bringup: bring-up of a new robot over the serial link (the procedure, the safety
rules and what is written: ``wbrd_bridge.bringup``).

It opens the board's serial port itself (stop the bridge first: one program per port) and
reads the joint angles from ``joint_states`` — the camera node's, as on the robot (the board
has no encoders), or the emulator's joint model, or the HIL twin's camera through the camera
node. One command frame answers each measurement.

    wbrd_bringup --port /dev/ttyUSB0                   # asks before each step
    wbrd_bringup --port /tmp/wbrd_tiva --yes --joints 2,4 --no-pumps
    wbrd_bringup --dry-run                             # prints the plan, sends nothing

Exit codes: 0 every test passed (and the results were written), 1 a test failed or the
bring-up stopped (the reason is printed), 2 bad arguments / configuration, 130 Ctrl-C.
The board is left safe on every exit (PWM 0, both pumps holding). The last stdout line is
the report as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path
from typing import Optional

import numpy as np
import rclpy
from rclpy.signals import SignalHandlerOptions

from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_common import ros as wros
from wbrd_common import typed_config as tc

from .bringup import (
    Bringup,
    BringupError,
    BringupReport,
    SerialBoard,
    plan_text,
    write_results,
)
from .params import BringupParams


class JointStatesSource:
    """The next new ``joint_states`` measurement (a stamp not seen before), rad."""

    def __init__(self, namespace: str = contract.NAMESPACE):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("wbrd_bringup", namespace=namespace, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.latest: Optional[np.ndarray] = None
        self.last_ns = -1
        wros.create_sub(self.node, "joint_states", self._on)

    def _on(self, msg) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if ns <= self.last_ns:
            return  # a re-sent measurement (the HIL twin re-sends a late one): answered already
        self.last_ns = ns
        self.latest = wros.joint_arrays(msg)

    def __call__(self, timeout: float) -> Optional[np.ndarray]:
        deadline = time.monotonic() + timeout
        self.latest = None
        while self.latest is None:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.executor.spin_once(timeout_sec=min(left, 0.05))
        return self.latest

    def flush(self) -> None:
        """Forget what came while a prompt waited (the next frame answers a fresh one)."""
        for _ in range(3):
            self.executor.spin_once(timeout_sec=0)
        self.latest = None

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _joints(text: str):
    out = sorted({int(v) for v in text.split(",") if v.strip()})
    if not out or any(not 1 <= j <= contract.N_JOINTS for j in out):
        raise argparse.ArgumentTypeError(f"joints are 1..{contract.N_JOINTS}, got {text!r}")
    return out


# command-line flag -> key of the wbrd_bringup section it overrides for one run
OVERRIDES = {
    "jog_duty": "jog_duty",
    "jog_frames": "jog_frames",
    "ramp_step": "ramp_step",
    "ramp_hold": "ramp_hold",
    "ramp_max": "ramp_max",
    "move_deg": "ramp_move_deg",
    "timeout": "measurement_timeout",
    "wait": "first_timeout",
}


def _parser() -> argparse.ArgumentParser:
    config = cfg.config_dir()
    own = config / contract.NODE_CONFIG["wbrd_bringup"]
    ap = argparse.ArgumentParser(
        prog="wbrd_bringup",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            f"Reads (without --config-dir): {config / 'robot.yaml'} (the robot) and {own}\n"
            "(section wbrd_bridge: port, baud; section wbrd_bringup: the thresholds below, each\n"
            "option overriding its entry). Exit codes: 0 passed, 1 failed or stopped, 2 bad\n"
            "arguments or configuration, 130 Ctrl-C."
        ),
    )
    ap.add_argument("--port", help="serial device or pyserial URL (default: the bridge's port in config)")
    ap.add_argument("--baud", type=int, help="default: the bridge's baud in config")
    ap.add_argument("--config-dir", type=Path, help="config folder read and written (default: the project's)")
    ap.add_argument("--joints", type=_joints, default=[1, 2, 3, 4, 5], help="e.g. 2,4 (default all)")
    ap.add_argument("--no-pumps", action="store_true", help="skip the pump test")
    ap.add_argument("--yes", action="store_true", help="answer yes to every confirmation (no prompts)")
    ap.add_argument("--dry-run", action="store_true", help="print the plan; open nothing, send nothing")
    ap.add_argument("--no-write", action="store_true", help="measure, report, but do not write config")
    ap.add_argument("--report", type=Path, help="also write the JSON report to this file")
    ap.add_argument(
        "--trace", type=Path, help="write every frame (measurement, duty, pumps, vacuum) as JSON lines"
    )
    where = "(default: wbrd_bringup in config/bridge.yaml)"
    ap.add_argument("--jog-duty", type=int, help=f"counts {where}")
    ap.add_argument("--jog-frames", type=int, help=f"frames {where}")
    ap.add_argument("--ramp-step", type=int, help=f"counts {where}")
    ap.add_argument("--ramp-hold", type=int, help=f"frames {where}")
    ap.add_argument("--ramp-max", type=int, help=f"counts {where}")
    ap.add_argument("--move-deg", type=float, help=f"ramp: lift per level that counts, deg {where}")
    ap.add_argument("--timeout", type=float, help=f"s without joint_states {where}")
    ap.add_argument("--wait", type=float, help=f"s for the first joint_states {where}")
    return ap


def bringup_params(config_dir: Path, args: Optional[argparse.Namespace] = None) -> BringupParams:
    """The ``wbrd_bringup`` section of ``config_dir``/bridge.yaml, typed, with the command
    line's overrides (each checked against the schema's range); ConfigError if invalid."""
    path = Path(config_dir) / contract.NODE_CONFIG["wbrd_bringup"]
    values = cfg.load_param_file(path, "wbrd_bringup")
    where = f"{path} (wbrd_bringup)"
    if args is not None:
        given = {
            key: getattr(args, flag) for flag, key in OVERRIDES.items() if getattr(args, flag) is not None
        }
        if given:
            values = {**values, **given}
            where += " and the command line"
    return tc.build(BringupParams, values, where)


def _prompt(question: str) -> bool:
    while True:
        print(f"{question} [y/n/q] ", end="", file=sys.stderr, flush=True)  # stdout: the report
        line = sys.stdin.readline()
        if not line:  # end of input: nothing more is confirmed
            raise KeyboardInterrupt
        ans = line.strip().lower()
        if ans in ("y", "yes"):
            return True
        if ans in ("n", "no", ""):
            return False
        if ans in ("q", "quit"):
            raise KeyboardInterrupt


def main(argv=None) -> int:
    a = _parser().parse_args(argv)
    log = lambda s: print(f"[wbrd_bringup] {s}", file=sys.stderr, flush=True)  # noqa: E731
    try:
        config_dir = a.config_dir or cfg.config_dir()
        opts = bringup_params(config_dir, a)
        robot = cfg.load_robot(config_dir)
        bridge = cfg.load_param_file(config_dir / "bridge.yaml", "wbrd_bridge")
    except (ValueError, cfg.ConfigError) as exc:
        log(f"error: {exc}")
        return 2
    port_name = a.port or bridge["port"]
    baud = a.baud or int(bridge["baud"])
    if a.dry_run:
        print(plan_text(a.joints, opts, not a.no_pumps, config_dir))
        print(json.dumps({"dry_run": True, "port": port_name, "joints": a.joints}))
        return 0
    if not a.yes and not sys.stdin.isatty():
        log("error: no terminal to confirm on: pass --yes to run unattended")
        return 2

    def on_term(*_):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    import serial

    try:
        port = serial.serial_for_url(port_name, baud, timeout=0, write_timeout=0.1)
    except (serial.SerialException, ValueError, OSError) as exc:
        log(f"error: cannot open {port_name}: {exc} (is the bridge running? stop it first)")
        return 1
    board = SerialBoard(port, opts.reply_timeout)
    source: Optional[JointStatesSource] = None
    bu: Optional[Bringup] = None
    report = BringupReport()
    code = 1
    try:
        source = JointStatesSource()
        src = source

        def confirm(q: str) -> bool:
            if a.yes:
                log(q + " yes (--yes)")
                return True
            ok = _prompt(q)
            src.flush()
            return ok

        bu = Bringup(board, source, robot, opts, log=log, confirm=confirm)
        log(f"on {port_name}: waiting for joint_states ...")
        report = bu.run(a.joints, pumps=not a.no_pumps)
        flips = {j.joint: bool(j.flip) for j in report.joints if j.ok and j.flip is not None}
        report.direction_flip = [flips.get(j) for j in range(1, 6)]  # type: ignore[misc]
        if report.aborted:
            log(f"stopped: {report.aborted}")
        elif not a.no_write:
            report.written = write_results(config_dir, flips, report.dead_zone_comp)
            for w in report.written:
                log(f"wrote {w}")
        code = 0 if report.ok else 1
    except BringupError as exc:
        report.aborted = str(exc)
        log(f"stopped: {exc}")
        code = 1
    except KeyboardInterrupt:
        report.aborted = "interrupted"
        log("interrupted: safe state")
        code = 130
    finally:
        for attempt in range(3):
            try:
                board.safe()  # PWM 0, both pumps holding
                break
            except Exception as exc:  # the port gone: the board's watchdog makes it safe
                if attempt == 2:
                    log(f"could not send the safe frame ({exc}): the board's watchdog stops the motors")
        port.close()
        if source is not None:
            source.close()
        if a.trace and bu is not None:
            a.trace.write_text("".join(json.dumps(e) + "\n" for e in bu.trace))
    out = json.dumps(report.as_dict())
    if a.report:
        a.report.write_text(out + "\n")
    print(out, flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
