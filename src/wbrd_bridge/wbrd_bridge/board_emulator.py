"""wbrd_board_emulator: the TIVA board's serial behaviour on a pseudo-terminal.

Opens a pty pair, prints ``PTY <path>`` (and makes ``--link`` a symlink to it), then
serves the protocol of ``wbrd_bridge.protocol`` with the firmware behaviour of
``wbrd_bridge.board.Board`` (sequence/stale/reserved-bit rules, watchdog, e-stop, vacuum
model) through ``wbrd_bridge.pty_board.PtyBoard``, printing one JSON line per accepted
command (what the board drives after it), refused frame or watchdog trip on stdout. For
bridge tests and hardware-free sessions:

    wbrd_board_emulator --link /tmp/wbrd_tiva --joint-states &
    ros2_ws/wbrd_graph.sh hw --port /tmp/wbrd_tiva --measurement joint_states

**Joint model** (``--joint-states``; for bring-up, which needs the joint angles the real
robot's camera measures): the emulator also stands in for the robot's joints and its camera
(:class:`JointPlant`) and publishes ``joint_states`` every control period (stamped with the
wall clock) through ``emulator_camera_node``, a process of its own so that a slow DDS write
never stalls the board's loop (its watchdog is 250 ms). Options to drill a bring-up: ``--reverse 2,4``
(those motors wired reversed: the board's positive duty turns them negative) and
``--dead-zone 0,0,0,20,12`` (counts per joint, or one value: below it a motor gets no
voltage, as in the twin's ``wbrd_sim.motor``).

**Broken vacuum sensor** (``--broken-vacuum rear|front[:zero|rail]``, a drill for
``wbrd_board_check``): that cup's sensor reads 0 kPa whatever its pump does (``zero``, the
default: a cut wire, a dead sensor) or sits at its rail (``rail``: the full-scale reading,
``wbrd_board.vacuum_full_scale_kpa``, with the saturated flag), so the board check fails
naming the cup.

Signals (drills and fault tests): SIGUSR1 toggles a one-way link fault (every byte chunk
from the PC arrives corrupted), SIGUSR2 toggles the board's e-stop input (a button: latches
the e-stop while pressed). SIGSTOP/SIGCONT stall and resume the board as a hung firmware would.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from typing import Sequence, Tuple

import numpy as np

from wbrd_common import config as cfg
from wbrd_common.config import RobotConfig
from wbrd_common.contract import N_JOINTS
from wbrd_common.motor import DcMotor

from .board import Board, board_params
from .board_check import CUPS
from .bringup import FRONT, REAR, load_moment
from .pty_board import PtyBoard


class JointPlant:
    """The robot's joints behind the emulated board, quasi-static (no rclpy, no pybullet).

    Lying flat on the floor (every angle 0). With both cups holding (or neither) the chain
    is closed and nothing moves; with one cup holding the other side is free and each joint
    turns at the steady speed of its motor against the free side's weight and the motor's
    damping (back-EMF, viscous friction): ``w = (tau_m(d) + tau_load(q)) / (B_emf + b)``,
    ``tau_m`` from the nominal ``DcMotor`` at rest, ``tau_load`` =
    ``bringup.load_moment`` (pushing the angle positive, towards the floor). The floor
    stops every angle at 0 (a positive angle would pitch the free side into it). Plant
    deviations: ``reverse`` (joints 1..5 wired reversed) and ``dead_zone`` (counts: a
    smaller |duty| gives no voltage).
    """

    def __init__(
        self, robot: RobotConfig, reverse: Sequence[int] = (), dead_zone: Sequence[float] = (0.0,) * 5
    ):
        self.robot = robot
        self.motor = DcMotor.from_params(robot.motor)
        self.damping = self.motor.emf_damping + robot.motor.viscous_friction
        self.sign = np.array([-1.0 if j + 1 in set(reverse) else 1.0 for j in range(N_JOINTS)])
        self.dead_zone = np.broadcast_to(np.asarray(dead_zone, float), (N_JOINTS,)).copy()
        self.q = np.zeros(N_JOINTS)

    def step(self, duty: Sequence[float], pumps: Sequence[int], dt: float) -> np.ndarray:
        if dt <= 0 or int(pumps[0]) == int(pumps[1]):
            return self.q
        anchor = REAR if pumps[0] else FRONT
        d = self.sign * np.asarray(duty, float)
        d = np.where(np.abs(d) >= self.dead_zone, d, 0.0)
        tau = self.motor.torque_from_duty(d, 0.0)
        load = np.array([load_moment(self.robot, self.q, j + 1, anchor) for j in range(N_JOINTS)])
        self.q = np.minimum(self.q + (tau + load) / self.damping * dt, 0.0)
        return self.q


def _joint_list(text: str) -> list:
    out = [int(v) for v in text.split(",") if v.strip()] if text else []
    if any(not 1 <= j <= N_JOINTS for j in out):
        raise argparse.ArgumentTypeError(f"joints are 1..{N_JOINTS}, got {text!r}")
    return out


def _dead_zone(text: str) -> list:
    v = [float(x) for x in text.split(",")]
    if len(v) not in (1, N_JOINTS) or any(x < 0 for x in v):
        raise argparse.ArgumentTypeError(f"one value or {N_JOINTS} values >= 0, got {text!r}")
    return v * N_JOINTS if len(v) == 1 else v


BROKEN_MODES = ("zero", "rail")


def _broken_vacuum(text: str) -> Tuple[int, str]:
    cup, _, mode = text.partition(":")
    if cup not in CUPS or (mode or "zero") not in BROKEN_MODES:
        raise argparse.ArgumentTypeError(f"need rear|front[:zero|rail], got {text!r}")
    return CUPS.index(cup), (mode or "zero")


def break_sensor(board: Board, cup: int, mode: str, full_scale_kpa: float) -> None:
    """Cup ``cup`` (0 rear, 1 front)'s sensor stuck at 0 kPa or at its rail (saturated)."""
    board.sensor_stuck[cup] = 0.0 if mode == "zero" else full_scale_kpa
    board.saturated_input = mode == "rail"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_board_emulator", description=__doc__.splitlines()[0])
    ap.add_argument("--link", help="create this symlink to the pty slave")
    ap.add_argument(
        "--watchdog", type=float, default=None, help="board watchdog, s (default: config/bridge.yaml)"
    )
    ap.add_argument("--telemetry-rate", type=float, default=10.0, help="unsolicited telemetry, Hz")
    ap.add_argument("--joint-states", action="store_true", help="joint model: publish joint_states")
    ap.add_argument("--reverse", type=_joint_list, default=[], help="joints wired reversed, e.g. 2,4")
    ap.add_argument("--dead-zone", type=_dead_zone, default=[0.0], help="counts, one or per joint")
    ap.add_argument(
        "--broken-vacuum",
        type=_broken_vacuum,
        default=None,
        metavar="CUP[:MODE]",
        help="rear|front, :zero (default, reads 0 kPa) or :rail (full scale, saturated)",
    )
    a = ap.parse_args(argv)
    params = board_params()
    if a.watchdog is not None:
        params["watchdog_s"] = a.watchdog
    board = Board(**params)
    if a.broken_vacuum is not None:
        full_scale = cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_board")[
            "vacuum_full_scale_kpa"
        ]
        cup, mode = a.broken_vacuum
        break_sensor(board, cup, mode, float(full_scale))
    plant = camera = None
    if a.joint_states:
        robot = cfg.load_robot()
        plant = JointPlant(robot, a.reverse, a.dead_zone)
        from .emulator_camera_node import EmulatorCamera

        camera = EmulatorCamera()
    pty = PtyBoard(board, a.link, a.telemetry_rate, on_event=lambda ev: print(json.dumps(ev), flush=True))
    print(f"PTY {pty.path}", flush=True)
    running = [True]
    signal.signal(signal.SIGTERM, lambda *_: running.__setitem__(0, False))
    signal.signal(signal.SIGINT, lambda *_: running.__setitem__(0, False))

    # SIGUSR1 / SIGUSR2 only count here; the loop applies them and prints the event. (Printing
    # inside the handler could land in the middle of the loop's own line, between its text and
    # its newline, and a reader of one JSON object per line would choke on the merged line.)
    pending = {signal.SIGUSR1: 0, signal.SIGUSR2: 0}

    def count(signum, _frame):
        pending[signum] += 1

    def apply_toggles() -> None:
        for signum in (signal.SIGUSR1, signal.SIGUSR2):
            while pending[signum]:
                pending[signum] -= 1
                if signum == signal.SIGUSR1:
                    pty.corrupt_rx = not pty.corrupt_rx
                    ev = {"event": "corrupt_rx", "on": pty.corrupt_rx}
                else:
                    with pty.cond:
                        board.estop_input = not board.estop_input
                    ev = {"event": "estop_input", "on": board.estop_input}
                print(json.dumps({"t": round(pty.now(), 4), **ev}), flush=True)

    signal.signal(signal.SIGUSR1, count)
    signal.signal(signal.SIGUSR2, count)
    try:
        t_prev = t_pub = time.monotonic()
        while running[0]:
            apply_toggles()
            pty.poll(0.002)
            if plant is not None and camera is not None:
                now = time.monotonic()
                duty, pumps = pty.outputs()
                plant.step(duty, pumps, now - t_prev)
                t_prev = now
                if now >= t_pub:
                    camera.publish(plant.q)
                    t_pub += plant.robot.control_period
                    t_pub = max(t_pub, now)
    finally:
        pty.close()
        if camera is not None:
            camera.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
