"""wbrd_bridge: the RS-232 bridge to the TIVA TM4C1294 board (paper section 6.2,
Algorithm 2 steps 6-19), as a lifecycle node (hardware is touched).

Consumes exactly what the twin consumes — ``actuation`` (wbrd_interfaces/Actuation: duties,
pumps, enable) — and sends exactly one command frame per actuation (``wbrd_bridge.protocol``);
publishes ``board/state`` (wbrd_interfaces/BoardState) from each telemetry frame, stamped
with its receipt on the PC's system clock (also in hil, where the bridge's ROS clock is the
twin's sim time), with the stamp of the actuation whose frame the board reports applied.

Lifecycle: configure opens the port (retrying for ``open_timeout`` s at start: a port that
cannot be opened makes the process exit 1 with the reason, so the graph stops), activate
starts sending (the re-arm frame first), deactivate sends the safe frame (PWM off, pumps
holding), cleanup closes the port. ``autostart`` configures and activates on start (pip
installs have no lifecycle CLI).

**Faults** (``link_health``: the board's watchdog tripped while commanding, its frame-error
count rising, its sequence not advancing, telemetry silent for ``telemetry_timeout``, a
serial error) put the bridge in its safe state at once: the safe frame goes out, an error
is logged, ``/diagnostics`` reports ERROR (published at once), and from then on every
actuation is answered with the safe frame. **Recovery** runs by itself: after a serial
error the port is closed and re-opened with back-off (``reconnect_min`` doubling up to
``reconnect_max``); the bridge sends the re-arm/safe frame every ``keepalive_period`` and
resumes forwarding actuations only after ``healthy_reports`` good reports in a row. It
never replays an actuation: the next one the controller sends is the first to move a motor
(the controller decides whether a gait goes on; it sees the fault in ``board/state``).

**Refused actuations** — each answered with the safe frame, counted by kind in
``/diagnostics`` (WARN while any is within ``report_window``), logged (throttled):

* ``malformed_payload``: the raw CDR bytes are not exactly one Actuation (the bridge
  subscribes raw and reads them with ``actuation_cdr.parse_actuation``: a duty array of the
  wrong length, a truncated or empty payload is refused, never deserialized into other values);
* ``stale`` / ``future`` / ``not_advancing``: ``admission.Admission`` (older than
  ``max_actuation_age`` on the bridge's ROS clock — sim time in hil, see admission.py — ahead
  of it by more than ``future_tolerance``, a stamp not after the last admitted one), and never
  a backlog: the subscription's queue is drained at each delivery so only the newest queued
  actuation is judged (the older ones are counted ``superseded``, no frame), and after a gap
  of ``stream_gap`` s or ``refusal_run`` refusals the first fresh one restarts the stream;
* ``contract``: |duty| > 255, or both pumps off while a duty is non-zero.

**Duty cap**: an admitted |duty| above ``duty_cap`` is clipped to it (counted ``clipped``),
as the board clips to its own cap: the cap bounds what is driven, it does not stop a gait.
Below 255 the bridge also sends it to the board as its run-time cap (the duty-cap frame,
``protocol.encode_cap``) at activation, after every boot frame and re-open, and every
``keepalive_period`` until the telemetry reports it in force; until then an enabled
actuation is refused (``cap_pending``: the safe frame), so the board enforces the cap too.

If no actuation arrives for ``command_timeout`` the bridge
sends the safe frame and repeats it every ``keepalive_period`` while idle, so the board's
own watchdog trips only when the bridge or the link is gone.

**Malformed telemetry** (the decoder's kinds: ``crc``, ``unknown_type``, ``wrong_length``,
``echoed_command`` — a command frame coming back from the board) is counted by kind in
``/diagnostics``: WARN while any is within ``report_window``, ERROR above
``malformed_error_rate``. The message always says what is happening now
(``bridge_status.bridge_status``, a pure function of the node's state), e.g. "cannot open
PORT: ...: retrying in 0.5 s" while it retries after a board restart. Timers run on the
steady clock (under sim time the ROS clock stands still while the twin waits for a frame).

**Direction flip** (``direction_flip``, per joint, written by ``wbrd_bringup``): a motor wired
reversed has its duty negated in every frame sent and in the duty the board reports back,
so on every topic a positive duty still drives the angle positive (the contract's sign).

**E-stop**: latched by the ``estop`` topic (std_msgs/Bool, true), the ``~/estop`` service
(std_srvs/Trigger) or the board reporting its e-stop (a button: the telemetry's e-stop
flag). While latched only the e-stop safe frame goes out (PWM off, pumps holding, the
e-stop request bit set, so a board that restarts latches again). It survives a reconnect
and is cleared only by the ``~/estop_reset`` service (which sends the board's reset bit;
refused while the board still reports its e-stop input).
"""

