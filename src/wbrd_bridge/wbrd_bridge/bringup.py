"""Bring-up of a new robot (pure core of ``wbrd_bringup``; no rclpy): test each pump and its
vacuum sensing, jog one joint at a time with a small duty to confirm its motor's polarity
against the contract's sign, and measure each joint's PWM dead zone by a duty ramp.

**Where the numbers come from.** The board talks the protocol of ``wbrd_bridge.protocol``
over the serial port (this module opens it with pyserial, so the bridge must not be
running). The TIVA board has no encoders: the joint angles come from the camera, i.e. from
``joint_states`` (``wbrd_bringup`` in ``bringup_node.py`` subscribes to it; the emulator's
joint model and the HIL twin publish it the same way). The procedure is frame-driven like
the controller (Algorithm 2 returning to Algorithm 1): one command frame per measurement,
so it lock-steps with the HIL twin and runs at the camera's rate on the robot. Pumps and
seal come from the board's telemetry (vacuum kPa and the sealed flags).

**Procedure** (the robot lies flat on the floor, both cups holding):

1. *Pumps*: per cup, with the other cup holding: pump off for ``pump_off_frames`` (the
   sealed flag must drop: the sensor follows the vent), then on until the board reports it
   sealed (at most ``pump_on_frames``); the time to seal and the vacuum are reported. A
   failed pump stops the bring-up before anything moves.
2. *Polarity*, per joint j: the cup on the longer side of j holds (joints 1, 2: front; 3-5:
   rear), the other is released, so jogging j lifts the shorter side (the least load). From
   flat only a lift can move (a positive angle pitches the next link down, into the floor),
   so the jog is raw duty ``-jog_duty`` for ``jog_frames``: the angle falling by more than
   ``move_deg`` confirms the contract's sign (a positive duty drives the angle positive);
   rising means a reversed motor. If it did not move, raw ``+jog_duty`` is tried: a lift
   then means reversed. Then the joint is driven back to its start angle (at most
   ``jog_duty``) and the cup re-holds.
3. *Dead zone*, per joint: a staircase of lift duties 0, ``ramp_step``, ... up to
   ``ramp_max``, each held ``ramp_hold`` frames; the first level over which the joint lifts by
   ``ramp_move_deg`` or more is the duty that moves it, ``threshold``; the *onset*
   (:func:`onset`, a hinge fitted to every level's lift) refines it below the threshold. The lifted side's
   weight also needs a duty, ``load_duty`` (its static moment about the joint from
   ``config/robot.yaml`` at the start pose, through the nominal motor model
   ``wbrd_common.motor.DcMotor``): a dead band larger than the load starts the motion at the
   dead band itself, one below it is hidden by the load. So ``dead_zone = onset`` when
   ``onset > load_duty + 3 ramp_step`` (the dead zone dominates: to within one step),
   else ``0`` with ``masked = True`` (the duty that holds the load already clears the dead
   band; at most ``onset``). The controller's dead-zone inverse
   (``hadrc.dead_zone_comp``, one value for every joint) gets the median of the joints.

**Results are written** (unless ``--no-write``) to ``config/bridge.yaml``
(``direction_flip``: per joint, the motor is wired reversed; the bridge negates that duty
when it encodes a frame and the reported duty when it decodes one) and
``config/control.yaml`` (``hadrc.dead_zone_comp``), editing only those values' lines
(comments stay).

**Safety.** Nothing moves without a confirmation (``confirm``; ``--yes`` answers yes).
Every frame's telemetry is checked: the board's e-stop or fault stops the bring-up; a
watchdog trip (e.g. while a prompt waits) is re-armed with the safe frame before the next
command; a joint that moves more than ``max_excursion_deg`` from its start stops the jog.
On every exit — done, error, Ctrl-C — the safe frame goes out (PWM 0, both pumps holding).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from wbrd_common.config import RobotConfig
from wbrd_common.contract import N_JOINTS
from wbrd_common.motor import DcMotor

from .params import BringupParams
from .protocol import FrameDecoder, Telemetry, encode_command, stop_frame

REAR, FRONT = 0, 1
CUP_NAMES = ("rear", "front")


class BringupError(RuntimeError):
    """The bring-up cannot go on (the message says why); the board is left safe."""


# ---------------------------------------------------------------- the robot's load
def holding_cup(joint: int) -> int:
    """The cup that holds while joint ``joint`` (1..5) is jogged: the one on its longer
    side, so the jog lifts the shorter side (joints 1, 2: the rear links; 3..5: the front)."""
    return FRONT if joint <= 2 else REAR


def load_moment(robot: RobotConfig, q_body: Sequence[float], joint: int, anchor: int) -> float:
    """Static moment (N m, >= 0) of the free side's weight about joint ``joint`` (1..5),
    the chain held at the ``anchor`` cup with that end link level: the torque the motor
    must give (towards negative angles, a lift) to hold the free side up. Gravity pushes the
    angle positive (the free side down) for either anchor (contract sign: + = the next link
    pitches down)."""
    L = np.asarray(robot.link_lengths, float)
    m = np.asarray(robot.link_masses, float)
    q = np.asarray(q_body, float)
    jc = joint
    if anchor == FRONT:  # the reversed chain: its own angles are the body's reversed
        L, m, q, jc = L[::-1], m[::-1], q[::-1], N_JOINTS + 1 - joint
    phi = np.concatenate(([0.0], np.cumsum(q)))  # pitch-down of links 1..6 in the chain
    x_end = np.cumsum(L * np.cos(phi))  # x of the far end of each link
    x_start = np.concatenate(([0.0], x_end[:-1]))
    x_com = x_start + 0.5 * L * np.cos(phi)
    x_joint = x_end[jc - 1]  # joint jc sits at the far end of chain link jc
    return float(9.81 * np.sum(m[jc:] * (x_com[jc:] - x_joint)))


def load_duty(robot: RobotConfig, q_body: Sequence[float], joint: int, anchor: int) -> float:
    """The duty (counts) the nominal motor needs at rest to hold :func:`load_moment`."""
    return float(
        DcMotor.from_params(robot.motor).duty_for_torque(load_moment(robot, q_body, joint, anchor), 0.0)
    )


# ---------------------------------------------------------------- the serial board
class SerialBoard:
    """The board over a serial port (pyserial ``SerialBase``-like: read/write/close), through
    the codec: one command frame -> its telemetry reply."""

    def __init__(self, port, reply_timeout: float = 0.25, watchdog_s: float = 0.25):
        self.port = port
        self.decoder = FrameDecoder()
        self.reply_timeout = reply_timeout
        self.rearm_after = 0.8 * watchdog_s
        self.seq = 0
        self.last: Optional[Telemetry] = None
        self.last_sent = -math.inf
        self.frames = 0

    def _exchange(self, frame: bytes, seq: int) -> Telemetry:
        """Send one frame and wait for the telemetry that answers it (``seq`` echoed).
        Unsolicited telemetry (the power-on report, the periodic one) may arrive first: it
        is skipped, not taken as the answer. A reply whose ``rejected`` count grew means the
        board refused this frame."""
        rejected_before = None if self.last is None else self.last.rejected
        self.port.read(65536)  # drop unsolicited telemetry: the reply to this frame counts
        self.port.write(frame)
        self.last_sent = time.monotonic()
        self.frames += 1
        deadline = self.last_sent + self.reply_timeout
        reply = None
        while time.monotonic() < deadline:
            for f in self.decoder.feed(self.port.read(4096) or b""):
                if not isinstance(f, Telemetry):
                    continue
                reply = f
                if f.seq == seq:
                    self.last = f
                    return f
                if rejected_before is not None and f.rejected != rejected_before:
                    self.last = f
                    raise BringupError(self._refused(seq, f))
            time.sleep(0.0005)
        if reply is not None:
            self.last = reply
            raise BringupError(self._refused(seq, reply))
        raise BringupError(
            f"no telemetry reply from the board within {self.reply_timeout} s: check the port/baud"
        )

    @staticmethod
    def _refused(seq: int, reply: Telemetry) -> str:
        return (
            f"the board refused frame {seq} (it reports seq {reply.seq}, {reply.rejected} refused, "
            f"watchdog {reply.watchdog}, e-stop {reply.estop})"
        )

    def _next(self) -> int:
        self.seq = (self.seq + 1) & 0xFF
        return self.seq

    def safe(self) -> Telemetry:
        """The safe frame (PWM 0, both pumps holding; enable = 0: also the re-arm frame)."""
        seq = self._next()
        return self._exchange(stop_frame(seq), seq)

    def command(self, duty_raw: Sequence[int], pumps: Tuple[int, int]) -> Telemetry:
        """One enabled frame with the raw board duty (no direction flip applied); re-arms
        first if the board's watchdog may have tripped since the last frame."""
        if self.last is None or self.last.watchdog or time.monotonic() - self.last_sent > self.rearm_after:
            self.safe()
        seq = self._next()
        return self._exchange(encode_command(list(duty_raw), pumps, seq, enable=True), seq)


