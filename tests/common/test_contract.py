"""The interface contract (workspace issue): every node is checked against it.

Pure part: names, types, QoS, numbering, sign, config facts (Table 1, Fig. 3).
Graph part: each package's node, started as its own process, offers exactly the
contract's topics with the contract's types and QoS.
"""

import importlib
import tempfile

import numpy as np
import pytest

from graph_util import NodeProcess, node_args, wait_for
from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_common.urdf import make_urdf


def test_stamp_parts_has_1_ns_resolution_and_carries_a_rounded_up_second():
    assert contract.stamp_parts(0.0) == (0, 0)
    assert contract.stamp_parts(1.05) == (1, 50_000_000)
    assert contract.stamp_parts(-0.25) == (-1, 750_000_000)  # builtin_interfaces: nanosec >= 0
    # a fraction within half a nanosecond of the next second is that second (once: 2 -> 1.0)
    assert contract.stamp_parts(2.9999999999) == (3, 0)
    assert contract.stamp_time(2.9999999999) == 3.0
    for k in range(0, 20000, 7):  # the 20 Hz stamps of a long run: read back within 1 ns
        assert abs(contract.stamp_time(0.05 * k) - 0.05 * k) <= 1e-9


def test_topics_types_and_qos_are_complete():
    for node, io in contract.NODE_IO.items():
        for t in io["pub"] + io["sub"]:
            assert t in contract.TOPICS, f"{node} uses {t} which the contract does not define"
        assert set(io.get("optional", ())) <= set(io["pub"] + io["sub"])
    for t in contract.TOPICS.values():
        pkg, kind, name = t.type.split("/")
        assert kind == "msg"
        assert hasattr(importlib.import_module(f"{pkg}.msg"), name), t.type
        assert t.qos.reliability in ("reliable", "best_effort")
        assert t.qos.durability in ("volatile", "transient_local")
        assert t.qos.depth >= 1
        assert t.name.startswith("/") == (t.name in ("/diagnostics", "/clock")), (
            "only /diagnostics and /clock are absolute; the rest are relative names"
        )
    assert contract.TOPICS["mode"].qos.durability == "transient_local"
    # writers keep history for the recorder; the nodes that act on a message read volatile
    for t in ("joint_states", "actuation", "board/state", "camera/image_raw"):
        assert contract.TOPICS[t].qos.durability == "transient_local"
        assert contract.TOPICS[t].qos.reader().durability == "volatile"
    for t in ("joint_states", "actuation", "board/state"):  # lock-step: no silent drops
        assert contract.TOPICS[t].qos.reliability == "reliable"
    # one typed actuation replaces the index conventions on multi-arrays
    assert contract.TOPICS["actuation"].type == "wbrd_interfaces/msg/Actuation"
    assert not [t for t in contract.TOPICS.values() if "MultiArray" in t.type]


def test_rclpy_qos_matches_contract():
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from wbrd_common import ros as wros

    q = wros.qos("mode")  # the writer keeps the changes for a recorder that matches late ...
    assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL and q.depth == 100
    q = wros.reader_qos("mode")  # ... a subscriber gets the current state only
    assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL and q.depth == 1
    assert wros.qos("joint_states").reliability == ReliabilityPolicy.RELIABLE
    assert wros.msg_type("actuation").__name__ == "Actuation"
    assert wros.msg_type("board/state").__name__ == "BoardState"
    assert wros.msg_type("sim/contact").__name__ == "Contact"


def test_actuation_message_round_trip():
    """Duties round to counts, pumps and enable carried, the contract's limits enforced."""
    from rclpy.serialization import deserialize_message, serialize_message

    from wbrd_common import ros as wros
    from wbrd_interfaces.msg import Actuation

    stamp = wros.sec_to_stamp(1.25)
    msg = wros.actuation_msg(stamp, [10.4, -20.6, 0.0, 255.0, -255.0], (1, 0))
    back = deserialize_message(serialize_message(msg), Actuation)
    duty, pumps, enable = wros.actuation_arrays(back)
    assert duty.tolist() == [10, -21, 0, 255, -255] and pumps == (1, 0) and enable
    assert wros.stamp_to_sec(back.header.stamp) == 1.25
    for bad in ([300, 0, 0, 0, 0], [np.nan, 0, 0, 0, 0], [0, 0, 0, 0]):
        with pytest.raises(wros.ContractError):
            wros.actuation_msg(stamp, bad, (1, 1))
    msg.enable = False
    assert wros.actuation_arrays(msg)[0].tolist() == [0] * 5  # disabled: every PWM off