from __future__ import annotations

import time
from typing import Any, Dict, Optional

import serial
from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from std_srvs.srv import Trigger

from wbrd_common import ros as wros
from wbrd_common.contract import DUTY_MAX, N_JOINTS
from wbrd_interfaces.msg import BoardState

from .actuation_cdr import ActuationFormatError, parse_actuation
from .admission import Admission, AdmissionConfig
from .bridge_status import BridgeView, RecentEvents, bridge_status
from .link_health import Backoff, HealthConfig, LinkHealth
from .params import BridgeParams
from .protocol import (
    TYPE_CAP,
    TYPE_COMMAND,
    TYPE_INFO_REQUEST,
    Boot,
    FrameDecoder,
    ProtocolError,
    Telemetry,
    cap_in_force,
    check_duty,
    encode_cap,
    encode_command,
    stop_frame,
)

EXIT_PORT = 1


def new_decoder() -> FrameDecoder:
    """The bridge's telemetry decoder: a PC -> board frame (command, duty cap, info request)
    coming from the board is an echo, counted."""
    return FrameDecoder(unexpected={t: "echoed_command" for t in (TYPE_COMMAND, TYPE_CAP, TYPE_INFO_REQUEST)})


def cap_duty(duty, cap: int):
    """(duty with every |duty| clipped to ``cap``, sign kept; how many were clipped)."""
    out = [max(-cap, min(cap, d)) for d in duty]
    return out, sum(1 for a, b in zip(duty, out) if a != b)


def check_actuation(duty, pumps) -> None:
    """The bridge's own contract checks beyond the codec's: ProtocolError if both pumps are
    off while a joint is driven (nothing would hold the robot)."""
    if not any(pumps) and any(abs(d) > 0 for d in duty):
        raise ProtocolError(
            f"both pumps off while driving (duty {list(map(int, duty))}): nothing holds the robot"
        )


