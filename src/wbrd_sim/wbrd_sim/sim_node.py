"""wbrd_sim: the twin's lock-step node (thin: parameters, messages, the tick loop).

Per control tick k (period ``rates.control_period``, t_k = k * period, sim time):

1. publish ``/clock`` = t_k (tick granularity only), the measurement stamped t_k
   (``camera/image_raw`` rgb8 when ``measurement: image``, else noisy ground truth on
   ``joint_states``), ``sim/joint_states``, ``sim/advance`` and ``contact``;
2. wait (``spin_once``, wall-clock limit ``command_timeout``; ``start_timeout`` for the
   first tick when a controller is awaited) for the ``actuation`` stamped
   t_k (wbrd_interfaces/Actuation: duties and pumps together, so a pump switch and the
   duties that go with it apply at the same tick);
3. apply its pumps at t_k and its duties ``latency`` s (sim time) later, then publish
   ``board/state`` (what the twin, standing in for the board, applied; each cup's vacuum,
   kPa, and ``sealed`` from the plant's vacuum model, with the board's hysteresis). An actuation that does not come in
   time is a missed tick: duty 0, pumps unchanged; one that breaks the contract: duty 0,
   both pumps holding (the safe state); both counted in /diagnostics;
4. advance the plant one period (50 physics steps at 1 kHz), paced to the wall clock
   when ``real_time_factor`` > 0 (0 = as fast as the lock-step allows).

**HIL** (``hil.link`` set, graph mode ``hil``): the twin stands behind the serial link as
the robot and its board (``wbrd_sim.twin_board``): it serves the board protocol on a pty
at ``hil.link``, does not subscribe ``actuation`` nor publish ``board/state`` (the bridge
publishes it from the board's telemetry), and in step 2 waits for the first enabled
command frame the board accepts after measurement k was published; step 3 applies what
the board drives (duties and pumps after its watchdog / e-stop rules) and hands the
board the plant's cup vacuum as its sensor reading. With ``hil.board`` set (``qemu``,
``tm4c-emu``, a serial device) the board is the firmware and the twin a transparent tap on
the link (``wbrd_sim.board_tap``): the same wait, on the board's own telemetry.

Single thread: every callback runs inside ``spin_once`` between the loop's steps, so the
node cannot deadlock; a silent controller costs ``command_timeout`` per tick, never a hang.
Services (std_srvs/Trigger): ``~/reset`` (flat, both pumps holding, t = 0) and
``~/load_scenario`` (reads the ``scenario`` parameter: a path or a name in config/scenarios/,
merges it over the node's parameters, rebuilds the plant, resets). ``max_ticks`` > 0 makes
the node exit after that many ticks (benchmarks, tests).
"""

from __future__ import annotations

import time
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_common import ros as wros
from wbrd_interfaces.msg import BoardState

from .board_tap import BoardTap, FirmwareBoard
from .measure import camera_noise_rad, joint_noise_rad, render_frame
from .params import SimParams, merge, resolve_scenario
from .plant import Plant
from .renderer import Renderer
from .twin_board import TwinBoard

NODE = "wbrd_sim"


def _ns(t: float) -> int:
    return int(round(t * 1e9))


