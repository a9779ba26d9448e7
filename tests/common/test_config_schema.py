"""Typed, default-free configuration: each node's schema covers exactly the keys of its
section in config/ with the right types, every scenario builds, and a bad value in a file
stops a node with exit code 2 and a message naming the key, the file and the range."""

import dataclasses
import subprocess
import typing

import pytest
import yaml

from graph_util import CONFIG, executable, next_domain, node_args, ros_env
from wbrd_bag.params import FoxgloveParams, PlayerParams, RecorderParams
from wbrd_bridge.params import BridgeParams, BringupParams
from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_common import typed_config as tc
from wbrd_common.robot_params import RobotParams
from wbrd_control.params import ControllerParams
from wbrd_sim.params import SimParams, sim_config
from wbrd_vision.params import VisionParams

SCHEMAS = {
    "wbrd_sim": SimParams,
    "wbrd_camera": VisionParams,
    "wbrd_bridge": BridgeParams,
    "wbrd_bringup": BringupParams,
    "wbrd_recorder": RecorderParams,
    "wbrd_player": PlayerParams,
    "wbrd_foxglove": FoxgloveParams,
    "wbrd_controller": ControllerParams,
}


def _section(file: str, node: str):
    doc = yaml.safe_load((CONFIG / file).read_text())
    return doc[f"/**/{node}" if node != "**" else "/**"]["ros__parameters"]


def _yaml_tree(d):
    return {k: _yaml_tree(v) if isinstance(v, dict) else None for k, v in d.items()}


def _check_types(cls, values, where=""):
    """YAML types must be exactly the schema's (ROS types a parameter from the YAML value:
    an int where a float is declared would be a type error at start-up)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp, v = hints[f.name], values[f.name]
        if dataclasses.is_dataclass(tp):
            _check_types(tp, v, where + f.name + ".")
            continue
        elem = tc._array_elem(tp)
        items = v if elem is not None else [v]
        want = elem if elem is not None else tp
        assert isinstance(items, list) or elem is None, f"{where}{f.name} must be a list"
        for x in items:
            assert type(x) is want, (
                f"{where}{f.name}: {x!r} is {type(x).__name__}, schema says {want.__name__}"
            )


def test_every_node_has_a_schema():
    assert set(SCHEMAS) == set(contract.NODE_CONFIG)


@pytest.mark.parametrize("node", sorted(SCHEMAS))
def test_schema_covers_exactly_its_yaml_section(node):
    values = _section(contract.NODE_CONFIG[node], node)
    assert tc.key_tree(SCHEMAS[node]) == _yaml_tree(values)
    _check_types(SCHEMAS[node], values)
    tc.build(SCHEMAS[node], values, node)  # and every value is in range


def test_robot_schema_covers_robot_yaml():
    values = _section("robot.yaml", "**")
    assert tc.key_tree(RobotParams) == _yaml_tree(values)
    _check_types(RobotParams, values)


@pytest.mark.parametrize("scenario", sorted(p.stem for p in (CONFIG / "scenarios").glob("*.yaml")))
def test_every_scenario_builds(scenario):
    from wbrd_sim.params import load_sim_params

    sim_config(load_sim_params(scenario))
    cfg.RobotConfig.from_params(load_sim_params(scenario))


def test_build_refuses_unknown_missing_and_out_of_range():
    values = dict(_section("bridge.yaml", "wbrd_bridge"))
    with pytest.raises(cfg.ConfigError, match="unknown parameter.*baudrate"):
        tc.build(BridgeParams, {**values, "baudrate": 9600}, "bridge.yaml")
    with pytest.raises(cfg.ConfigError, match="missing parameter 'baud'"):
        tc.build(BridgeParams, {k: v for k, v in values.items() if k != "baud"}, "bridge.yaml")
    with pytest.raises(cfg.ConfigError, match=r"bridge.yaml: parameter 'baud' = 12.*\[1200, 4000000\]"):
        tc.build(BridgeParams, {**values, "baud": 12}, "bridge.yaml")
    with pytest.raises(cfg.ConfigError, match="must be an integer"):
        tc.build(BridgeParams, {**values, "baud": 9600.5}, "bridge.yaml")
    with pytest.raises(cfg.ConfigError, match="must be true or false"):
        tc.build(BridgeParams, {**values, "autostart": "yes"}, "bridge.yaml")
    sim = _section("sim.yaml", "wbrd_sim")
    with pytest.raises(cfg.ConfigError, match="errors.mass_scale' has 5 entries, needs 6"):
        tc.build(SimParams, {**sim, "errors": {**sim["errors"], "mass_scale": [1.0] * 5}})
    with pytest.raises(cfg.ConfigError, match="measurement.*one of image, joint_states"):
        tc.build(SimParams, {**sim, "measurement": "lidar"})


def test_direction_flip_is_five_booleans_default_none_flipped():
    values = dict(_section("bridge.yaml", "wbrd_bridge"))
    assert tc.build(BridgeParams, values).direction_flip == (False,) * 5  # wbrd_bringup writes it
    with pytest.raises(cfg.ConfigError, match="direction_flip' has 4 entries, needs 5"):
        tc.build(BridgeParams, {**values, "direction_flip": [False] * 4}, "bridge.yaml")
    with pytest.raises(cfg.ConfigError, match=r"direction_flip\[1\]' = 1: must be true or false"):
        tc.build(BridgeParams, {**values, "direction_flip": [False, 1, False, False, False]}, "bridge.yaml")


@pytest.mark.parametrize(
    "pkg,exe,file,key,value,rng",
    [
        ("wbrd_sim", "wbrd_sim", "sim.yaml", "command_timeout", "-1.0", "(0, 60]"),
        ("wbrd_vision", "wbrd_camera", "vision.yaml", "hsv.s_min", "300", "[0, 255]"),
        ("wbrd_bridge", "wbrd_bridge", "bridge.yaml", "telemetry_timeout", "30.0", "(0, 10]"),
    ],
)
def test_a_bad_value_in_a_params_file_exits_2_naming_key_file_and_range(
    tmp_path, pkg, exe, file, key, value, rng
):
    section, _, leaf = key.rpartition(".")
    body = f"      {leaf}: {value}\n" if section else f"    {leaf}: {value}\n"
    text = f"/**/{exe}:\n  ros__parameters:\n" + (f"    {section}:\n" if section else "") + body
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    args = node_args(exe, "--params-file", str(bad))
    # --params-file after the config files: the bad file wins, as in the graph script
    r = subprocess.run(
        [str(executable(pkg, exe)), *args],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env(next_domain()),
    )
    out = r.stdout + r.stderr
    assert r.returncode == 2, out[-2000:]
    assert key in out and str(bad) in out and rng in out, out[-2000:]
