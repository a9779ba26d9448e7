"""Typed, default-free controller configuration (wbrd_control.params).

Asserts: ControllerParams covers exactly the keys of config/control.yaml's
``/**/wbrd_controller`` section (nested sections included), no field has a code default,
every float field is written as a float in the YAML (ROS types parameters from the file);
a bad value (out of range, wrong type, unknown key) in a params file is a ConfigError that
names the key, the file and the allowed range (or the section's keys); the node started as
a process with such a file exits 2 with that message; the core takes only typed values.
"""

from __future__ import annotations

import dataclasses
import subprocess
import typing

import pytest

from graph_util import executable, next_domain, ros_env
from wbrd_common.config import ConfigError, config_dir, load_node_params, load_param_file
from wbrd_common.typed_config import fields_flat, key_tree
from wbrd_control import params as params_mod
from wbrd_control.controller import WbrdController
from wbrd_control.params import ControllerParams

YAML = config_dir() / "control.yaml"


def _yaml_tree(d):
    return {k: _yaml_tree(v) if isinstance(v, dict) else None for k, v in d.items()}


def _section():
    return load_param_file(YAML, "wbrd_controller")


def test_schema_covers_exactly_the_yaml_section():
    assert key_tree(ControllerParams) == _yaml_tree(_section())


def test_no_code_defaults():
    def walk(cls):
        for f in dataclasses.fields(cls):
            assert f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING, f.name
            tp = typing.get_type_hints(cls)[f.name]
            if dataclasses.is_dataclass(tp):
                walk(tp)

    walk(ControllerParams)


def test_float_fields_are_written_as_floats():
    flat = {}

    def flatten(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                flatten(v, prefix + k + ".")
            else:
                flat[prefix + k] = v

    flatten(_section())
    for ff in fields_flat(ControllerParams):
        v = flat[ff.name]
        if ff.type is float:
            assert type(v) is float, f"{ff.name} = {v!r} must be written as a float"
        elif ff.type == typing.Tuple[float, ...]:
            assert all(type(x) is float for x in v), f"{ff.name} = {v!r} must be floats"
        assert ff.spec.doc, ff.name


def test_loaded_values_are_typed():
    p, robot = params_mod.load()
    assert isinstance(p, ControllerParams) and p.cycles == _section()["cycles"]
    assert p.emf_compensation == _section()["emf_compensation"]
    assert p.supervisor.sw_star == _section()["supervisor"]["sw_star"]
    assert robot.control_period > 0
    with pytest.raises(TypeError):
        WbrdController(load_node_params("wbrd_controller"), robot)  # a dict is refused


BAD = [
    # (yaml body under ros__parameters, key named, text that must appear)
    ("    cycles: 0\n", "cycles", "[1, 10000]"),
    ("    supervisor:\n      sw_star: -0.1\n", "supervisor.sw_star", "(0, 1]"),
    ("    hadrc:\n      wc: [8.0, 8.0, 8.0, 8.0, 900000.0]\n", "hadrc.wc[4]", "(0, 1000]"),
    ("    cycles: 2.5\n", "cycles", "integer"),
    ("    barrier: 1\n", "barrier", "true or false"),
    ("    emf_compensation: estimated\n", "emf_compensation", "one of estimate, reference, none"),
    ("    hadrc:\n      wo: [15.0, 15.0]\n", "hadrc.wo", "needs 5"),
    ("    supervisor:\n      sw_starr: 0.05\n", "supervisor.sw_starr", "this section takes: sw_star"),
]


def _bad_file(tmp_path, body):
    f = tmp_path / "bad_control.yaml"
    f.write_text("/**/wbrd_controller:\n  ros__parameters:\n" + body)
    return f


@pytest.mark.parametrize("body,key,allowed", BAD)
def test_bad_value_names_key_file_and_range(tmp_path, body, key, allowed):
    f = _bad_file(tmp_path, body)
    with pytest.raises(ConfigError) as err:
        params_mod.load([f])
    msg = str(err.value)
    assert key in msg and str(f) in msg and allowed in msg, msg


def test_override_is_validated():
    p, _ = params_mod.load()
    assert params_mod.override(p, {"hadrc.wo": [30.0] * 5}).hadrc.wo == (30.0,) * 5
    with pytest.raises(ConfigError, match="hadrc.wo"):
        params_mod.override(p, {"hadrc.wo": [-1.0] * 5})
    with pytest.raises(ConfigError, match="hadrc.nope"):
        params_mod.override(p, {"hadrc.nope": 1.0})


@pytest.mark.parametrize("body,key,allowed", [BAD[1], BAD[5], (BAD[7][0], BAD[7][1], "match no parameter")])
def test_node_exits_2_on_a_bad_value(tmp_path, body, key, allowed):
    """As a process (ROS parameters declared with descriptors from the typed schema)."""
    f = _bad_file(tmp_path, body)
    out = subprocess.run(
        [str(executable("wbrd_control", "wbrd_controller")), "--ros-args", "--params-file", str(f)],
        env=ros_env(next_domain()),
        capture_output=True,
        text=True,
        timeout=60,
    )
    text = out.stdout + out.stderr
    assert out.returncode == 2, text
    assert "configuration error" in text and key in text and str(f) in text and allowed in text, text


@pytest.mark.parametrize("mode", ["reference", "none"])
def test_uncancelled_back_emf_is_refused_where_it_oscillates(mode):
    """B T / lambda_min(D) is about 3.5 on this robot at 20 Hz: the H-ADRC without the
    back-EMF cancelled at the estimated rate is refused with the ratio in the message (PD and
    PID do not use the duty map's EMF term and are not affected)."""
    params, robot = params_mod.load()
    with pytest.raises(ConfigError, match=r"B T / lambda_min\(D\) = 3\.\d+ > 1"):
        WbrdController(params_mod.override(params, {"emf_compensation": mode}), robot)
    WbrdController(params_mod.override(params, {"emf_compensation": mode, "controller": "pd"}), robot)
    WbrdController(params, robot)  # the default (estimate) is accepted