def test_actuation_rounding_is_numpys_rint_on_any_sequence():
    """The plain-Python conversion rounds as numpy's rint (half to even) and clips at the
    PWM limit, for lists, tuples and arrays; nested or non-numeric duties are refused."""
    from wbrd_common import ros as wros

    stamp = wros.sec_to_stamp(0.5)
    rng = np.random.default_rng(7)
    cases = [np.array([0.5, 1.5, 2.5, -0.5, -2.5]), np.array([255.4, -255.5, 254.5, 0.49, -0.51])]
    cases += [rng.uniform(-255.5, 255.5, 5) for _ in range(200)]
    for d in cases:
        expect = np.clip(np.rint(d), -255, 255).astype(int).tolist()
        for form in (d, d.tolist(), tuple(d.tolist())):
            assert wros.actuation_msg(stamp, form, (1, 1)).duty.tolist() == expect
    for bad in ([[1, 2], 0, 0, 0, 0], ["a", 0, 0, 0, 0], 5, [0, 0, 0, 0, 255.6], [0, 0, 0, 0, np.inf]):
        with pytest.raises(wros.ContractError):
            wros.actuation_msg(stamp, bad, (1, 1))


def test_joint_numbering_and_executables():
    assert contract.JOINT_NAMES == ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5")
    exes = [e for v in contract.EXECUTABLES.values() for e in v]
    assert len(exes) == len(set(exes)), "executable names must be unique across packages"
    assert set(contract.NODE_IO) <= set(exes)


def test_reset_map_is_an_involution_and_flips_signs():
    x = np.array([0.1, -0.2, 0.3, -0.4, 0.5])
    y = contract.reverse_numbering(x)
    np.testing.assert_array_equal(y, [-0.5, 0.4, -0.3, 0.2, -0.1])
    np.testing.assert_array_equal(contract.reverse_numbering(y), x)


def test_robot_facts_from_the_paper():
    r = cfg.load_robot()
    assert r.total_length == pytest.approx(0.716, abs=1e-9)  # Fig. 3
    assert r.link_height + r.cup_height == pytest.approx(0.072, abs=1e-9)  # Fig. 3
    np.testing.assert_allclose(np.rad2deg(r.upper), [80, 95, 95, 95, 80])  # Table 1
    np.testing.assert_allclose(np.rad2deg(r.lower), [-80, -95, -95, -95, -80])
    assert r.control_period == pytest.approx(0.05)  # section 8
    assert r.motor.duty_max == contract.DUTY_MAX == 255  # Algorithm 2
    assert r.marker_colours != r.marker_colours[::-1]
    assert len(r.marker_colours) == contract.N_JOINTS + 2


def test_config_errors_are_clear(tmp_path):
    bad = tmp_path / "robot.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    robot:\n      joint_names: [a, b]\n")
    with pytest.raises(cfg.ConfigError, match="joint_names"):
        cfg.RobotConfig.from_params(cfg.load_param_file(bad, "x"))
    with pytest.raises(cfg.ConfigError, match="not found"):
        cfg.load_param_file(tmp_path / "missing.yaml", "x")