# ---------------------------------------------------------------- results
@dataclass
class PumpResult:
    cup: str
    ok: bool
    vacuum_off_kpa: int  # after pump_off_frames with the pump off
    sealed_off: bool
    vacuum_on_kpa: int  # when it sealed (or at the end)
    seal_frames: Optional[int]  # frames from pump on to sealed (None: never)
    message: str = ""


@dataclass
class JointResult:
    joint: int
    ok: bool
    flip: Optional[bool] = None  # True: reversed motor
    jog_deg: float = 0.0  # angle change of the jog that moved it (raw duty sign in jog_duty_raw)
    jog_duty_raw: int = 0
    threshold: Optional[int] = None  # smallest lift duty that moved it (counts)
    onset: Optional[float] = None  # duty where the lift starts (extrapolated, counts)
    load_duty: float = 0.0
    dead_zone: Optional[float] = None
    masked: bool = False
    message: str = ""


@dataclass
class BringupReport:
    pumps: List[PumpResult] = field(default_factory=list)
    joints: List[JointResult] = field(default_factory=list)
    dead_zone_comp: Optional[float] = None
    direction_flip: Optional[List[bool]] = None
    written: List[str] = field(default_factory=list)
    ok: bool = False
    aborted: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def onset(lifts: Sequence[Tuple[int, float]], resolution: float = 0.1) -> float:
    """Where the lift starts, from the ramp's levels ``(duty, lift over the level, deg)``: the
    hinge ``lift = k max(duty - onset, 0)`` (k >= 0) fitted by least squares over every level
    (the motor's torque beyond dead band and load, against its damping, grows with the duty),
    ``onset`` on a ``resolution`` grid. Ties go to the largest onset: a lift that jumps from 0
    between two levels (a dead band that cuts the voltage off, as the twin's motors) puts it
    just below the level that moved."""
    d = np.array([x[0] for x in lifts], float)
    s = np.array([x[1] for x in lifts], float)
    best, best_res = 0.0, math.inf
    for c in np.arange(0.0, d.max() + 1e-9, resolution):
        h = np.maximum(d - c, 0.0)
        hh = float(h.dot(h))
        k = max(float(h.dot(s)) / hh, 0.0) if hh > 0 else 0.0
        res = float(np.sum((s - k * h) ** 2))
        if res <= best_res + 1e-12 * max(1.0, best_res):
            best, best_res = float(c), res
    return best


