"""wbrd_controller: the H-ADRC / PD / PID controller node (thin: the per-measurement policy is
``wbrd_control.loop.ControllerLoop``, the step ``controller.WbrdController``).

Frame-driven (paper Algorithm 2 returns to Algorithm 1): every new ``joint_states`` message
produces exactly ONE ``actuation`` (wbrd_interfaces/Actuation: duties and both pumps, one
serial frame) stamped with that measurement's stamp, plus ``reference``, ``estimate`` and (on
change) ``mode``. The reference time base is the
measurement stamp (so it follows /clock under use_sim_time). A timer on the STEADY clock
only watches for stale or missing measurements (a dead twin freezes sim time) and then
publishes the safe stop (duty 0, both pumps holding) itself.

The free cup's switching guard and the anchor supervision use the board's vacuum sensing
(``board/state``: the bridge's telemetry on the robot, the twin's vacuum model in sim): the
free cup must report sealed before a switch; a held cup losing its seal, or the board
reporting its watchdog, e-stop or a fault while a gait runs, is a safe stop at that
measurement. Ground-truth floor contact (``sim/contact``) is a twin-only diagnostic the
controller does not use.

Services (std_srvs/Trigger, private): ~/arm (checks the preconditions of
``wbrd_control.arming`` and names every one that fails), ~/start_gait (``cycles`` cycles;
refused until armed where ``require_arm`` is set, as in the hw and hil graphs), ~/stop (a
running gait ends in the supervisor's safe stop), ~/estop (latched), ~/reset. With
``require_arm`` and ``auto_start`` (the graph script's ``--start``) the node arms itself at the
first measurement where every precondition holds, then starts. Parameters: config/control.yaml (``wbrd_controller``), typed by
``wbrd_control.params.ControllerParams`` and declared with descriptors (a bad value exits 2
naming the key, the file and the allowed range); with
``auto_start`` the gait starts on the first valid measurement; with ``exit_when_done`` the
process exits 0 after the gait completes and 3 after a safe stop. Gains that fail the
certificate (Remark 4, Theorem 1) stop the node at start with exit code 2, naming the
failed condition. Every ``actuation`` goes through ``_publish_actuation``.

The switching guard's "free end on the floor" comes from the twin's ground truth
(``sim/contact``) where it is published; without it (hardware) the guard is ||Delta|| <= SW*
with the reference final.
"""

from __future__ import annotations

import time
from typing import Optional

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from wbrd_common import contract
from wbrd_common import ros as wros

from .controller import WbrdController
from .loop import EXIT_SAFE_STOP, ControllerLoop
from .modes import SupervisorState
from .params import ControllerParams