class Bridge(LifecycleNode):
    def __init__(self):
        super().__init__("wbrd_bridge")
        p, _ = wros.declare_typed(self, BridgeParams)
        self.cfg: BridgeParams = p
        self.port_name = p.port
        self.flip = tuple(-1.0 if f else 1.0 for f in p.direction_flip)  # contract <-> board duty
        self.port: Optional[serial.SerialBase] = None
        self.health = LinkHealth(
            HealthConfig(p.seq_stuck_frames, p.frame_error_limit, p.error_window, p.healthy_reports)
        )
        self.backoff = Backoff(p.reconnect_min, p.reconnect_max)
        self.active = False
        self.fatal: Optional[str] = None  # set: the process exits EXIT_PORT
        self.fault: Optional[str] = None  # the link fault in force (None = healthy)
        self.error = ""  # last error, for diagnostics
        self.estop = False
        self.estop_reason = ""
        self.board_estop = False
        self.reset_seq: Optional[int] = None  # e-stop reset frame sent, not yet reported applied
        self.seq = 0
        self.duty = [0.0] * N_JOINTS
        self.pumps = (1, 1)
        self.sent_stamps: Dict[int, Any] = {}  # seq -> stamp of the actuation it carried
        self.last_command = self.last_sent = self.last_telemetry = 0.0
        self.board_boot: Optional[Boot] = None  # the board's last boot frame (reset cause, clock)
        self.next_reopen = 0.0
        self.safe = True
        self.frames_sent = self.refused = self.faults = self.recoveries = 0
        self.clipped = self.superseded = 0
        self.cap_in_force = p.duty_cap >= DUTY_MAX  # the board reports our cap (255: nothing to send)
        self.last_cap_sent = -1e9
        self.refusals: Dict[str, int] = {}  # kind -> count since start
        self._refusal_logged: Dict[str, float] = {}  # kind -> steady time of its last log line
        self.admission = Admission(
            AdmissionConfig(p.max_actuation_age, p.future_tolerance, p.stream_gap, p.refusal_run)
        )
        self.recent_refused = RecentEvents(p.report_window)
        self.recent_malformed = RecentEvents(p.report_window)
        self._malformed_seen: Dict[str, int] = {}
        self.malformed_total: Dict[str, int] = {}  # kind -> count since start
        self.decoder = new_decoder()
        self.state_pub = wros.create_pub(self, "board/state")
        self.diag_pub = wros.create_pub(self, "/diagnostics")
        self.act_sub = wros.create_sub(self, "actuation", self._on_actuation, raw=True)
        wros.create_sub(self, "estop", self._on_estop_topic)
        self.create_service(Trigger, "~/estop", self._srv_estop)
        self.create_service(Trigger, "~/estop_reset", self._srv_estop_reset)
        # steady timers: under use_sim_time (hil) the ROS clock stands still while the twin
        # waits for the board's frame, and the bridge must keep reading the port meanwhile
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall = Clock(clock_type=ClockType.SYSTEM_TIME)
        self.create_timer(0.005, self._poll, clock=self.steady)
        self.create_timer(1.0, self._diagnostics, clock=self.steady)
        if p.autostart:
            if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
                self.trigger_activate()
            else:
                self.fatal = self.error

    # ----------------------------------------------------------- lifecycle
    def _open(self) -> bool:
        try:
            self.port = serial.serial_for_url(self.port_name, self.cfg.baud, timeout=0, write_timeout=0.1)
        except (serial.SerialException, ValueError, OSError) as exc:
            self.error = f"cannot open {self.port_name}: {exc}"
            return False
        self._count_malformed()  # the old decoder's last counts, then a fresh one
        self.decoder = new_decoder()
        self._malformed_seen = {}
        self.health.reset()
        return True

    def on_configure(self, state: State) -> TransitionCallbackReturn:
        deadline = time.monotonic() + self.cfg.open_timeout
        while not self._open():
            if time.monotonic() >= deadline:
                self.get_logger().error(f"{self.error} (tried for {self.cfg.open_timeout} s)")
                return TransitionCallbackReturn.FAILURE
            time.sleep(0.1)
        self.error = ""
        self.get_logger().info(f"opened {self.port_name} at {self.cfg.baud} baud")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: State) -> TransitionCallbackReturn:
        self.active = True
        self.last_command = self.last_telemetry = time.monotonic()
        self._send_safe()  # the re-arm frame (enable = 0)
        self._send_cap()
        return super().on_activate(state)

    def on_deactivate(self, state: State) -> TransitionCallbackReturn:
        self.active = False
        self._send_safe()
        return super().on_deactivate(state)

    def on_cleanup(self, state: State) -> TransitionCallbackReturn:
        self._close()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: State) -> TransitionCallbackReturn:
        self._send_safe()
        self._close()
        return TransitionCallbackReturn.SUCCESS

    def close(self) -> None:
        self._send_safe()
        self._close()

    # ----------------------------------------------------------- I/O
    def _next_seq(self) -> int:
        self.seq = (self.seq + 1) & 0xFF
        return self.seq

    def _write(self, frame: bytes, seq: int) -> bool:
        if self.port is None:
            return False
        try:
            self.port.write(frame)
        except (serial.SerialException, OSError) as exc:
            self._link_fault(f"serial write failed: {exc}", io_error=True)
            return False
        self.frames_sent += 1
        self.last_sent = time.monotonic()
        self.health.sent(seq)
        return True

    def _send_cap(self, reset: bool = True) -> None:
        """The run-time duty cap to the board (below 255 only); ``reset``: the board may not
        have it (a boot frame, a re-open), so enabled actuations wait for its report."""
        if self.cfg.duty_cap >= DUTY_MAX or self.port is None:
            return
        if reset:
            self.cap_in_force = False
        self.last_cap_sent = time.monotonic()
        try:
            self.port.write(encode_cap(self.cfg.duty_cap))
        except (serial.SerialException, OSError) as exc:
            self._link_fault(f"serial write failed: {exc}", io_error=True)

    def _send_safe(self) -> None:
        """The safe frame (PWM 0, pumps holding; also the board's re-arm frame), with the
        e-stop request bit while the e-stop is latched."""
        self.duty = [0.0] * N_JOINTS
        self.pumps = (1, 1)
        self.safe = True
        seq = self._next_seq()
        frame = (
            encode_command([0] * N_JOINTS, (1, 1), seq, enable=False, estop=True)
            if self.estop
            else stop_frame(seq)
        )
        self._write(frame, seq)

    def _link_fault(self, why: str, io_error: bool = False) -> None:
        """Board-side evidence or a serial error: safe state, error log, diagnostics ERROR."""
        first = self.fault is None
        self.fault = self.error = why
        if first:
            self.faults += 1
            self.get_logger().error(
                f"link fault: {why}: safe state (PWM 0, pumps holding); "
                "actuations are answered with the safe frame until the board is "
                "healthy again"
            )
        if io_error:
            self._close()
            self.next_reopen = time.monotonic() + self.backoff.next()
        else:
            self._send_safe()
        self.health.reset()
        self._diagnostics()

    def _take_queued(self):
        """Every actuation already queued behind the one being handled, oldest first (the
        executor hands them over one per wake-up; a stalled delivery queues up to the
        reader's depth)."""
        out = []
        try:
            with self.act_sub.handle:
                while True:
                    taken = self.act_sub.handle.take_message(self.act_sub.msg_type, True)
                    if taken is None:
                        return out
                    out.append(taken[0])
        except Exception:  # a destroyed subscription (shutdown): nothing more to take
            return out

    def _count_refusal(self, kind: str, why: str, n: int = 1) -> None:
        self.refused += n
        self.refusals[kind] = self.refusals.get(kind, 0) + n
        self.recent_refused.add(time.monotonic(), kind, n, f"{kind}: {why}")

    def _refuse(self, kind: str, why: str) -> None:
        """A refused actuation: counted by kind, logged (at most once a second per kind, so
        a backlog of stale ones cannot hide another kind), the safe frame sent."""
        self._count_refusal(kind, why)
        now = time.monotonic()
        if now - self._refusal_logged.get(kind, -1e9) >= 1.0:
            self._refusal_logged[kind] = now
            self.get_logger().error(f"refused actuation ({kind}: {why}): sending the safe frame")
        self._send_safe()

    def _supersede(self, older) -> None:
        """Actuations queued behind a newer one: never driven, no frame; counted
        ``superseded`` (``malformed_payload`` when not even an Actuation)."""
        bad = 0
        for data in older:
            try:
                parse_actuation(data)
            except ActuationFormatError as exc:
                bad += 1
                self._count_refusal("malformed_payload", f"{exc} (queued)")
        if len(older) > bad:
            n = len(older) - bad
            self._count_refusal("superseded", f"{n} queued behind a newer one", n)
        self.superseded += len(older) - bad

    def _on_actuation(self, data: bytes) -> None:
        """One actuation (its raw CDR bytes; only the newest queued one is judged) -> exactly
        one command frame (the safe frame if refused, faulted or e-stopped)."""
        if not self.active:
            return
        queued = self._take_queued()
        if queued:
            self._supersede([data] + queued[:-1])
            data = queued[-1]
            self.get_logger().warning(
                f"{len(queued)} actuations were queued behind this one: only the newest is judged",
                throttle_duration_sec=1.0,
            )
        try:
            act = parse_actuation(data)
        except ActuationFormatError as exc:
            self._refuse("malformed_payload", str(exc))
            return
        if self.fault is not None or self.estop:
            self.refused += 1
            self.refusals["safe_state"] = (
                self.refusals.get("safe_state", 0) + 1
            )  # (not a warning: the fault is)
            self._send_safe()
            return
        verdict = self.admission.judge(act.stamp_ns, self.get_clock().now().nanoseconds, time.monotonic())
        if not verdict.admit:
            self._refuse(verdict.kind, verdict.reason)
            return
        if act.enable and not self.cap_in_force:
            self._refuse(
                "cap_pending", f"the board does not report duty cap {self.cfg.duty_cap} in force yet"
            )
            return
        if verdict.restart and self.admission.restarts > 1:
            self.get_logger().info(f"actuation stream restarted (age {verdict.age:.3f} s)")
        try:
            enable = act.enable
            duty = check_duty(act.duty if enable else [0] * N_JOINTS)
            pumps = (int(act.rear_pump), int(act.front_pump))
            check_actuation(duty, pumps)
            duty, n_clipped = cap_duty(duty, self.cfg.duty_cap)
            seq = self._next_seq()
            frame = encode_command([d * f for d, f in zip(duty, self.flip)], pumps, seq, enable=enable)
        except ProtocolError as exc:
            self._refuse("contract", str(exc))
            return
        self.clipped += n_clipped
        self.duty = duty
        self.pumps = pumps
        self.last_command = time.monotonic()
        self.safe = not enable
        self.sent_stamps[seq] = Time(sec=act.sec, nanosec=act.nanosec)
        self.sent_stamps.pop((seq - 128) & 0xFF, None)
        self._write(frame, seq)

    def _poll(self) -> None:
        now = time.monotonic()
        if self.port is None:
            if self.active and now >= self.next_reopen:
                self._reopen(now)
            return
        try:
            data = self.port.read(4096)
        except (serial.SerialException, OSError) as exc:
            if self.active:
                self._link_fault(f"serial read failed: {exc}", io_error=True)
            return
        now = time.monotonic()
        for frame in self.decoder.feed(data or b""):
            if isinstance(frame, Telemetry):
                self.last_telemetry = now
                self._on_telemetry(frame, now)
            elif isinstance(frame, Boot):
                self._on_boot(frame)
        if self._count_malformed(now):
            self._diagnostics()
        if not self.active or self.port is None:
            return
        if not self.cap_in_force and now - self.last_cap_sent >= self.cfg.keepalive_period:
            self._send_cap(reset=False)  # until the telemetry reports it in force
        if self.port is None:
            return
        if now - self.last_telemetry > self.cfg.telemetry_timeout and self.fault is None:
            self._link_fault(f"no telemetry from the board for {self.cfg.telemetry_timeout} s")
        elif not self.safe and now - self.last_command > self.cfg.command_timeout:
            self.get_logger().warning(f"no actuation for {self.cfg.command_timeout} s: safe frame")
            self._send_safe()
        elif self.safe and now - self.last_sent >= self.cfg.keepalive_period:
            # idle (or faulted, or e-stopped): the safe frame as a keep-alive / re-arm, so the
            # board's watchdog trips only when the bridge or the link is gone
            self._send_safe()

    def _on_boot(self, boot: Boot) -> None:
        """The board's boot frame (at its power-on and on every re-arm): log why it last
        reset; a watchdog, fault, brown-out or clock fault is a warning."""
        # two call sites: rclpy refuses one log call site whose severity changes between calls
        # ("Logger severity cannot be changed between calls": the bridge exited 1 at the first
        # alarming boot after an ordinary one, e.g. a watchdog reset mid-walk)
        if boot.alarming:
            self.get_logger().warning(f"board {boot.describe()}")
        else:
            self.get_logger().info(f"board {boot.describe()}")
        self.board_boot = boot
        self._send_cap()  # a reset board runs on its compiled cap again

    def _reopen(self, now: float) -> None:
        if self._open():
            self.get_logger().info(f"re-opened {self.port_name}: re-arming, waiting for healthy telemetry")
            self.backoff.reset()
            self.last_telemetry = now
            self._send_safe()
            self._send_cap()
        else:
            delay = self.backoff.next()
            self.next_reopen = now + delay
            self.get_logger().warning(f"{self.error}: next try in {delay:.1f} s", throttle_duration_sec=5.0)

    def _on_telemetry(self, t: Telemetry, now: float) -> None:
        self._publish_board_state(t)
        if self.cfg.duty_cap < DUTY_MAX:
            in_force = cap_in_force(t, self.cfg.duty_cap)
            if in_force and not self.cap_in_force:
                self.get_logger().info(f"the board reports duty cap {t.duty_cap} in force")
            elif not in_force and self.cap_in_force:
                self.get_logger().warning(
                    f"the board reports duty cap {t.duty_cap}: sending {self.cfg.duty_cap} again"
                )
                self.last_cap_sent = -1e9
            self.cap_in_force = in_force
        if self.reset_seq is not None and (t.seq - self.reset_seq) % 256 < 128:
            self.reset_seq = None  # the board has seen the reset frame
        if t.estop and not self.estop and self.reset_seq is None:
            self._latch_estop("the board reports its e-stop (input or latch)")
        self.board_estop = bool(t.estop)
        if not self.active:
            return
        why = self.health.report(t, now)
        if self.fault is None:
            if why is not None:
                self._link_fault(why)
        elif self.health.healthy():
            self.get_logger().info(
                f"link recovered after '{self.fault}': forwarding actuations again (none is replayed)"
            )
            self.fault = None
            self.error = ""
            self.recoveries += 1
            self._diagnostics()

    def _publish_board_state(self, t: Telemetry) -> None:
        msg = BoardState()
        msg.header.stamp = self.wall.now().to_msg()  # receipt on the PC's clock (hil too)
        stamp = self.sent_stamps.get(t.seq)
        if stamp is not None:
            msg.applied_stamp = stamp
        msg.last_seq = t.seq & 0xFF
        msg.duty = [int(d * f) for d, f in zip(t.duty, self.flip)]
        msg.rear_pump, msg.front_pump = bool(t.pumps[0]), bool(t.pumps[1])
        msg.rear_vacuum_kpa, msg.front_vacuum_kpa = float(t.vacuum_kpa[0]), float(t.vacuum_kpa[1])
        msg.rear_sealed, msg.front_sealed = bool(t.sealed[0]), bool(t.sealed[1])
        msg.watchdog, msg.estop = bool(t.watchdog), bool(t.estop)
        msg.fault = bool(t.fault) or self.fault is not None
        msg.frame_errors, msg.rejected_frames = int(t.errors), int(t.rejected)
        msg.duty_cap = int(t.duty_cap)
        msg.vacuum_saturated = bool(t.saturated)
        msg.reset_cause = int(self.board_boot.cause) if self.board_boot is not None else 0
        self.state_pub.publish(msg)

    def _close(self) -> None:
        if self.port is not None:
            try:
                self.port.close()
            except Exception:
                pass
            self.port = None

    # ----------------------------------------------------------- e-stop
    def _latch_estop(self, why: str) -> None:
        if not self.estop:
            self.get_logger().error(
                f"E-STOP latched: {why}; only the safe frame goes out until ~/estop_reset"
            )
        self.estop = True
        self.estop_reason = why
        self._send_safe()
        self._diagnostics()

    def _on_estop_topic(self, msg) -> None:
        if msg.data:
            self._latch_estop("estop topic")

    def _srv_estop(self, _req, resp):
        self._latch_estop("~/estop service")
        resp.success, resp.message = True, "e-stop latched: only the safe frame goes out until ~/estop_reset"
        return resp

    def _srv_estop_reset(self, _req, resp):
        if not self.estop:
            resp.success, resp.message = True, "e-stop was not latched"
            return resp
        self.estop = False
        seq = self._next_seq()
        self.reset_seq = seq
        self._write(encode_command([0] * N_JOINTS, (1, 1), seq, enable=False, estop_reset=True), seq)
        self.safe = True
        self.get_logger().info("e-stop reset by ~/estop_reset: actuations are forwarded again")
        resp.success, resp.message = (
            True,
            (
                "e-stop reset (the board's latch clears with it; if the board "
                "still reports its e-stop input it latches again)"
            ),
        )
        self._diagnostics()
        return resp

    # ----------------------------------------------------------- diagnostics
    def malformed_counts(self) -> Dict[str, int]:
        """Malformed telemetry since the port was opened, by kind (``crc``: CRC failures that
        are not a frame of the wrong length)."""
        d = self.decoder
        m = dict(d.malformed)
        return {"crc": d.crc_errors - m.get("wrong_length", 0), **m}

    def _count_malformed(self, now: Optional[float] = None) -> bool:
        """Move the decoder's new malformed counts into the report window; True if any. The
        first of a kind is logged as a warning, later ones throttled."""
        now = time.monotonic() if now is None else now
        new = False
        for kind, n in self.malformed_counts().items():
            d = n - self._malformed_seen.get(kind, 0)
            if d > 0:
                self.recent_malformed.add(now, kind, d)
                self.malformed_total[kind] = self.malformed_total.get(kind, 0) + d
                self.get_logger().warning(
                    f"malformed telemetry from the board: {kind} (+{d}, {self.malformed_total[kind]} in all)",
                    throttle_duration_sec=1.0,
                )
                new = True
            self._malformed_seen[kind] = n
        return new

    def view(self, now: Optional[float] = None) -> BridgeView:
        """The node's state as ``bridge_status`` reads it."""
        now = time.monotonic() if now is None else now
        p = self.cfg
        return BridgeView(
            port=self.port_name,
            active=self.active,
            port_open=self.port is not None,
            error=self.error,
            fault=self.fault,
            estop_reason=self.estop_reason if self.estop else None,
            retry_in=(self.next_reopen - now) if self.port is None else None,
            good_reports=self.health.good,
            healthy_reports=p.healthy_reports,
            malformed=self.recent_malformed.counts(now),
            refused=self.recent_refused.counts(now),
            last_refusal=self.recent_refused.last,
            window=p.report_window,
            malformed_error_rate=p.malformed_error_rate,
        )

    def _diagnostics(self) -> None:
        level, msg = bridge_status(self.view())
        self.diag_pub.publish(
            wros.diagnostic_array(
                self,
                level,
                msg,
                {
                    "port": self.port_name,
                    "frames_sent": self.frames_sent,
                    "crc_errors": self.decoder.crc_errors,
                    **{f"malformed_{k}": n for k, n in sorted(self.malformed_total.items())},
                    "refused": self.refused,
                    **{f"refused_{k}": n for k, n in sorted(self.refusals.items())},
                    "clipped": self.clipped,
                    "stream_restarts": self.admission.restarts,
                    "faults": self.faults,
                    "recoveries": self.recoveries,
                    "estop": self.estop,
                    "safe": self.safe,
                },
                hw_id=self.port_name,
            )
        )


def _run(node: Bridge, executor) -> int:
    if node.fatal:
        node.get_logger().fatal(f"{node.fatal}: exiting with code {EXIT_PORT} (the graph stops)")
        return EXIT_PORT
    executor.spin()
    return 0


def main(args=None):
    raise SystemExit(
        wros.spin_node(
            Bridge, args=args, run=_run, node_help=wros.NodeHelp("wbrd_bridge", __doc__, BridgeParams)
        )
    )


if __name__ == "__main__":
    main()
