"""Typed, default-free node configuration (pure: no rclpy).

Every node's parameters are one frozen dataclass whose fields carry no default: the values
live only in ``config/*.yaml`` (ROS 2 ``--params-file`` format), and the dataclass says what
each key is (type, unit, allowed range or choices, meaning). :func:`build` turns the nested
mapping read from the files (or from the node's declared ROS parameters) into that dataclass
and refuses, with one clear :class:`~wbrd_common.config.ConfigError` naming the key, the file
and the allowed range:

* a missing key, or a key that no field takes (a typo in a params file);
* a value of the wrong type (``3`` where a float is expected is accepted; ``3.5`` for an int,
  a string for a number, a bool for a number are not);
* a value outside its range, a string outside its choices, an array of the wrong length,
  NaN or infinity.

Field declaration::

    @dataclass(frozen=True)
    class PumpParams:
        contact_threshold: float = param("floor force before a pump seals", "N", gt=0.0)
        modes: Tuple[str, ...] = param("...", choices=("a", "b"))

Scalars are ``float``, ``int``, ``bool``, ``str``; arrays are ``Tuple[float, ...]``,
``Tuple[int, ...]``, ``Tuple[str, ...]`` (optionally of fixed ``length``); a field whose type
is another such dataclass is a nested section (``section()``). :func:`fields_flat` lists the
dotted ROS parameter names with their types and specs, which the node uses to declare its
parameters with descriptors (``wbrd_common.ros.declare_typed``).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Type, TypeVar

from .errors import ConfigError
from .param_files import flatten, load_param_file

T = TypeVar("T")

SCALARS = (float, int, bool, str)


@dataclass(frozen=True)
class Spec:
    """What one parameter is: meaning, unit and allowed values."""

    doc: str = ""
    unit: str = ""
    ge: Optional[float] = None  # value >= ge
    gt: Optional[float] = None  # value > gt
    le: Optional[float] = None  # value <= le
    lt: Optional[float] = None  # value < lt
    choices: Optional[Tuple[str, ...]] = None
    length: Optional[int] = None  # arrays: exact number of entries
    min_length: int = 0  # arrays: at least this many entries
    dynamic: bool = False  # may change at run time (re-read by the node)

    def range_text(self) -> str:
        parts = []
        if self.choices is not None:
            parts.append("one of " + ", ".join(self.choices))
        lo = (
            f"[{_num(self.ge)}"
            if self.ge is not None
            else (f"({_num(self.gt)}" if self.gt is not None else "")
        )
        hi = (
            f"{_num(self.le)}]"
            if self.le is not None
            else (f"{_num(self.lt)})" if self.lt is not None else "")
        )
        if lo or hi:
            parts.append(f"{lo or '(-inf'}, {hi or 'inf)'}")
        if self.length is not None:
            parts.append(f"{self.length} entries")
        elif self.min_length:
            parts.append(f"at least {self.min_length} entries")
        return "; ".join(parts) or "any"

    def description(self) -> str:
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.doc}{unit}; allowed: {self.range_text()}"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


def param(
    doc: str = "",
    unit: str = "",
    *,
    ge: Optional[float] = None,
    gt: Optional[float] = None,
    le: Optional[float] = None,
    lt: Optional[float] = None,
    choices: Optional[Sequence[str]] = None,
    length: Optional[int] = None,
    min_length: int = 0,
    dynamic: bool = False,
) -> Any:
    """A dataclass field with no default and its :class:`Spec`."""
    spec = Spec(
        doc,
        unit,
        ge,
        gt,
        le,
        lt,
        tuple(choices) if choices is not None else None,
        length,
        min_length,
        dynamic,
    )
    return field(metadata={"spec": spec})


def section(doc: str = "") -> Any:
    """A nested section (its type is another typed-config dataclass)."""
    return field(metadata={"spec": Spec(doc)})


def _hints(cls: type) -> Dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_section(tp: Any) -> bool:
    return dataclasses.is_dataclass(tp) and isinstance(tp, type)


def _array_elem(tp: Any) -> Optional[type]:
    if typing.get_origin(tp) in (tuple, Tuple):
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis and args[0] in SCALARS:
            return args[0]
    return None


def _check_scalar(tp: type, value: Any, spec: Spec, key: str, where: str) -> Any:
    def bad(why: str) -> ConfigError:
        return ConfigError(f"{where}: parameter '{key}' = {value!r}: {why} (allowed: {spec.range_text()})")

    if tp is bool:
        if not isinstance(value, bool):
            raise bad("must be true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise bad("must be a string")
        if spec.choices is not None and value not in spec.choices:
            raise bad("not an allowed choice")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad(f"must be {'an integer' if tp is int else 'a number'}")
    if tp is int and not isinstance(value, int):
        raise bad("must be an integer")
    v = tp(value)
    if tp is float and not math.isfinite(v):
        raise bad("must be finite")
    if (
        (spec.ge is not None and not v >= spec.ge)
        or (spec.gt is not None and not v > spec.gt)
        or (spec.le is not None and not v <= spec.le)
        or (spec.lt is not None and not v < spec.lt)
    ):
        raise bad("out of range")
    return v


def _convert(tp: Any, value: Any, spec: Spec, key: str, where: str) -> Any:
    if _is_section(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: '{key}' must be a section (mapping), got {value!r}")
        return build(tp, value, where, prefix=key + ".")
    elem = _array_elem(tp)
    if elem is not None:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise ConfigError(
                f"{where}: parameter '{key}' = {value!r}: must be a list (allowed: {spec.range_text()})"
            )
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(f"{where}: parameter '{key}' has {len(value)} entries, needs {spec.length}")
        if len(value) < spec.min_length:
            raise ConfigError(
                f"{where}: parameter '{key}' has {len(value)} entries, needs at least {spec.min_length}"
            )
        return tuple(_check_scalar(elem, v, spec, f"{key}[{i}]", where) for i, v in enumerate(value))
    if tp in SCALARS:
        return _check_scalar(tp, value, spec, key, where)
    raise TypeError(f"typed_config: unsupported field type {tp!r} for {key}")


def build(cls: Type[T], values: Mapping[str, Any], where: str = "parameters", prefix: str = "") -> T:
    """The dataclass ``cls`` from a nested mapping; ConfigError on any missing, unknown or bad key."""
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where}: '{prefix.rstrip('.') or '(top)'}' must be a mapping")
    hints = _hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(
            f"{where}: unknown parameter(s) {', '.join(prefix + u for u in unknown)} "
            f"(this section takes: {', '.join(names)})"
        )
    out = {}
    for f in dataclasses.fields(cls):
        key = prefix + f.name
        if f.name not in values:
            raise ConfigError(f"{where}: missing parameter '{key}'")
        spec = f.metadata.get("spec", Spec())
        out[f.name] = _convert(hints[f.name], values[f.name], spec, key, where)
    return cls(**out)


def build_subset(cls: Type[T], values: Mapping[str, Any], where: str = "parameters") -> T:
    """Like :func:`build`, taking only the keys ``cls`` knows from a larger mapping (e.g. the
    robot sections out of a node's whole parameter set)."""
    names = {f.name for f in dataclasses.fields(cls)}
    return build(cls, {k: v for k, v in values.items() if k in names}, where)


@dataclass(frozen=True)
class FlatField:
    name: str  # dotted ROS parameter name
    type: Any  # float | int | bool | str | Tuple[...]
    spec: Spec


def fields_flat(cls: type, prefix: str = "") -> Iterator[FlatField]:
    """Every leaf parameter of ``cls`` with its dotted name (ROS parameter names)."""
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if _is_section(tp):
            yield from fields_flat(tp, prefix + f.name + ".")
        else:
            yield FlatField(prefix + f.name, tp, f.metadata.get("spec", Spec()))


def key_tree(cls: type) -> Dict[str, Any]:
    """The nested key structure of ``cls`` (leaves None): what its YAML section must hold."""
    hints = _hints(cls)
    return {
        f.name: key_tree(hints[f.name]) if _is_section(hints[f.name]) else None
        for f in dataclasses.fields(cls)
    }


def to_dict(obj: Any) -> Dict[str, Any]:
    """A typed config back to a nested plain mapping (tuples as lists), e.g. for a params file."""
    out: Dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        out[f.name] = to_dict(v) if dataclasses.is_dataclass(v) else (list(v) if isinstance(v, tuple) else v)
    return out


def source_of(key: str, files: Sequence[str], node_name: str) -> List[str]:
    """Which of the params ``files`` set the dotted ``key`` for ``node_name`` (for error messages)."""
    found = []
    for f in files:
        try:
            flat = flatten(load_param_file(f, node_name))
        except ConfigError:
            continue
        if key in flat or any(k.startswith(key + ".") for k in flat):
            found.append(str(f))
    return found