class SimNode(Node):
    def __init__(self):
        super().__init__(NODE)
        typed, _ = wros.declare_typed(self, SimParams)
        self.base_params: Dict[str, Any] = wros.declared_nested(self)
        self.max_ticks = typed.max_ticks
        self.measurement = typed.measurement
        self.link = typed.hil.link
        io = contract.NODE_IO[NODE]
        skip = {"joint_states" if self.measurement == "image" else "camera/image_raw"}
        if self.link:
            skip.add("board/state")  # HIL: the bridge publishes it from the board's telemetry
        self.pubs = {t: wros.create_pub(self, t) for t in io["pub"] if t not in skip}
        if not self.link:
            wros.create_sub(self, "actuation", self._on_actuation)
        self.create_service(Trigger, "~/reset", self._srv_reset)
        self.create_service(Trigger, "~/load_scenario", self._srv_load_scenario)
        self.missed = self.stale = self.bad = self.resent = 0
        self._meas: Tuple[str, Any] = ("", None)
        self._expected_ns = 0
        self._answer: Optional[Tuple[np.ndarray, Tuple[int, int]]] = None
        self._answer_stamp = None
        self.applied = 0
        self._restart = False
        self.scenario = typed.scenario
        params = self.base_params
        if self.scenario:
            params = merge(params, cfg.load_param_file(resolve_scenario(self.scenario), NODE))
        self._configure(params)
        self.board: Optional[Union[TwinBoard, BoardTap]] = None
        if self.link and typed.hil.board:  # the firmware is the board, the twin taps the link
            self.board = BoardTap(self.link, FirmwareBoard(typed.hil.board, typed.hil.firmware))
            self.get_logger().info(
                f"HIL: board {self.board.board.describe()} ({self.board.infos[0].describe()}), "
                f"tapped at {self.link}"
            )
        elif self.link:
            self.board = TwinBoard(
                self.link,
                typed.hil.watchdog,
                typed.hil.telemetry_rate,
                self.plant.seal_on,
                self.plant.seal_off,
                self.plant.vacuum,
            )
            self.get_logger().info(
                f"HIL: the twin's board serves the protocol on {self.board.path} (link {self.link})"
            )
        self.get_logger().info(
            f"wbrd_sim up: measurement={self.measurement}, rtf={self.rtf}, "
            f"timeout={self.timeout}s, latency={self.latency}s, scenario={self.scenario or '-'}, "
            f"actuation from {'serial frames (HIL)' if self.link else 'the actuation topic'}"
        )

    # ---------------------------------------------------------------- configuration
    def _configure(self, params: Dict[str, Any]) -> None:
        plant = Plant.from_params(params)
        old = getattr(self, "plant", None)
        self.plant, self.params = plant, params
        if old is not None:
            old.close()
        self.renderer = Renderer(plant.cfg.camera)
        c = plant.cfg
        self.rtf = c.real_time_factor
        self.timeout = c.command_timeout
        self.start_timeout = c.start_timeout
        self.latency = c.latency
        self.noise = joint_noise_rad(c)
        self.camera_noise = camera_noise_rad(c)
        self.diag_every = c.diagnostics_every
        self.wait_for_controller = c.wait_for_controller
        self.resend_after = c.resend_after
        self.rng = np.random.default_rng(plant.seed + 1)  # measurement noise stream
        self.period = plant.robot.control_period
        self.k = 0

    # ---------------------------------------------------------------- callbacks
    def _on_actuation(self, msg) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if stamp != self._expected_ns or self._answer is not None:
            self.stale += 1
            return
        try:
            duty, pumps, _ = wros.actuation_arrays(msg)
        except wros.ContractError as exc:
            self.bad += 1
            self.get_logger().error(f"bad actuation ({exc}): duty 0, both pumps holding this tick")
            duty, pumps = np.zeros(5), (1, 1)
        self._answer = (duty, pumps)
        self._answer_stamp = msg.header.stamp

    def _srv_reset(self, _req, resp):
        self.plant.reset()
        self.rng = np.random.default_rng(self.plant.seed + 1)
        self._restart = True
        resp.success, resp.message = True, "reset: flat, both pumps holding, t = 0"
        return resp

    def _srv_load_scenario(self, _req, resp):
        name = str(self.get_parameter("scenario").value or "")
        try:
            params = self.base_params
            if name:
                params = merge(params, cfg.load_param_file(resolve_scenario(name), NODE))
            self._configure(params)
        except (cfg.ConfigError, ValueError) as exc:
            resp.success, resp.message = False, f"scenario not loaded ({exc}); plant unchanged"
            return resp
        self.scenario = name
        self._restart = True
        resp.success, resp.message = True, f"scenario {name or '(none)'} loaded, plant reset"
        return resp

    # ---------------------------------------------------------------- publishing
    def _publish_measurement(self, t: float) -> None:
        stamp = wros.sec_to_stamp(t)
        self.pubs["/clock"].publish(Clock(clock=stamp))
        q, qd, tau = self.plant.joint_state()
        if self.measurement == "image":
            img = render_frame(self.plant, self.renderer, self.rng, self.camera_noise)
            self._meas = ("camera/image_raw", wros.rgb_to_image(img, stamp=stamp, frame_id="wbrd_camera"))
        else:
            meas = q + (self.rng.normal(0.0, self.noise, 5) if self.noise > 0 else 0.0)
            self._meas = ("joint_states", wros.joint_state(stamp, position=meas))
        self.pubs[self._meas[0]].publish(self._meas[1])
        self.pubs["sim/joint_states"].publish(wros.joint_state(stamp, q, qd, tau))
        self.pubs["sim/advance"].publish(Float64(data=float(self.plant.advance())))
        c = self.plant.contact()
        self.pubs["sim/contact"].publish(wros.contact_msg(stamp, c[0:2], c[2:4], self.plant.holding()))

    def _publish_board_state(self, t: float, duty: np.ndarray) -> None:
        """What the twin (standing in for the board) applies now: board/state."""
        msg = BoardState()
        msg.header.stamp = wros.sec_to_stamp(t)
        if self._answer_stamp is not None:
            msg.applied_stamp = self._answer_stamp
        msg.last_seq = self.applied & 0xFF
        msg.duty = [int(v) for v in np.rint(duty)]
        msg.rear_pump, msg.front_pump = (bool(p) for p in self.plant.pump_cmd)
        msg.rear_vacuum_kpa, msg.front_vacuum_kpa = (float(v) for v in self.plant.vacuum)
        msg.rear_sealed, msg.front_sealed = self.plant.sealed()
        msg.duty_cap = contract.DUTY_MAX  # the twin as the board: full scale (the controller caps)
        self.pubs["board/state"].publish(msg)

    def _publish_diagnostics(self, t: float, level=DiagnosticStatus.OK, message="ok") -> None:
        h = self.plant.holding()
        arr = wros.diagnostic_array(
            self,
            level,
            message,
            {
                "tick": self.k,
                "sim_time": f"{t:.3f}",
                "missed_ticks": self.missed,
                "stale_commands": self.stale,
                "bad_commands": self.bad,
                "resent_measurements": self.resent,
                "seal_losses": self.plant.seal_losses,
                "rear_holding": int(h[0]),
                "front_holding": int(h[1]),
                "advance_m": f"{self.plant.advance():.4f}",
                "scenario": self.scenario or "-",
                "measurement": self.measurement,
                **(self.board.status() if self.board is not None else {}),
            },
        )
        arr.header.stamp = wros.sec_to_stamp(t)
        self.pubs["/diagnostics"].publish(arr)

    # ---------------------------------------------------------------- the loop
    def _recorder_ready(self, meas: str) -> bool:
        """A recorder in the graph must have matched before the first tick (nothing of the
        run's start may be missing from the bag): its reader on our measurement topic is
        matched, and it subscribes the actuation topic (whose writer keeps the last samples
        for it)."""
        if "wbrd_recorder" not in self.get_node_names():
            return True
        act = self.get_subscriptions_info_by_topic(self.resolve_topic_name("actuation"))
        return self.pubs[meas].get_subscription_count() >= 2 and any(
            i.node_name == "wbrd_recorder" for i in act
        )

    def _controller_ready(self) -> bool:
        meas = "camera/image_raw" if self.measurement == "image" else "joint_states"
        if not self._recorder_ready(meas):
            return False
        if self.board is not None:
            # HIL: a frame came in over the link (the bridge activated, or the bring-up tool) and
            # the graph is up (someone listens to joint_states: graph discovery, no data reaches
            # the plant). With the bridge in the graph, also a controller's actuation publisher
            # and the bridge's subscription to it: else, on a loaded box, the first answers
            # reach the recorder but not yet the bridge, and the board applies nothing for a while.
            if not (
                self.board.mark() > 0
                and self.pubs[meas].get_subscription_count() > 0
                and self.count_subscribers(self.resolve_topic_name("joint_states")) > 0
            ):
                return False
            if "wbrd_bridge" not in self.get_node_names():
                return True
            act = self.resolve_topic_name("actuation")
            return self.count_publishers(act) > 0 and any(
                i.node_name == "wbrd_bridge" for i in self.get_subscriptions_info_by_topic(act)
            )
        return (
            self.count_publishers(self.resolve_topic_name("actuation")) > 0
            and self.pubs[meas].get_subscription_count() > 0
        )

    def _tick_timeout(self) -> float:
        """``command_timeout``; the first tick after a start or reset waits ``start_timeout``
        when a controller is awaited: the twin sees the controller in the graph before every
        other participant (the bridge, the recorder) has matched its writer, and a run whose
        first answers are lost starts wrong (a HIL board applying nothing for seconds)."""
        if self.k == 0 and self.wait_for_controller:
            return max(self.start_timeout, self.timeout)
        return self.timeout

    def _wait_topic(self, executor) -> None:
        """Sim mode: spin until the actuation stamped t_k came (or the timeout). Every
        ``resend_after`` s without it, the same measurement (same stamp, same pixels) goes out
        again: a sample lost while DDS was still matching endpoints (the graph's first tick) is
        asked for again, and the controller answers a repeated stamp with the same actuation."""
        now = time.monotonic()
        deadline, resend = now + self._tick_timeout(), now + self.resend_after
        while rclpy.ok() and self._answer is None and not self._restart:
            now = time.monotonic()
            if now >= deadline:
                break
            if now >= resend:
                self.pubs[self._meas[0]].publish(self._meas[1])
                self.resent += 1
                resend = now + self.resend_after
            executor.spin_once(timeout_sec=max(min(deadline, resend) - now, 0.001))

    def _wait_serial(self, executor, mark: int) -> None:
        """HIL: the first enabled frame the board accepted after ``mark`` (twin_board)."""
        resend = [time.monotonic() + self.resend_after]

        def idle():  # as in sim mode: the same measurement again if its answer is late
            executor.spin_once(timeout_sec=0)
            if time.monotonic() >= resend[0]:
                self.pubs[self._meas[0]].publish(self._meas[1])
                self.resent += 1
                resend[0] = time.monotonic() + self.resend_after

        assert self.board is not None
        frame = self.board.wait_answer(mark, self._tick_timeout(), idle=idle)
        if frame is not None and not self._restart:
            self._answer = (np.asarray(frame.duty, float), tuple(frame.pumps))
            self.applied += 1

    def run(self, executor) -> None:
        max_ticks = self.max_ticks
        if self.wait_for_controller:
            self.get_logger().info("waiting for a controller (actuation publisher, measurement subscriber)")
            while rclpy.ok() and not self._controller_ready():
                executor.spin_once(timeout_sec=0.05)
        wall0, sim0 = time.monotonic(), 0.0
        done = 0
        while rclpy.ok():
            if self._restart:
                self._restart = False
                self.k = 0
                wall0, sim0 = time.monotonic(), 0.0
            t = self.k * self.period
            self._expected_ns = _ns(t)
            self._answer = None
            mark = self.board.mark() if self.board is not None else 0
            self._publish_measurement(t)
            if self.board is not None:
                self._wait_serial(executor, mark)
            else:
                self._wait_topic(executor)
            if self._restart:
                continue
            waited = self._tick_timeout()
            if self._answer is None:
                self.missed += 1
                duty = np.zeros(5)
                if self.board is not None:  # HIL: what the board drives now (its watchdog's safe state)
                    duty, pumps = self.board.outputs()
                    duty = np.asarray(duty, float)
                    self.plant.set_pumps(pumps)
                if self.missed == 1 or self.missed % 20 == 0:
                    self.get_logger().warn(
                        f"missed tick {self.k} (t = {t:.2f} s): no command stamped t_k within "
                        f"{waited} s, duty 0 ({self.missed} missed so far)"
                    )
            else:
                duty, pumps = self._answer
                self.plant.set_pumps(pumps)
                if self.board is None:
                    self.applied += 1
            self._expected_ns = -1
            self.plant.command(duty, at=t + self.latency)
            if self.board is None:
                self._publish_board_state(t, duty)
            self.plant.step(self.plant.steps_per_tick)
            if self.board is not None:
                self.board.set_vacuum(self.plant.vacuum)
            self.k += 1
            done += 1
            t_next = self.k * self.period
            if self._answer is None:
                self._publish_diagnostics(
                    t_next,
                    DiagnosticStatus.WARN,
                    f"missed tick {self.k - 1}: no command stamped t_k in {waited}s, duty 0",
                )
            elif self.k % self.diag_every == 0:
                self._publish_diagnostics(t_next)
            if self.rtf > 0:
                while rclpy.ok():
                    left = wall0 + (t_next - sim0) / self.rtf - time.monotonic()
                    if left <= 0:
                        break
                    executor.spin_once(timeout_sec=left)
            if max_ticks and done >= max_ticks:
                self._publish_measurement(t_next)
                self._publish_diagnostics(t_next, message="max_ticks reached")
                linger = time.monotonic() + 0.5  # let reliable DDS deliver the last samples
                while rclpy.ok() and time.monotonic() < linger:
                    executor.spin_once(timeout_sec=0.05)
                break

    def close(self) -> None:
        if getattr(self, "board", None) is not None:
            self.board.close()  # type: ignore[union-attr]  # (checked by the caller)
        self.plant.close()


def main(args=None):
    raise SystemExit(
        wros.spin_node(
            SimNode,
            args=args,
            run=lambda node, ex: node.run(ex),
            node_help=wros.NodeHelp(NODE, __doc__, SimParams),
        )
    )


if __name__ == "__main__":
    main()