def combined_dead_zone(joints: Sequence[JointResult]) -> Optional[float]:
    """The controller's one ``dead_zone_comp``: the median of the measured joints."""
    vals = [j.dead_zone for j in joints if j.ok and j.dead_zone is not None]
    return float(np.median(vals)) if vals else None


# ---------------------------------------------------------------- the procedure
Measure = Callable[[float], Optional[np.ndarray]]  # timeout -> the next new measurement (rad)


class Bringup:
    """The procedure of the module docstring on a :class:`SerialBoard` and a measurement
    source (``measure(timeout)``: the next new joint-angle measurement, rad, NaN = invalid;
    None on time-out)."""

    def __init__(
        self,
        board: SerialBoard,
        measure: Measure,
        robot: RobotConfig,
        opts: BringupParams,
        log: Callable[[str], None] = print,
        confirm: Callable[[str], bool] = lambda _q: True,
    ):
        self.board, self.measure, self.robot, self.o = board, measure, robot, opts
        self.log, self.confirm = log, confirm
        self.q = np.full(N_JOINTS, np.nan)
        self.telemetry: Optional[Telemetry] = None
        self.trace: List[dict] = []  # one entry per frame: the measurement and what was sent

    # ------------------------------------------------------------ one frame
    def frame(self, duty_raw: Sequence[float], pumps: Tuple[int, int]) -> np.ndarray:
        """Wait for the next measurement, answer it with one command frame; the measurement
        (taken before this frame acts)."""
        timeout = self.o.measurement_timeout if self.trace else self.o.first_timeout
        q = self.measure(timeout)
        if q is None:
            raise BringupError(
                f"no joint_states for {timeout} s: is the camera node running (and the robot in its view)?"
            )
        self.q = np.asarray(q, float)
        raw = [int(round(d)) for d in duty_raw]
        t = self.board.command(raw, pumps)
        self.telemetry = t
        self.trace.append(
            {
                "q_deg": [round(math.degrees(v), 3) for v in self.q],
                "duty_raw": raw,
                "pumps": list(pumps),
                "applied": list(t.duty),
                "vacuum_kpa": list(t.vacuum_kpa),
                "sealed": list(t.sealed),
            }
        )
        if t.estop:
            raise BringupError("the board reports its e-stop: bring-up stopped")
        if t.fault:
            raise BringupError("the board reports a fault: bring-up stopped")
        return self.q

    def hold(self, pumps: Tuple[int, int], frames: int) -> np.ndarray:
        for _ in range(frames):
            self.frame([0] * N_JOINTS, pumps)
        return self.q

    def _angle(self, joint: int) -> float:
        v = float(self.q[joint - 1])
        if not math.isfinite(v):
            raise BringupError(f"the camera does not see joint {joint} (NaN): check the view and the markers")
        return math.degrees(v)

    # ------------------------------------------------------------ pumps
    def pump_test(self, cup: int) -> PumpResult:
        o = self.o
        other = 1 - cup
        pumps_off = (1, 0) if cup == FRONT else (0, 1)
        name = CUP_NAMES[cup]
        self.hold(pumps_off, o.pump_off_frames)
        t = self._tel()
        vac_off, sealed_off = t.vacuum_kpa[cup], t.sealed[cup]
        seal_frames = None
        for i in range(o.pump_on_frames):
            self.frame([0] * N_JOINTS, (1, 1))
            t = self._tel()
            if t.sealed[cup]:
                seal_frames = i + 1
                break
        ok, msg = True, ""
        if sealed_off:
            ok, msg = (
                False,
                f"{name} cup still reports sealed with its pump off ({vac_off} kPa): sensor stuck?",
            )
        elif seal_frames is None:
            ok, msg = (
                False,
                f"{name} cup did not seal within {o.pump_on_frames} frames ({t.vacuum_kpa[cup]} kPa)",
            )
        elif not t.sealed[other]:
            ok, msg = False, f"the {CUP_NAMES[other]} cup lost its seal while the {name} pump was tested"
        r = PumpResult(name, ok, int(vac_off), bool(sealed_off), int(t.vacuum_kpa[cup]), seal_frames, msg)
        self.log(
            f"pump {name}: off -> {vac_off} kPa (sealed {sealed_off}); on -> "
            + (
                f"sealed after {seal_frames} frames, {t.vacuum_kpa[cup]} kPa"
                if seal_frames
                else "never sealed"
            )
            + (f": {msg}" if msg else ": ok")
        )
        return r

    def _tel(self) -> Telemetry:
        assert self.telemetry is not None
        return self.telemetry

    # ------------------------------------------------------------ joints
    def _jog(self, joint: int, duty_raw: float, pumps, frames: int) -> float:
        """Raw duty on one joint for ``frames`` frames (stops early past the excursion
        limit), then one frame at 0; the angle change, deg."""
        a0 = self._angle(joint)
        duty = [0.0] * N_JOINTS
        duty[joint - 1] = duty_raw
        for _ in range(frames):
            self.frame(duty, pumps)
            if abs(self._angle(joint) - a0) > self.o.max_excursion_deg:
                break
        self.frame([0] * N_JOINTS, pumps)
        return self._angle(joint) - a0

    def _return(self, joint: int, target_deg: float, sign: int, pumps) -> None:
        """Drive joint back to ``target_deg`` (contract duty = gain * error, at most
        jog_duty; raw = sign * contract)."""
        o = self.o
        for _ in range(o.return_frames):
            err = target_deg - self._angle(joint)
            if abs(err) <= o.return_tol_deg:
                break
            u = float(np.clip(o.return_gain * err, -o.jog_duty, o.jog_duty))
            duty = [0.0] * N_JOINTS
            duty[joint - 1] = sign * u
            self.frame(duty, pumps)
        self.frame([0] * N_JOINTS, pumps)

    def joint_test(self, joint: int) -> JointResult:
        o = self.o
        anchor = holding_cup(joint)
        pumps = (1, 0) if anchor == REAR else (0, 1)
        r = JointResult(joint, ok=False)
        self.hold(pumps, o.settle_frames)  # release the free cup
        a0 = self._angle(joint)
        r.load_duty = round(load_duty(self.robot, self.q, joint, anchor), 2)
        # polarity: a lift (negative angle) is the only motion possible from flat
        for raw in (-o.jog_duty, o.jog_duty):
            d = self._jog(joint, raw, pumps, o.jog_frames)
            if abs(d) >= o.move_deg:
                r.jog_deg, r.jog_duty_raw = round(d, 2), raw
                r.flip = (d > 0) != (raw > 0)  # contract: positive duty -> angle rises
                break
        if r.flip is None:
            r.message = (
                f"joint {joint} did not move {o.move_deg} deg at duty +-{o.jog_duty} for "
                f"{o.jog_frames} frames: motor, wiring or driver? (try a larger --jog-duty)"
            )
            self.log(r.message)
            self.hold((1, 1), o.settle_frames)
            return r
        sign = -1 if r.flip else 1
        self.log(
            f"joint {joint}: raw duty {r.jog_duty_raw:+d} moved it {r.jog_deg:+.1f} deg -> "
            + ("REVERSED motor (direction_flip)" if r.flip else "polarity as the contract")
        )
        self._return(joint, a0, sign, pumps)
        # dead zone: staircase of lift duties (contract negative); a level's lift is read at
        # the first frame of the next level (the measurement taken before it acts)
        duty = [0.0] * N_JOINTS
        start = self._angle(joint)
        prev: Optional[Tuple[int, float]] = None
        lifts: List[Tuple[int, float]] = []  # (duty, lift over its level, deg)
        levels: List[Optional[int]] = [*range(0, o.ramp_max + 1, o.ramp_step), None]
        for d in levels:
            duty[joint - 1] = 0.0 if d is None else -sign * d
            self.frame(duty, pumps)
            now = self._angle(joint)
            if prev is not None:
                lifts.append((prev[0], prev[1] - now))
                if prev[0] > 0 and prev[1] - now >= o.ramp_move_deg:
                    r.threshold = prev[0]
                    break
                if start - now > o.max_excursion_deg:
                    break
            if d is None:
                break
            prev = (d, now)
            for _ in range(o.ramp_hold - 1):
                self.frame(duty, pumps)
        self.frame([0] * N_JOINTS, pumps)
        self._return(joint, a0, sign, pumps)
        self.hold((1, 1), o.settle_frames)
        if r.threshold is None:
            r.message = f"joint {joint}: no lift up to duty {o.ramp_max} in the dead-zone ramp"
            self.log(r.message)
            return r
        r.onset = round(onset(lifts), 1)
        r.masked = r.onset <= r.load_duty + 3 * o.ramp_step
        r.dead_zone = 0.0 if r.masked else r.onset
        r.ok = True
        self.log(
            f"joint {joint}: lifts at duty {r.threshold}, onset {r.onset:.1f} (load {r.load_duty:.1f}): "
            + (
                f"dead zone <= {r.onset:.1f}, masked by the load (0)"
                if r.masked
                else f"dead zone {r.dead_zone:.1f}"
            )
        )
        return r

    # ------------------------------------------------------------ all of it
    def run(self, joints: Sequence[int] = (1, 2, 3, 4, 5), pumps: bool = True) -> BringupReport:
        rep = BringupReport()
        t = self.board.safe()
        if t.estop:
            raise BringupError("the board reports its e-stop latched: release it first")
        if pumps:
            for cup in (REAR, FRONT):
                if not self.confirm(f"test the {CUP_NAMES[cup]} pump (the other cup holds; nothing moves)?"):
                    continue
                rep.pumps.append(self.pump_test(cup))
            bad = [p for p in rep.pumps if not p.ok]
            if bad:
                rep.aborted = "; ".join(p.message for p in bad) + ": no joint is jogged"
                return rep
        for j in joints:
            cup = CUP_NAMES[holding_cup(j)]
            if not self.confirm(
                f"jog joint {j}: {CUP_NAMES[1 - holding_cup(j)]} cup released, {cup} cup holding, "
                f"duty +-{self.o.jog_duty} for {self.o.jog_frames} frames, then a ramp up to "
                f"{self.o.ramp_max}?"
            ):
                continue
            rep.joints.append(self.joint_test(j))
        rep.dead_zone_comp = combined_dead_zone(rep.joints)
        rep.ok = all(p.ok for p in rep.pumps) and all(j.ok for j in rep.joints)
        return rep


