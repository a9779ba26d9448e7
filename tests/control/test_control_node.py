"""wbrd_controller as a process over real DDS (UDPv4 on loopback, one domain per test).

Asserts: one actuation per measurement, stamped with that measurement's stamp (duties and
pumps in one message); the latched mode topic; safe_stop (mode, pumps both holding, zero
duty) on a stale measurement on the steady clock and exit code 3 with exit_when_done; the
node refuses failing gains (exit 2) and names the failed certificate condition.
"""

from __future__ import annotations

import subprocess

import numpy as np

from graph_util import NS, NodeProcess, RosHarness, executable, next_domain, ros_env, wait_for

EXE = ("wbrd_control", "wbrd_controller")


def _args(*params):
    out = ["--ros-args", "-r", f"__ns:={NS}"]
    for p in params:
        out += ["-p", p]
    return out


def _harness(domain):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from wbrd_interfaces.msg import Actuation

    h = RosHarness(domain)
    # "command": the actuations that answer a measurement (enable); "pumps": every actuation's
    # pumps, the pumps-only ones (start-up, services: enable false, PWM off) included
    got = {"command": [], "mode": [], "pumps": [], "all": []}

    def on_actuation(m):
        got["all"].append(m)
        got["pumps"].append([int(m.rear_pump), int(m.front_pump)])
        if m.enable:
            got["command"].append(m)

    h.pub = h.node.create_publisher(
        JointState, "joint_states", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    )
    h.node.create_subscription(
        Actuation, "actuation", on_actuation, QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    )
    h.node.create_subscription(
        String,
        "mode",
        lambda m: got["mode"].append(m.data),
        QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        ),
    )
    return h, got


def _measurement(t, q):
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState

    m = JointState()
    sec = int(t)
    m.header.stamp = Time(sec=sec, nanosec=int(round((t - sec) * 1e9)))
    m.name = [f"joint_{i}" for i in range(1, 6)]
    m.position = [float(x) for x in q]
    return m


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_one_command_per_measurement_same_stamp(tmp_path):
    domain = next_domain()
    h, got = _harness(domain)
    proc = NodeProcess(
        *EXE, _args("auto_start:=true", "stale_limit:=5.0"), domain, tmp_path, env=ros_env(domain)
    )
    try:
        wait_for(lambda: h.pub.get_subscription_count() > 0, 30.0, h.spin, "controller subscription")
        wait_for(lambda: "idle" in got["mode"] or "b" in got["mode"], 10.0, h.spin, "latched mode")
        n = 25
        for k in range(n):
            t = 100.0 + 0.05 * k
            before = len(got["command"])
            h.pub.publish(_measurement(t, np.zeros(5) + 1e-3 * k))
            wait_for(lambda: len(got["command"]) > before, 5.0, h.spin, f"command {k}")
            assert abs(_stamp(got["command"][-1]) - t) < 1e-6
        # nothing extra arrives: exactly one actuation per measurement. The condition: one more
        # measurement's answer comes next (an extra actuation would have arrived before it)
        h.pub.publish(_measurement(100.0 + 0.05 * n, np.zeros(5) + 1e-3 * n))
        wait_for(lambda: len(got["command"]) > n, 5.0, h.spin, "the marker measurement's command")
        assert len(got["command"]) == n + 1
        stamps = [_stamp(c) for c in got["command"]]
        np.testing.assert_allclose(stamps, 100.0 + 0.05 * np.arange(n + 1), atol=1e-6)
        assert all(not m.enable for m in got["all"] if m not in got["command"])  # pumps-only: PWM off
        duties = np.array([list(c.duty) for c in got["command"][:n]])
        assert duties.shape == (n, 5)
        assert np.all(np.abs(duties) <= 255)
        assert "b" in got["mode"]  # auto_start from the flat pose: contraction first
        assert got["pumps"][-1] == [0, 1]  # mode b: front pump holds
    finally:
        rc = proc.stop()
        h.close()
    assert rc == 0, proc.log_path.read_text()


def test_stale_measurement_safe_stop_and_exit_code(tmp_path):
    domain = next_domain()
    h, got = _harness(domain)
    proc = NodeProcess(
        *EXE,
        _args("auto_start:=true", "exit_when_done:=true", "stale_limit:=0.3"),
        domain,
        tmp_path,
        env=ros_env(domain),
    )
    try:
        wait_for(lambda: h.pub.get_subscription_count() > 0, 30.0, h.spin, "controller subscription")
        for k in range(5):
            before = len(got["command"])
            h.pub.publish(_measurement(5.0 + 0.05 * k, np.zeros(5)))
            wait_for(lambda: len(got["command"]) > before, 5.0, h.spin, f"command {k}")
        assert got["mode"][-1] == "b"
        # stop publishing: the steady-clock watchdog must trip within a few stale limits
        wait_for(lambda: got["mode"] and got["mode"][-1] == "safe_stop", 5.0, h.spin, "safe_stop")
        wait_for(lambda: got["pumps"] and got["pumps"][-1] == [1, 1], 2.0, h.spin, "both pumps")
        last = got["all"][-1]
        assert np.allclose(list(last.duty), 0.0) and last.rear_pump and last.front_pump
        proc.proc.wait(10)
    finally:
        rc = proc.stop()
        h.close()
    assert rc == 3, proc.log_path.read_text()
    assert "stale measurement" in proc.log_path.read_text()


