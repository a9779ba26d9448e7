"""wbrd_bridge: the RS-232 bridge to the TIVA TM4C1294 board (paper section 6.2,
Algorithm 2 steps 6-19), as a lifecycle node (hardware is touched).

Consumes exactly what the twin consumes — ``actuation`` (wbrd_interfaces/Actuation: duties,
pumps, enable) — and sends exactly one command frame per actuation (``wbrd_bridge.protocol``);
publishes ``board/state`` (wbrd_interfaces/BoardState) from each telemetry frame, with the
stamp of the actuation whose frame the board reports applied.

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

**Refused actuations** (|duty| > 255, both pumps off while a duty is non-zero): an error,
and the safe frame instead. If no actuation arrives for ``command_timeout`` the bridge
sends the safe frame and repeats it every ``keepalive_period`` while idle, so the board's
own watchdog trips only when the bridge or the link is gone.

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
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.lifecycle import LifecycleNode, State, TransitionCallbackReturn
from std_srvs.srv import Trigger

from wbrd_common import ros as wros
from wbrd_common.contract import N_JOINTS
from wbrd_interfaces.msg import BoardState

from .link_health import Backoff, HealthConfig, LinkHealth
from .params import BridgeParams
from .protocol import Boot, FrameDecoder, ProtocolError, Telemetry, check_duty, encode_command, stop_frame

EXIT_PORT = 1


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
        self.decoder = FrameDecoder()
        self.state_pub = wros.create_pub(self, "board/state")
        self.diag_pub = wros.create_pub(self, "/diagnostics")
        wros.create_sub(self, "actuation", self._on_actuation)
        wros.create_sub(self, "estop", self._on_estop_topic)
        self.create_service(Trigger, "~/estop", self._srv_estop)
        self.create_service(Trigger, "~/estop_reset", self._srv_estop_reset)
        self.create_timer(0.005, self._poll)
        self.create_timer(1.0, self._diagnostics)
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
        self.decoder = FrameDecoder()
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

    def _on_actuation(self, msg) -> None:
        """One actuation -> exactly one command frame (the safe frame if refused, faulted or
        e-stopped)."""
        if not self.active:
            return
        if self.fault is not None or self.estop:
            self.refused += 1
            self._send_safe()
            return
        try:
            duty, pumps, enable = wros.actuation_values(msg)
            duty = check_duty(duty)
            check_actuation(duty, pumps)
            seq = self._next_seq()
            frame = encode_command([d * f for d, f in zip(duty, self.flip)], pumps, seq, enable=enable)
        except (ProtocolError, wros.ContractError) as exc:
            self.refused += 1
            self.get_logger().error(f"refused actuation ({exc}): sending the safe frame")
            self._send_safe()
            return
        self.duty = duty
        self.pumps = pumps
        self.last_command = time.monotonic()
        self.safe = not enable
        self.sent_stamps[seq] = msg.header.stamp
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
        if not self.active or self.port is None:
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
        log = self.get_logger()
        (log.warning if boot.alarming else log.info)(f"board {boot.describe()}")
        self.board_boot = boot

    def _reopen(self, now: float) -> None:
        if self._open():
            self.get_logger().info(f"re-opened {self.port_name}: re-arming, waiting for healthy telemetry")
            self.backoff.reset()
            self.last_telemetry = now
            self._send_safe()
        else:
            delay = self.backoff.next()
            self.next_reopen = now + delay
            self.get_logger().warning(f"{self.error}: next try in {delay:.1f} s", throttle_duration_sec=5.0)

    def _on_telemetry(self, t: Telemetry, now: float) -> None:
        self._publish_board_state(t)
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
        msg.header.stamp = self.get_clock().now().to_msg()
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
    def _diagnostics(self) -> None:
        if self.fault or self.estop or (self.error and not self.active):
            level = DiagnosticStatus.ERROR
        else:
            level = DiagnosticStatus.OK
        if self.estop:
            msg = f"e-stop latched: {self.estop_reason}"
        else:
            msg = self.fault or self.error or ("active" if self.active else "inactive")
        self.diag_pub.publish(
            wros.diagnostic_array(
                self,
                level,
                msg,
                {
                    "port": self.port_name,
                    "frames_sent": self.frames_sent,
                    "crc_errors": self.decoder.crc_errors,
                    "refused": self.refused,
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