# ---------------------------------------------------------------- writing config
def set_yaml_value(text: str, key_path: Sequence[str], value: str) -> str:
    """``text`` with the scalar/flow value of ``key_path`` (inside ``ros__parameters``,
    nested by indentation) replaced by ``value``; the line's comment and every other line
    stay. ValueError if the key is not found."""
    lines = text.splitlines(keepends=True)
    depth = 0
    indent_of: List[int] = []
    for i, line in enumerate(lines):
        s = line.lstrip(" ")
        if not s.strip() or s.startswith("#"):
            continue
        ind = len(line) - len(s)
        while indent_of and ind <= indent_of[-1]:
            indent_of.pop()
            depth -= 1
        m = re.match(r"([^\s:#]+):(\s*)([^#\n]*?)(\s*)(#.*)?(\r?\n)?$", s)
        if not m:
            continue
        if depth < len(key_path) and m.group(1) == key_path[depth]:
            if depth == len(key_path) - 1:
                comment = m.group(5) or ""
                sep = m.group(4) if comment else ""
                if comment and len(sep) < 1:
                    sep = " "
                lines[i] = f"{' ' * ind}{m.group(1)}: {value}{sep}{comment}{m.group(6) or ''}"
                return "".join(lines)
            indent_of.append(ind)
            depth += 1
    raise ValueError(f"key {'.'.join(key_path)} not found")


