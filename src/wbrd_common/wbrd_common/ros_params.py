"""Declaring a node's typed parameters on rclpy (the ROS side of ``typed_config``).

A node calls :func:`declare_typed` once in ``__init__``: every field of the robot schema
and of the node's own schema becomes a ROS parameter with a descriptor; the values are read
back, validated and returned as the typed config. See ``wbrd_common.typed_config``.
"""

from __future__ import annotations

import copy
import dataclasses
import re
import sys
from typing import Any, Dict, List, Optional, Tuple

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.parameter import Parameter

from . import config as cfg
from . import contract
from . import typed_config as tc

_ROS_TYPE = {
    float: Parameter.Type.DOUBLE,
    int: Parameter.Type.INTEGER,
    bool: Parameter.Type.BOOL,
    str: Parameter.Type.STRING,
}
_ROS_ARRAY = {
    float: Parameter.Type.DOUBLE_ARRAY,
    int: Parameter.Type.INTEGER_ARRAY,
    bool: Parameter.Type.BOOL_ARRAY,
    str: Parameter.Type.STRING_ARRAY,
}
KNOWN_EXTRA = ("use_sim_time", "start_type_description_service")


def _params_files() -> List[str]:
    """The --params-file arguments this process was started with (for error messages)."""
    argv = sys.argv
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def _p_overrides() -> Dict[str, str]:
    """The ``-p NAME:=VALUE`` (``--param``) arguments of this process: name -> value text
    (the last one of a name wins, as in rcl)."""
    argv = sys.argv
    out: Dict[str, str] = {}
    for i, a in enumerate(argv[:-1]):
        if a in ("-p", "--param") and ":=" in argv[i + 1]:
            name, _, value = argv[i + 1].partition(":=")
            out[name] = value
    return out


def _descriptor(ff: tc.FlatField) -> ParameterDescriptor:
    d = ParameterDescriptor(name=ff.name, description=ff.spec.description(), read_only=not ff.spec.dynamic)
    sp = ff.spec
    lo = sp.ge if sp.ge is not None else sp.gt
    hi = sp.le if sp.le is not None else sp.lt
    if ff.type in (float, int) and lo is not None and hi is not None:
        if ff.type is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        elif float(lo).is_integer() and float(hi).is_integer():
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    if sp.choices is not None:
        d.additional_constraints = "one of: " + ", ".join(sp.choices)
    return d


def _where(node, key: Optional[str]) -> str:
    """Where the value of ``key`` came from: the ``-p`` override (which wins over every
    file), else the last --params-file setting it, else the node's config file."""
    name = node.get_name()
    overrides = _p_overrides()
    if key and key in overrides:
        return f"{name}, -p {key}:={overrides[key]}"
    files = tc.source_of(key, _params_files(), name) if key else []
    if files:
        return f"{name}, {files[-1]}"
    return f"{name}, config/{contract.NODE_CONFIG.get(name, '?')}"


def _check_files(node, classes) -> None:
    """Every value the --params-file files give this node, checked against the schema file
    by file, so that a wrong type is an error naming the key and its file. (rcl merges the
    files first: a later file's quoted "3.0" where the earlier gave 3.0 would otherwise be
    dropped without a word, and the node would run on the earlier value.)"""
    name = node.get_name()
    fields = {ff.name: ff for cls in classes for ff in tc.fields_flat(cls)}
    for f in _params_files():
        try:
            values = cfg.flatten(cfg.load_param_file(f, name))
        except (OSError, ValueError) as exc:
            raise cfg.ConfigError(f"{name}, {f}: {exc}") from None
        for key, value in values.items():
            ff = fields.get(key)
            if ff is not None:
                tc._convert(ff.type, value, ff.spec, key, f"{name}, {f}")


def _initial_value(ff: tc.FlatField, default: Any) -> Any:
    """The value to declare: the config file's, typed as the schema says (a YAML 3 for a float
    field is declared 3.0), or just the ROS type where the file gives none."""
    elem = tc._array_elem(ff.type)
    if default is None or (isinstance(default, list) and not default):
        return _ROS_ARRAY[elem] if elem is not None else _ROS_TYPE[ff.type]
    if elem is float:
        return [float(v) for v in default]
    if ff.type is float and isinstance(default, int) and not isinstance(default, bool):
        return float(default)
    return default


def _declare_all(node, classes) -> List[str]:
    defaults = cfg.flatten(cfg.load_node_params(node.get_name()))
    names = []
    for cls in classes:
        for ff in tc.fields_flat(cls):
            names.append(ff.name)
            if node.has_parameter(ff.name):
                continue
            try:
                node.declare_parameter(ff.name, _initial_value(ff, defaults.get(ff.name)), _descriptor(ff))
            except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
                raise cfg.ConfigError(
                    f"{_where(node, ff.name)}: parameter '{ff.name}': {exc} (allowed: {ff.spec.range_text()})"
                ) from None
    return names


def _refuse_unknown(node) -> None:
    overrides = getattr(node, "_parameter_overrides", {}) or {}
    unknown = sorted(n for n in overrides if not node.has_parameter(n) and n not in KNOWN_EXTRA)
    if unknown:
        raise cfg.ConfigError(
            f"{node.get_name()}: parameter(s) {', '.join(unknown)} set in "
            f"{', '.join(_params_files()) or 'the command line'} match no parameter "
            f"of this node (typo?)"
        )


def _read_back(node, names: List[str]) -> Dict[str, Any]:
    values: Dict[str, Any] = {}
    for name in names:
        try:
            values[name] = node.get_parameter(name).value
        except ParameterUninitializedException:
            values[name] = []
    return cfg.unflatten(values)


def declare_typed(node, schema: Optional[type], robot: bool = True) -> Tuple[Any, Optional[cfg.RobotConfig]]:
    """Declare the node's parameters from its typed schema and return them typed.

    Declares every field of ``robot_params.RobotParams`` (when ``robot``) and of ``schema``
    (the node's own section) as a ROS parameter with a descriptor (meaning, unit, range,
    read-only unless ``dynamic``). The declared defaults are the installed ``config/`` files
    (robot.yaml and the node's own file: the one source of values); ``--params-file`` and
    ``-p`` override as usual. Any missing, unknown, mistyped or out-of-range value is a
    ConfigError naming the key, the file and the allowed range (the node exits 2).
    Returns ``(schema instance or None, RobotConfig or None)``.
    """
    from .robot_params import RobotParams

    classes = ([RobotParams] if robot else []) + ([schema] if schema is not None else [])
    _check_files(node, classes)
    names = _declare_all(node, classes)
    _refuse_unknown(node)
    nested = _read_back(node, names)
    node._wbrd_declared = nested  # the validated values as a nested mapping (declared_nested)
    try:
        robot_cfg = cfg.RobotConfig.from_params(nested) if robot else None
        typed: Any = None
        if schema is not None:
            own = {k: v for k, v in nested.items() if k in {f.name for f in dataclasses.fields(schema)}}
            typed = tc.build(schema, own, node.get_name())
    except cfg.ConfigError as exc:
        m = re.search(r"parameter '([^'\[]+)", str(exc))
        raise cfg.ConfigError(f"{_where(node, m.group(1) if m else None)}: {exc}") from None
    return typed, robot_cfg


def declared_nested(node) -> Dict[str, Any]:
    """The values :func:`declare_typed` declared and checked, as one nested mapping (robot
    sections + the node's own), for cores that merge more files over them (twin scenarios)."""
    return copy.deepcopy(node._wbrd_declared)
