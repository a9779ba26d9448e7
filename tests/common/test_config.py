"""Reading ROS params files in config/ without rclpy, and declaring them on a node."""

import numpy as np
import pytest

from graph_util import next_domain
from wbrd_common import config as cfg


def test_node_section_overrides_shared_section(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text(
        "/**:\n  ros__parameters:\n    a: 1\n    g: {x: 1, y: 2}\n"
        "wbrd_sim:\n  ros__parameters:\n    a: 2\n    g: {y: 3}\n"
        "other:\n  ros__parameters:\n    a: 9\n"
    )
    assert cfg.load_param_file(f, "wbrd_sim") == {"a": 2, "g": {"x": 1, "y": 3}}
    assert cfg.load_param_file(f, "wbrd_camera") == {"a": 1, "g": {"x": 1, "y": 2}}


def test_flatten_round_trip():
    nested = {"robot": {"link_lengths": [1.0, 2.0], "motor": {"r": 2.0}}, "x": True}
    flat = cfg.flatten(nested)
    assert flat == {"robot.link_lengths": [1.0, 2.0], "robot.motor.r": 2.0, "x": True}
    assert cfg.unflatten(flat) == nested


def test_every_node_config_loads():
    from wbrd_common import contract

    for node in contract.NODE_CONFIG:
        params = cfg.load_node_params(node)
        assert "robot" in params and "motor" in params, node


def test_motors_can_hold_the_cantilevered_chain():
    """Worst static case of the gait: one pump holds, the chain is straight and horizontal,
    the free end lifted. The joint next to the anchored end carries the rest of the robot;
    its motor's stall torque (current-limited) must exceed that by >= 20 %."""
    r = cfg.load_robot()
    L, M = r.link_lengths, r.link_masses
    x0 = L[0]  # joint 1, from the rear tip
    starts = np.concatenate([[0.0], np.cumsum(L)[:-1]])
    arms = starts[1:] + L[1:] / 2 - x0  # link 2..6 centres of mass
    torque = 9.81 * float(np.sum(M[1:] * arms))
    assert torque > 1.0  # the check is not vacuous: about 2 N m
    assert r.motor.stall_torque >= 1.25 * torque, (r.motor.stall_torque, torque)


def _node(name, overrides=()):
    import rclpy
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=next_domain())
    node = rclpy.create_node(
        name, context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in overrides]
    )
    return ctx, node


def test_declared_parameters_come_from_config_and_overrides_win():
    import rclpy

    from wbrd_bag.params import RecorderParams
    from wbrd_common import ros as wros

    ctx, node = _node("wbrd_recorder", [("flush_period", 0.5)])
    try:
        p, robot = wros.declare_typed(node, RecorderParams)
        assert p.flush_period == 0.5  # override wins
        assert p.output_dir == cfg.load_node_params("wbrd_recorder")["output_dir"]  # from the file
        np.testing.assert_array_equal(robot.link_lengths, cfg.load_robot().link_lengths)
        # descriptors: meaning, unit, range, read-only
        d = node.describe_parameter("flush_period")
        assert d.read_only and "[s]" in d.description and "(0, 60]" in d.description
        assert d.floating_point_range[0].to_value == 60.0
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize(
    "override,match",
    [
        (("no_such_param", 1), r"no_such_param .*match no parameter"),  # a typo
        (("flush_period", -1.0), r"'flush_period'.*allowed: \(0, 60\]"),  # out of range
        (("flush_period", "fast"), r"'flush_period'"),  # wrong type
    ],
)
def test_bad_parameters_are_clear_errors(override, match):
    import rclpy

    from wbrd_bag.params import RecorderParams
    from wbrd_common import ros as wros

    ctx, node = _node("wbrd_recorder", [override])
    try:
        with pytest.raises(cfg.ConfigError, match=match):
            wros.declare_typed(node, RecorderParams)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize(
    "extra,p,want",
    [
        ([], [], "config"),
        (["extra"], [], 2),
        ([], ["-p", "flush_period:=5.0"], 5.0),
        (["extra"], ["-p", "flush_period:=5.0"], 5.0),
    ],
)
def test_params_files_reach_nodes_in_the_namespace(tmp_path, extra, p, want):
    """The config sections are keyed /**/<node>, so ROS applies them inside /wbrd; in the
    graph script's order an extra file overrides the config files and -p overrides all."""
    import rclpy

    from graph_util import node_args

    f = tmp_path / "extra.yaml"
    f.write_text("/**/wbrd_recorder:\n  ros__parameters:\n    flush_period: 2.0\n")
    args = node_args("wbrd_recorder")[3:]  # drop --ros-args -r __ns
    args = ["x", "--ros-args", *args] + sum((["--params-file", str(f)] for _ in extra), []) + p
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=args, domain_id=next_domain())
    try:
        node = rclpy.create_node("wbrd_recorder", namespace="/wbrd", context=ctx)
        node.declare_parameter("flush_period", -1.0)
        node.declare_parameter("robot.link_lengths", [0.0])  # stand-ins: only the files set them
        if want == "config":
            want = cfg.load_node_params("wbrd_recorder")["flush_period"]
        assert node.get_parameter("flush_period").value == want
        assert list(node.get_parameter("robot.link_lengths").value) == cfg.load_robot().link_lengths.tolist()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_missing_rate_is_an_error_not_a_silent_default():
    params = cfg.load_param_file(cfg.config_dir() / "robot.yaml", "any")
    del params["rates"]["control_period"]
    with pytest.raises(cfg.ConfigError, match="rates.control_period"):
        cfg.RobotConfig.from_params(params)