def _section_path(text: str, node: str, keys: Sequence[str]) -> List[str]:
    for head in (f"/**/{node}", node):
        if re.search(rf"^{re.escape(head)}:", text, re.M):
            return [head, "ros__parameters", *keys]
    raise ValueError(f"no section for {node}")


def write_results(config_dir: Path, flips: Dict[int, bool], dead_zone_comp: Optional[float]) -> List[str]:
    """Write the measured flips (joint -> reversed) into bridge.yaml ``direction_flip``
    (other joints keep their value) and the dead zone into control.yaml
    ``hadrc.dead_zone_comp``; the files written."""
    import yaml

    written = []
    if flips:
        path = Path(config_dir) / "bridge.yaml"
        text = path.read_text()
        doc = yaml.safe_load(text)
        cur = list(doc["/**/wbrd_bridge"]["ros__parameters"]["direction_flip"])
        for j, f in flips.items():
            cur[j - 1] = bool(f)
        new = set_yaml_value(
            text,
            _section_path(text, "wbrd_bridge", ["direction_flip"]),
            "[" + ", ".join("true" if f else "false" for f in cur) + "]",
        )
        assert yaml.safe_load(new)["/**/wbrd_bridge"]["ros__parameters"]["direction_flip"] == cur
        path.write_text(new)
        written.append(str(path))
    if dead_zone_comp is not None:
        path = Path(config_dir) / "control.yaml"
        text = path.read_text()
        value = round(min(max(float(dead_zone_comp), 0.0), 60.0), 1)
        new = set_yaml_value(
            text, _section_path(text, "wbrd_controller", ["hadrc", "dead_zone_comp"]), f"{value}"
        )
        assert (
            yaml.safe_load(new)["/**/wbrd_controller"]["ros__parameters"]["hadrc"]["dead_zone_comp"] == value
        )
        path.write_text(new)
        written.append(str(path))
    return written


def plan_text(joints: Sequence[int], opts: BringupParams, pumps: bool, config_dir: Path) -> str:
    """What a run would do (``--dry-run``: nothing is sent, nothing written)."""
    out = []
    if pumps:
        for cup in (REAR, FRONT):
            out.append(
                f"pump {CUP_NAMES[cup]}: off {opts.pump_off_frames} frames (sealed must drop), on up to "
                f"{opts.pump_on_frames} frames (must seal); the other cup holds"
            )
    for j in joints:
        a = holding_cup(j)
        out.append(
            f"joint {j}: {CUP_NAMES[a]} cup holds, {CUP_NAMES[1 - a]} released; jog raw duty "
            f"-{opts.jog_duty} (then +{opts.jog_duty} if it did not move) for {opts.jog_frames} frames; "
            f"return; lift ramp 0..{opts.ramp_max} step {opts.ramp_step} x {opts.ramp_hold} frames; return"
        )
    out.append(
        f"writes {Path(config_dir) / 'bridge.yaml'} (direction_flip) and "
        f"{Path(config_dir) / 'control.yaml'} (hadrc.dead_zone_comp)"
    )
    return "\n".join(out)