def test_refuses_failing_gains_and_names_condition():
    env = ros_env(next_domain())
    out = subprocess.run(
        [str(executable(*EXE)), *_args("hadrc.wc:=[40.0, 40.0, 40.0, 40.0, 40.0]")],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2, out.stdout + out.stderr
    assert "loop_discrete" in out.stdout + out.stderr


def test_full_gait_in_lock_step_exits_zero(tmp_path):
    """The node walks the planar model (in this process, lock-step over DDS) for one cycle
    and exits 0 with exit_when_done; the robot advances toward +x."""
    from wbrd_common import ros as wros
    from wbrd_common.config import load_robot
    from wbrd_control.controller import renumber
    from wbrd_control.modes import Anchor
    from wbrd_control.planar_model import PlanarPlant
    from wbrd_control.simulate import Placement, free_end_contact, world_points
    from wbrd_interfaces.msg import BoardState

    domain = next_domain()
    h, got = _harness(domain)
    board_pub = wros.create_pub(h.node, "board/state")
    proc = NodeProcess(
        *EXE,
        _args(
            "auto_start:=true",
            "exit_when_done:=true",
            "cycles:=1",
            "gait.phase_duration:=1.5",
            "stale_limit:=5.0",
        ),
        domain,
        tmp_path,
        env=ros_env(domain),
    )
    robot = load_robot()
    plant = PlanarPlant(robot, mass_scale=1.1)
    placement = Placement(Anchor.REAR)
    T = robot.control_period
    try:
        wait_for(
            lambda: h.pub.get_subscription_count() > 0 and board_pub.get_subscription_count() > 0,
            30.0,
            h.spin,
            "controller subscriptions",
        )
        # the start-up messages in: the latched mode (pumps-only actuations are not commands)
        wait_for(lambda: bool(got["mode"]), 10.0, h.spin, "the latched mode")
        mode = Anchor.REAR
        pumps = (1, 1)
        for k in range(400):
            if proc.proc.poll() is not None:
                break
            pts = world_points(plant, placement)
            # the board's vacuum sensing, as a cup seals: pump on and the cup on the floor
            on_floor = free_end_contact(pts, mode)[:2]
            board_pub.publish(
                BoardState(
                    rear_pump=bool(pumps[0]),
                    front_pump=bool(pumps[1]),
                    rear_sealed=bool(pumps[0] and on_floor[0]),
                    front_sealed=bool(pumps[1] and on_floor[1]),
                )
            )
            nc = len(got["command"])
            t = 50.0 + k * T
            h.pub.publish(_measurement(t, renumber(plant.q, plant.mode)))
            wait_for(lambda: len(got["command"]) > nc, 5.0, h.spin, f"actuation {k}")
            assert abs(_stamp(got["command"][-1]) - t) < 1e-6
            rear, front = got["command"][-1].rear_pump, got["command"][-1].front_pump
            pumps = (int(rear), int(front))
            want = Anchor.REAR if rear and not front else Anchor.FRONT if front and not rear else plant.mode
            if want != plant.mode:
                before = world_points(plant, placement)
                plant.switch(want)
                pair = before[[-1, -2]] if want == "b" else before[[0, 1]]
                placement = Placement.fit(want, plant.chains[want].points(plant.q), pair)
            mode = want
            plant.step(renumber(np.asarray(got["command"][-1].duty, float), plant.mode), T)
            if got["mode"] and got["mode"][-1] in ("idle", "safe_stop") and k > 5:
                break
        proc.proc.wait(10)
    finally:
        rc = proc.stop()
        h.close()
    assert rc == 0, proc.log_path.read_text()
    assert "gait done" in proc.log_path.read_text()
    assert world_points(plant, placement)[0, 0] > 0.1  # one cycle: ~0.12 m toward +x


def test_executor_parameter_picks_the_events_executor_by_default():
    """config/control.yaml ``executor: events``: the controller spins on rclpy's EventsExecutor
    (measurement -> board ~1 ms shorter, benchmarks/hil_latency.py); ``single`` keeps the
    SingleThreadedExecutor. (The node's own watchdog and lock-step tests above run on it.)"""
    from types import SimpleNamespace

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor

    from wbrd_common import config
    from wbrd_control.controller_node import _executor

    assert config.load_node_params("wbrd_controller")["executor"] == "events"
    ctx_was_up = rclpy.ok()
    if not ctx_was_up:
        rclpy.init()
    try:
        ev = _executor(SimpleNamespace(executor_kind="events"))
        st = _executor(SimpleNamespace(executor_kind="single"))
        ref = EventsExecutor()  # a factory function: its product's type is the class
        assert type(ev) is type(ref) and isinstance(st, SingleThreadedExecutor)
        for e in (ev, st, ref):
            e.shutdown()
    finally:
        if not ctx_was_up:
            rclpy.try_shutdown()