def test_sign_convention_in_the_urdf():
    """Positive joint angle = positive rotation about the URDF axis (+y) = next link down."""
    import pybullet as p

    r = cfg.load_robot()
    urdf = make_urdf(r)
    assert urdf.count('<axis xyz="0 1 0"/>') == 5
    with tempfile.NamedTemporaryFile("w", suffix=".urdf") as f:
        f.write(urdf)
        f.flush()
        c = p.connect(p.DIRECT)
        try:
            body = p.loadURDF(f.name, useFixedBase=True, physicsClientId=c)
            for j in range(5):
                info = p.getJointInfo(body, j, physicsClientId=c)
                assert info[1].decode() == contract.JOINT_NAMES[j]
                assert info[8] == pytest.approx(r.lower[j]) and info[9] == pytest.approx(r.upper[j])
                p.resetJointState(body, j, 0.3, physicsClientId=c)
                z_joint = p.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=c)[4][2]
                # the next marker (next joint, or the front tip) lies lower
                if j < 4:
                    z_next = p.getLinkState(body, j + 1, computeForwardKinematics=True, physicsClientId=c)[4][
                        2
                    ]
                    assert z_next < z_joint - 0.01
                p.resetJointState(body, j, 0.0, physicsClientId=c)
        finally:
            p.disconnect(c)


@pytest.mark.graph
@pytest.mark.parametrize(
    "pkg,exe", [(p, e) for p, es in contract.EXECUTABLES.items() for e in es if e in contract.NODE_IO]
)
def test_node_offers_the_contract(pkg, exe, domain, ros, tmp_path):
    """Start the node as its own process and check its topics, types and QoS on the graph."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    io = contract.NODE_IO[exe]
    # the bridge, with no board on its port, gives up after open_timeout (2 s) and exits: keep
    # it trying for the whole check (on a loaded box discovery alone can take longer than 2 s)
    extra = ("-p", "open_timeout:=30.0") if exe == "wbrd_bridge" else ()
    node = NodeProcess(pkg, exe, node_args(exe, *extra), domain, tmp_path)
    try:

        def full(t):
            return t if t.startswith("/") else f"/wbrd/{t}"

        def endpoints(kind):
            found = {}
            for t in io[kind]:
                get = (
                    ros.node.get_publishers_info_by_topic
                    if kind == "pub"
                    else ros.node.get_subscriptions_info_by_topic
                )
                infos = [i for i in get(full(t)) if i.node_name == exe and i.node_namespace == "/wbrd"]
                if infos:
                    found[t] = infos[0]
            return found

        required = {k: set(io[k]) - set(io.get("optional", ())) for k in ("pub", "sub")}
        wait_for(
            lambda: all(required[k] <= set(endpoints(k)) for k in ("pub", "sub")),
            timeout=30,
            spin=ros.spin,
            what=f"{exe}'s endpoints\n{node.log()}",
        )
        for kind in ("pub", "sub"):
            for t, info in endpoints(kind).items():
                spec = contract.TOPICS[t]
                assert info.topic_type == spec.type, (exe, t, info.topic_type)
                if t == "/clock" or (t == "/diagnostics" and kind == "pub"):
                    continue
                want_rel = (
                    ReliabilityPolicy.RELIABLE
                    if spec.qos.reliability == "reliable"
                    else ReliabilityPolicy.BEST_EFFORT
                )
                q = spec.qos if kind == "pub" else spec.qos.reader()
                want_dur = (
                    DurabilityPolicy.TRANSIENT_LOCAL
                    if q.durability == "transient_local"
                    else DurabilityPolicy.VOLATILE
                )
                assert info.qos_profile.reliability == want_rel, (exe, kind, t)
                assert info.qos_profile.durability == want_dur, (exe, kind, t)
        # no topic outside the contract (ROS's own parameter_events/rosout aside)
        own = ros.node.get_publisher_names_and_types_by_node(exe, "/wbrd")
        ros_own = {"/parameter_events", "/rosout", f"/wbrd/{exe}/transition_event"}  # ROS's, lifecycle's
        extra = {n for n, _ in own} - {full(t) for t in io["pub"]} - ros_own
        assert not extra, f"{exe} publishes topics outside the contract: {extra}"
        assert node.proc.poll() is None, node.log()
    finally:
        rc = node.stop()
    assert rc == 0, f"{exe} did not exit cleanly on SIGINT (rc={rc})\n{node.log()}"
