"""The wbrd_sim node's interface (multi-process DDS): exactly the contract's topics, rgb8
images stamped t_k with /clock at tick granularity, contact/advance/ground truth, the
reset and load_scenario services, and a clear error for a bad scenario."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from graph_util import NodeProcess, RosHarness, executable, next_domain, ros_env, wait_for
from wbrd_common import contract
from wbrd_common import ros as wros

pytestmark = pytest.mark.graph


def test_image_mode_topics_services(tmp_path):
    domain = next_domain()
    h = RosHarness(domain, name="wbrd_stub")
    n = h.node
    got = {"image": [], "clock": [], "truth": [], "contact": [], "advance": []}
    cmd = wros.create_pub(n, "actuation")
    got["board"] = []

    duty = [40.0, 0, 0, 0, -40.0]
    pumps = [1, 1]

    def on_image(msg: Image):
        got["image"].append(msg)
        cmd.publish(wros.actuation_msg(msg.header.stamp, duty, pumps))

    wros.create_sub(n, "camera/image_raw", on_image)
    wros.create_sub(n, "/clock", lambda m: got["clock"].append(wros.stamp_to_sec(m.clock)))
    wros.create_sub(n, "sim/joint_states", lambda m: got["truth"].append(m))
    wros.create_sub(
        n,
        "sim/contact",
        lambda m: got["contact"].append(
            [float(m.rear_on_floor), float(m.front_on_floor), m.rear_force, m.front_force]
        ),
    )
    wros.create_sub(n, "board/state", lambda m: got["board"].append(m))
    wros.create_sub(n, "sim/advance", lambda m: got["advance"].append(m.data))
    args = [
        "--ros-args",
        "-r",
        "__ns:=/wbrd",
        "-p",
        "scenario:=double_friction",
        "-p",
        "command_timeout:=2.0",
    ]
    sim = NodeProcess("wbrd_sim", "wbrd_sim", args, domain, tmp_path, env=ros_env(domain))
    try:
        wait_for(lambda: len(got["image"]) >= 10, 60.0, spin=lambda: h.spin(0.02), what="10 images")
        # topics: exactly the contract's, for measurement = image
        io = contract.NODE_IO["wbrd_sim"]
        want = {t for t in io["pub"] if t != "joint_states"}
        wait_for(
            lambda: all(n.count_publishers(n.resolve_topic_name(t)) >= 1 for t in want),
            10.0,
            spin=lambda: h.spin(0.02),
            what="sim publishers",
        )
        assert n.count_publishers("/wbrd/joint_states") == 0
        names = dict(n.get_publisher_names_and_types_by_node("wbrd_sim", "/wbrd"))
        assert set(names) == {n.resolve_topic_name(t) for t in want} | {"/rosout", "/parameter_events"}
        for t in want:
            assert names[n.resolve_topic_name(t)] == [contract.TOPICS[t].type]
        subs = dict(n.get_subscriber_names_and_types_by_node("wbrd_sim", "/wbrd"))
        assert set(subs) - {"/parameter_events"} == {"/wbrd/actuation"}
        img = got["image"][3]
        assert img.encoding == "rgb8" and (img.width, img.height) == (320, 240)
        assert img.step == 960 and len(img.data) == 240 * 960
        stamps = [wros.stamp_to_sec(m.header.stamp) for m in got["image"]]
        np.testing.assert_allclose(np.diff(stamps), 0.05, atol=1e-9)
        # /clock only at ticks; ground truth stamped with the same ticks
        clocks = got["clock"]
        np.testing.assert_allclose(np.array(clocks) / 0.05, np.round(np.array(clocks) / 0.05), atol=1e-6)
        assert len(clocks) <= len(got["image"]) + 2
        assert got["contact"][-1][:2] == [1.0, 1.0]
        assert sum(got["contact"][-1][2:]) == pytest.approx(9.81 * 0.84, rel=0.05)
        q = wros.joint_arrays(got["truth"][-1])
        assert q[0] > 0.0 and q[4] < 0.0  # the stub's duty signs
        # board/state: the twin standing in for the board reports what it applied, with the
        # stamp of the actuation it applied
        b = got["board"][-1]
        assert list(b.duty) == [40, 0, 0, 0, -40] and b.rear_pump and b.front_pump
        assert b.rear_sealed and b.front_sealed
        assert wros.stamp_to_sec(b.applied_stamp) == pytest.approx(wros.stamp_to_sec(b.header.stamp))
        # release the front pump and lift the chain with joint 1: contact sees it leave
        duty[:] = [-120.0, 0, 0, 0, 0]
        pumps[:] = [1, 0]
        wait_for(
            lambda: wros.joint_arrays(got["truth"][-1])[0] < -np.deg2rad(2.0),
            30.0,
            spin=lambda: h.spin(0.02),
            what="joint 1 lifting the chain",
        )
        c = got["contact"][-1]
        assert c[1] == 0.0 and c[3] == 0.0  # front end in the air
        assert c[2] == pytest.approx(9.81 * 0.84, rel=0.1)  # the rear cup carries it all
        # services
        for srv in ("reset", "load_scenario"):
            r = h.call_service(Trigger, f"/wbrd/wbrd_sim/{srv}", timeout=10.0)
            assert r.success, r.message
        got["image"].clear()

        def restarted():  # images after the reset start again at t = 0 (one sent just before
            st = [wros.stamp_to_sec(m.header.stamp) for m in got["image"]]  # it may still arrive)
            return len(st) >= 3 and st[-1] < 0.2 + 0.05 * 2

        wait_for(restarted, 30.0, spin=lambda: h.spin(0.02), what="images after reset")
        st = [wros.stamp_to_sec(m.header.stamp) for m in got["image"]]
        assert sum(1 for t in st if t >= 0.2 + 0.05 * len(st)) <= 1  # at most one from before
        assert min(st) < 0.2  # back to t = 0
    finally:
        code = sim.stop()
        h.close()
    assert code == 0, sim.log_path.read_text(errors="replace")[-3000:]


def test_bad_scenario_is_a_clear_error(tmp_path):
    env = ros_env(next_domain())
    out = subprocess.run(
        [
            str(executable("wbrd_sim", "wbrd_sim")),
            "--ros-args",
            "-r",
            "__ns:=/wbrd",
            "-p",
            "scenario:=no_such_scenario",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2
    assert "scenario file not found" in out.stdout + out.stderr