class ControllerNode(Node):
    def __init__(self):
        super().__init__("wbrd_controller")
        p, robot = wros.declare_typed(self, ControllerParams)
        self.executor_kind = p.executor
        self.params: ControllerParams = p
        self.core = WbrdController(p, robot, log_cb=self._on_transition)
        self.get_logger().info("gain certificate:\n" + self.core.certificate.text())
        self.loop = ControllerLoop(self.core)  # auto_start / exit_when_done from the parameters
        self.exit_code: Optional[int] = None
        io = contract.NODE_IO["wbrd_controller"]
        self.pubs = {t: wros.create_pub(self, t) for t in io["pub"]}
        self.subs = [
            wros.create_sub(self, "joint_states", self._on_joint_states),
            wros.create_sub(self, "board/state", self._on_board_state),
        ]
        self.sealed = None  # (rear, front) from board/state; None until the first report
        self.board_alarm = ""  # the board reports watchdog / e-stop / fault
        self.board_estop = False
        self._alarms_seen: set = set()  # board alarms reported since the last measurement
        self.board_state_steady: Optional[float] = None  # monotonic time of the last board/state
        self._arm_refusal = ""  # auto-arm: the last refusal logged
        self._last_actuation = None
        self.last_mode = None
        self.last_pumps = None
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p.watchdog_period, self._watchdog, clock=self.steady)
        self.create_timer(1.0, self._diagnostics, clock=self.steady)
        for name, cb in (
            ("arm", self._srv_arm),
            ("start_gait", self._srv_start),
            ("stop", self._srv_stop),
            ("estop", self._srv_estop),
            ("reset", self._srv_reset),
        ):
            self.create_service(Trigger, f"~/{name}", cb)
        self._publish_mode(force=True)
        # no actuation at start-up: a board holds both pumps with every PWM off until the first
        # measurement is answered (and under sim time "now" is 0, the twin's first tick)
        self.get_logger().info(
            f"wbrd_controller up: controller={p.controller} adaptive={p.adaptive} "
            f"disturbance_estimate={p.disturbance_estimate} barrier={p.barrier} "
            f"p={p.hadrc.p} cycles={p.cycles}"
        )

    # ------------------------------------------------------------------ callbacks
    def _on_transition(self, tr) -> None:
        self.get_logger().info(f"mode {tr.old} -> {tr.new} at t={tr.t:.3f}: {tr.reason}")

    def _on_board_state(self, msg) -> None:
        """The board's vacuum sensing and safety flags (wbrd_interfaces/BoardState)."""
        self.sealed = (bool(msg.rear_sealed), bool(msg.front_sealed))
        flags = [n for n, v in (("watchdog", msg.watchdog), ("e-stop", msg.estop), ("fault", msg.fault)) if v]
        self.board_alarm = ", ".join(flags)
        # an alarm between two measurements counts at the next one even if it is gone by then
        # (a board that reset re-arms within ~0.1 s: its watchdog flag lasted one report)
        self._alarms_seen.update(flags)
        self.board_estop = bool(msg.estop)
        self.board_state_steady = time.monotonic()

    def _on_joint_states(self, msg) -> None:
        """One measurement -> ``ControllerLoop.tick`` (the policy) -> publish its answer."""
        try:
            y = wros.joint_arrays(msg, "position")
        except wros.ContractError as exc:
            self.get_logger().error(f"bad joint_states: {exc}; treated as invalid")
            y = np.full(contract.N_JOINTS, np.nan)
        stamp = msg.header.stamp  # the actuation answers THIS stamp (contract)
        alarm = ", ".join(sorted(self._alarms_seen)) if self._alarms_seen else self.board_alarm
        self._alarms_seen = set()
        tick = self.loop.tick(
            wros.stamp_to_sec(stamp),
            y,
            self.sealed,
            alarm,
            steady=time.monotonic(),
            clock=lambda: wros.stamp_to_sec(self.get_clock().now().to_msg()),
        )
        if self.params.require_arm and self.loop.auto_start and not self.loop.started_once:
            self._auto_arm()  # after the tick: it has seen this measurement (the start: the next one)
        if tick.repeated:
            # the same measurement again (the twin re-sends one whose answer it did not get):
            # the same answer, no second step
            self.pubs["actuation"].publish(self._last_actuation)
            return
        if tick.error is not None:
            self.get_logger().error(f"controller step failed: {tick.error}; safe stop")
        self._publish_actuation(stamp, tick.duty, tick.pumps)  # first: the board waits for it
        self._publish_mode()
        if tick.events:
            self._diagnostics()  # a transition: /diagnostics says so now, not at the next second
        if tick.step is not None:
            x, xb, h = tick.step.reference
            self.pubs["reference"].publish(wros.joint_state(stamp, x, xb, h))
            xa, xhb, rho = tick.step.estimate
            self.pubs["estimate"].publish(wros.joint_state(stamp, xa, xhb, rho))
        self._log_exit()

    def _arm(self) -> Optional[str]:
        return self.loop.arm(
            time.monotonic(), self.board_state_steady, self.sealed, self.board_alarm, self.board_estop
        )

    def _auto_arm(self) -> None:
        """``--start`` with ``require_arm``: arm at the first measurement where every
        precondition holds (a refusal is logged when it changes)."""
        if self.core.sup.armed:
            return
        err = self._arm()
        if err and err != self._arm_refusal:
            self.get_logger().warning(f"auto start: not armed yet: {err}")
        self._arm_refusal = err or ""

    def _watchdog(self) -> None:
        if self.loop.check_stale(time.monotonic()):
            self.get_logger().error("stale measurement: safe stop (duty 0, both pumps holding)")
            self._publish_stop()
            self._publish_mode()
            self._diagnostics()
            self._log_exit()

    def _log_exit(self) -> None:
        """The loop's exit decision, once: logged, and ``exit_code`` set for ``_run``."""
        ex = self.loop.exit
        if ex is None or self.exit_code is not None:
            return
        self.exit_code = ex.code
        if ex.code == EXIT_SAFE_STOP:
            self.get_logger().error(f"safe stop ({ex.reason}): exiting with code {EXIT_SAFE_STOP}")
        else:
            self.get_logger().info(
                f"gait done: {self.loop.phases()} phases, {self.loop.count} measurements "
                f"({self.loop.invalid} invalid), exiting with code 0"
            )

    def _publish_mode(self, force: bool = False) -> None:
        mode = self.core.sup.state
        if force or mode is not self.last_mode:
            self.pubs["mode"].publish(String(data=mode.value))
            self.last_mode = mode

    def _publish_actuation(self, stamp, duty, pumps) -> None:
        """THE one place that publishes ``actuation`` (wbrd_interfaces/Actuation: signed duty,
        body numbering, both pumps; stamped with the measurement it answers): one per
        measurement, one serial frame.

        duty None: no measurement to answer, the supervisor's pumps only (service replies:
        stop, e-stop, reset): an actuation with every PWM off (enable false), stamped now."""
        enable = duty is not None
        if stamp is None:
            stamp = self.get_clock().now().to_msg()
        if duty is None:
            duty = np.zeros(contract.N_JOINTS)
        pumps = tuple(int(v) for v in pumps)
        msg = wros.actuation_msg(stamp, duty, pumps, enable=enable)
        self.pubs["actuation"].publish(msg)
        self.last_pumps = pumps
        if enable:
            self._last_actuation = msg

    def _publish_stop(self, stamp=None) -> None:
        """Safe stop: duty 0 on every joint (stamped with the measurement it answers, else
        now) and the supervisor's pumps (both holding)."""
        stamp = stamp if stamp is not None else self.get_clock().now().to_msg()
        self._publish_actuation(stamp, np.zeros(contract.N_JOINTS), self.core.sup.pumps)

    def _diagnostics(self) -> None:
        sup = self.core.sup
        level = DiagnosticStatus.ERROR if sup.state is SupervisorState.SAFE_STOP else DiagnosticStatus.OK
        last = sup.transitions[-1].reason if sup.transitions else ""
        self.pubs["/diagnostics"].publish(
            wros.diagnostic_array(
                self,
                level,
                f"mode {sup.state}",
                {
                    "mode": sup.state.value,
                    "measurements": self.loop.count,
                    "invalid": self.loop.invalid,
                    "repeated": self.loop.repeated,
                    "estop_latched": sup.estop_latched,
                    "armed": sup.armed,
                    "require_arm": self.params.require_arm,
                    "phases_left": sup.phases_left,
                    "last_transition": last,
                    "controller": self.params.controller,
                },
            )
        )

    # ------------------------------------------------------------------ services
    def _reply(self, response, err: Optional[str], ok_msg: str):
        response.success = err is None
        response.message = ok_msg if err is None else err
        self._publish_mode()
        self._diagnostics()
        pumps = tuple(int(v) for v in self.core.sup.pumps)
        if pumps != self.last_pumps:
            self._publish_actuation(None, None, pumps)
        return response

    def _srv_arm(self, _req, response):
        err = self._arm()
        if err:
            self.get_logger().warning(f"arm refused: {err}")
        return self._reply(response, err, "armed: start_gait starts the gait")

    def _srv_start(self, _req, response):
        return self._reply(
            response,
            self.core.start_gait(),
            f"gait of {self.params.cycles} cycles starts at the next measurement",
        )

    def _srv_stop(self, _req, response):
        active = self.core.sup.active
        err = self.core.stop()
        if err is None and active:
            self._publish_stop()
        return self._reply(
            response, err, "stopped: safe_stop (duty 0, both pumps holding)" if active else "idle: disarmed"
        )

    def _srv_estop(self, _req, response):
        self.core.estop()
        self._publish_stop()
        return self._reply(response, None, "e-stop: safe_stop latched until reset")

    def _srv_reset(self, _req, response):
        return self._reply(response, self.core.reset(), "reset: idle")


def _executor(node: ControllerNode):
    """The node's executor (parameter ``executor``). rclpy's EventsExecutor (experimental in
    Jazzy, C++) wakes on each DDS event instead of rebuilding a wait set per spin: the HIL
    path measurement -> board is ~1 ms shorter (benchmarks/hil_latency.py: 3.4-4.2 ms against
    4.7-5.8 ms, back to back). The bridge keeps the SingleThreadedExecutor: the
    EventsExecutor's ``spin()`` never ran the lifecycle bridge's callbacks, and a
    ``spin_once`` loop, which did, left the median unchanged (README, HIL)."""
    if node.executor_kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    from rclpy.executors import SingleThreadedExecutor

    return SingleThreadedExecutor()


EXIT_ACK_WAIT = 4.0  # s, longest wait for the readers' acknowledgements at exit


def _run(node: ControllerNode, executor) -> int:
    """Spin until the node asks to exit (gait done / safe stop with exit_when_done)."""
    while rclpy.ok() and node.exit_code is None:
        executor.spin_once(timeout_sec=0.1)
    if node.exit_code is None:
        return 0
    # let the last messages (mode, actuation) go out: keep answering (idle: every PWM off, pumps
    # holding) until every reliable reader (the bridge, the recorder) has acknowledged what was
    # published, so the last answer of a walk reached the bridge (a lost sample is re-sent, and
    # a sparse writer's last sample acknowledged, at the writer's next heartbeat: 0.1 s with
    # config/fastdds.xml, 3 s by Fast DDS's default); at least 0.3 s, at most EXIT_ACK_WAIT
    from rclpy.duration import Duration

    now = Duration(seconds=0)
    pubs = [node.pubs[n] for n in ("actuation", "mode") if n in node.pubs]
    t0 = time.monotonic()
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.05)
        waited = time.monotonic() - t0
        if waited >= 0.3 and all(p.wait_for_all_acked(now) for p in pubs):
            node.get_logger().info(f"every reader acknowledged the last messages ({waited:.2f} s)")
            break
        if waited >= EXIT_ACK_WAIT:
            node.get_logger().warning(
                f"exiting with messages not acknowledged by every reader after {EXIT_ACK_WAIT:g} s"
            )
            break
    return node.exit_code


def main(args=None) -> None:
    raise SystemExit(
        wros.spin_node(
            ControllerNode,
            args=args,
            run=_run,
            executor_factory=_executor,
            node_help=wros.NodeHelp("wbrd_controller", __doc__, ControllerParams),
        )
    )


if __name__ == "__main__":
    main()
