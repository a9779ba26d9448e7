"""Thin rclpy helpers shared by every WBRD node (QoS, messages, parameters, diagnostics,
process life cycle). Algorithms never import this module; nodes do.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Optional, Sequence, Tuple

import numpy as np
import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from . import config as cfg
from . import contract, lifeline

_REL = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DUR = {"volatile": DurabilityPolicy.VOLATILE, "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}


def qos_profile(spec: contract.QoSSpec) -> QoSProfile:
    """A contract QoSSpec as an rclpy profile."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=_REL[spec.reliability],
        durability=_DUR[spec.durability],
    )


def qos_spec(profile: QoSProfile) -> contract.QoSSpec:
    """An rclpy profile (e.g. a discovered endpoint's) as a contract QoSSpec."""
    rel = "best_effort" if profile.reliability == ReliabilityPolicy.BEST_EFFORT else "reliable"
    dur = "transient_local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return contract.QoSSpec(rel, dur, max(int(profile.depth or 0), 1))


def qos(topic: str) -> QoSProfile:
    """The contract's publisher (writer) QoS profile for a topic (wbrd_common.contract.TOPICS)."""
    return qos_profile(contract.TOPICS[topic].qos)


def reader_qos(topic: str) -> QoSProfile:
    """The contract's subscriber (reader) QoS profile for a topic."""
    return qos_profile(contract.TOPICS[topic].qos.reader())


def msg_type(topic: str):
    """The message class of a contract topic."""
    pkg, _, name = contract.TOPICS[topic].type.split("/")
    mod = __import__(f"{pkg}.msg", fromlist=[name])
    return getattr(mod, name)


def create_pub(node, topic: str):
    return node.create_publisher(msg_type(topic), topic, qos(topic))


def create_sub(node, topic: str, callback: Callable, raw: bool = False):
    """A subscription with the contract's reader profile (volatile where the writers keep
    history only for the recorder: an acting node never gets an old sample)."""
    return node.create_subscription(msg_type(topic), topic, callback, reader_qos(topic), raw=raw)


# ---------------------------------------------------------------- JointState helpers
def joint_state(stamp, position=None, velocity=None, effort=None):
    """A JointState in body numbering (joint_1..joint_5); None fields stay empty (a None
    stamp too: the caller stamps it at publication)."""
    from sensor_msgs.msg import JointState

    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.name = list(contract.JOINT_NAMES)
    if position is not None:
        msg.position = [float(x) for x in position]
    if velocity is not None:
        msg.velocity = [float(x) for x in velocity]
    if effort is not None:
        msg.effort = [float(x) for x in effort]
    return msg


class ContractError(ValueError):
    """A message that breaks the interface contract."""


def joint_arrays(msg, field: str = "position") -> np.ndarray:
    """One field of a JointState as an array in body numbering; NaN = invalid/missing.

    Reorders by name, so publishers may list joints in any order; unknown or missing
    names are a ContractError (a clear error, not a silent mix-up).
    """
    values = list(getattr(msg, field))
    names = list(msg.name)
    out = np.full(contract.N_JOINTS, np.nan)
    if not values:
        return out
    if len(names) != len(values):
        raise ContractError(f"JointState has {len(names)} names but {len(values)} {field} values")
    for n, v in zip(names, values):
        try:
            out[contract.JOINT_NAMES.index(n)] = v
        except ValueError:
            raise ContractError(f"unknown joint name {n!r}; expected {contract.JOINT_NAMES}") from None
    return out


# ---------------------------------------------------------------- wbrd_interfaces helpers
def _duty_values(duty, limit: float) -> Optional[list]:
    """``duty`` as N_JOINTS Python floats, each finite and within +-``limit``; None if not.

    Plain Python on purpose: these five numbers sit on the measurement -> board path, and
    numpy's per-call overhead on a cold cache (the first calls after a process slept for a
    control period) cost ~0.5 ms per message there (benchmarks/hil_latency.py)."""
    try:
        d = [float(v) for v in duty]
    except (TypeError, ValueError):
        return None
    if len(d) != contract.N_JOINTS or not all(math.isfinite(v) and abs(v) <= limit for v in d):
        return None
    return d


def _as_list(values) -> Any:
    """``values`` as a plain list (an array's elements as Python numbers); a non-iterable
    as it is (for the error message that follows)."""
    if isinstance(values, np.ndarray):
        return values.tolist()
    try:
        return list(values)
    except TypeError:
        return values


def actuation_msg(stamp, duty, pumps, enable: bool = True):
    """wbrd_interfaces/Actuation: signed duty per joint (rounded to counts, half to even as
    numpy's rint; body numbering), pumps (rear, front) as 0/1, enable. ContractError if the
    duty is not N_JOINTS finite values within [-DUTY_MAX, DUTY_MAX] once rounded."""
    from wbrd_interfaces.msg import Actuation

    d = _duty_values(duty, contract.DUTY_MAX + 0.5)
    if d is None:
        raise ContractError(
            f"actuation duty must be {contract.N_JOINTS} finite values in "
            f"[-{contract.DUTY_MAX}, {contract.DUTY_MAX}], got {_as_list(duty)}"
        )
    m = contract.DUTY_MAX
    msg = Actuation()
    msg.header.stamp = stamp
    msg.duty = [max(-m, min(m, int(round(v)))) for v in d]
    msg.rear_pump, msg.front_pump = bool(pumps[contract.PUMP_REAR]), bool(pumps[contract.PUMP_FRONT])
    msg.enable = bool(enable)
    return msg


def actuation_values(msg) -> Tuple[Tuple[float, ...], Tuple[int, int], bool]:
    """(duty as N_JOINTS Python floats, (rear, front) pumps as 0/1, enable); a disabled
    actuation has duty 0. ContractError for a duty outside [-255, 255]. Plain Python: the
    bridge's hot path (see ``_duty_values``)."""
    raw = _as_list(msg.duty)
    d = _duty_values(raw, contract.DUTY_MAX)
    if d is None:
        raise ContractError(f"actuation duty outside [-{contract.DUTY_MAX}, {contract.DUTY_MAX}]: {raw}")
    pumps = (int(bool(msg.rear_pump)), int(bool(msg.front_pump)))
    if not msg.enable:
        d = [0.0] * contract.N_JOINTS
    return tuple(d), pumps, bool(msg.enable)


def actuation_arrays(msg) -> Tuple[np.ndarray, Tuple[int, int], bool]:
    """``actuation_values`` with the duty as a float array."""
    d, pumps, enable = actuation_values(msg)
    return np.asarray(d, dtype=float), pumps, enable


def contact_msg(stamp, on_floor, force, held):
    """wbrd_interfaces/Contact (twin ground truth): per end (rear, front)."""
    from wbrd_interfaces.msg import Contact

    msg = Contact()
    msg.header.stamp = stamp
    msg.rear_on_floor, msg.front_on_floor = bool(on_floor[0]), bool(on_floor[1])
    msg.rear_force, msg.front_force = float(force[0]), float(force[1])
    msg.rear_held, msg.front_held = bool(held[0]), bool(held[1])
    return msg


def stamp_to_sec(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t: float):
    from builtin_interfaces.msg import Time

    sec, nanosec = contract.stamp_parts(t)
    return Time(sec=sec, nanosec=nanosec)


# ---------------------------------------------------------------- Image helpers (no cv_bridge)
# encoding -> (channels, index of R, G, B in a pixel)
_IMAGE_ENCODINGS = {
    "rgb8": (3, [0, 1, 2]),
    "bgr8": (3, [2, 1, 0]),
    "rgba8": (4, [0, 1, 2]),
    "bgra8": (4, [2, 1, 0]),
}


def image_to_rgb(msg) -> np.ndarray:
    """sensor_msgs/Image -> HxWx3 uint8 RGB. ValueError on an encoding or size it cannot read."""
    enc = msg.encoding.lower()
    if enc not in _IMAGE_ENCODINGS:
        raise ValueError(f"unsupported image encoding {msg.encoding!r} (rgb8, bgr8, rgba8, bgra8)")
    ch, order = _IMAGE_ENCODINGS[enc]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h <= 0 or w <= 0 or step < w * ch or len(msg.data) < step * h:
        raise ValueError(f"image {w}x{h} step {step}: {len(msg.data)} bytes do not fit")
    try:  # array.array / bytes: no copy
        buf = np.frombuffer(msg.data, dtype=np.uint8, count=step * h)
    except TypeError:
        buf = np.asarray(msg.data, dtype=np.uint8)[: step * h]
    img = buf.reshape(h, step)[:, : w * ch].reshape(h, w, ch)
    if enc == "rgb8":
        return np.ascontiguousarray(img)
    return np.ascontiguousarray(img[:, :, order])


def rgb_to_image(rgb: np.ndarray, header=None, stamp=None, frame_id: str = ""):
    """HxWx3 uint8 RGB -> sensor_msgs/Image (rgb8) with ``header``, or a new one."""
    from sensor_msgs.msg import Image

    msg = Image()
    if header is not None:
        msg.header = header
    else:
        msg.header.stamp = stamp if stamp is not None else msg.header.stamp
        msg.header.frame_id = frame_id
    msg.height, msg.width = int(rgb.shape[0]), int(rgb.shape[1])
    msg.encoding, msg.is_bigendian = "rgb8", 0
    msg.step = msg.width * 3
    msg.data = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
    return msg


# ---------------------------------------------------------------- parameters
from .ros_params import declare_typed, declared_nested  # noqa: E402,F401  (re-exported)


# ---------------------------------------------------------------- diagnostics
def diagnostic_array(node, level: int, message: str, values: Mapping[str, Any], hw_id: str = ""):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    arr = DiagnosticArray()
    arr.header.stamp = node.get_clock().now().to_msg()
    st = DiagnosticStatus()
    st.level = bytes([level]) if isinstance(level, int) else level
    st.name = f"{node.get_namespace().rstrip('/')}/{node.get_name()}"
    st.message = message
    st.hardware_id = hw_id
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    arr.status = [st]
    return arr


# ---------------------------------------------------------------- life cycle
@dataclass(frozen=True)
class NodeHelp:
    """What a node's ``--help`` prints: its name (= executable), the module docstring's
    summary, and its typed parameter schema (plus the robot schema when ``robot``)."""

    name: str
    doc: Optional[str]
    schema: Optional[type] = None
    robot: bool = True


def help_requested(args: Optional[Sequence[str]] = None) -> bool:
    """``-h`` or ``--help`` among the arguments before ``--ros-args`` (default: sys.argv)."""
    argv = list(sys.argv[1:] if args is None else args)
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    return "-h" in argv or "--help" in argv


def _defaults_text(value: Any) -> str:
    if value is None or value == []:
        return "(no default: must be set)"
    return repr(value) if isinstance(value, str) else str(value)


def help_text(h: NodeHelp) -> str:
    """The ``--help`` text of a node: usage, summary, the params files it reads (in order,
    later wins) and every parameter with its type, default (from those files) and meaning."""
    from .robot_params import RobotParams
    from .typed_config import _array_elem, fields_flat

    config = cfg.config_dir()
    own = contract.NODE_CONFIG.get(h.name)
    files = ([config / "robot.yaml"] if h.robot else []) + ([config / own] if own else [])
    summary = (h.doc or "").strip().split("\n\n")[0].strip()
    defaults = cfg.flatten(cfg.load_node_params(h.name)) if files else {}
    lines = [
        f"usage: {h.name} [-h] [--ros-args [--params-file FILE ...] [-p NAME:=VALUE ...] [-r FROM:=TO ...]]",
        "",
        summary,
        "",
        "Parameters are declared with their defaults from (in order, later wins):",
        *[f"  {f}" for f in files],
        "then every --params-file (sections '/**/<node name>:' or '<node name>:'), then -p NAME:=VALUE.",
        "A missing, unknown, mistyped or out-of-range value exits 2 naming the key and where it",
        f"came from. The graph (ros2_ws/wbrd_graph.sh) starts this node in namespace {contract.NAMESPACE}.",
    ]
    sections = ([("robot parameters", RobotParams)] if h.robot else []) + (
        [(f"{h.name} parameters", h.schema)] if h.schema is not None else []
    )
    for title, schema in sections:
        lines += ["", f"{title}:"]
        for ff in fields_flat(schema):
            elem = _array_elem(ff.type)
            tname = f"{elem.__name__}[]" if elem is not None else getattr(ff.type, "__name__", str(ff.type))
            lines.append(f"  {ff.name} ({tname}, default {_defaults_text(defaults.get(ff.name))})")
            lines.append(f"      {ff.spec.description()}")
    return "\n".join(lines) + "\n"


def spin_node(
    node_factory: Callable[[], Any],
    args: Optional[Sequence[str]] = None,
    executor_factory: Optional[Callable[[Any], Any]] = None,
    run: Optional[Callable[[Any, Any], Optional[int]]] = None,
    node_help: Optional[NodeHelp] = None,
) -> int:
    """Init, build the node, spin until SIGINT/SIGTERM, shut down cleanly; exit code.

    ``run(node, executor)`` replaces the plain ``executor.spin()`` for nodes with their own
    loop (lock-step twin, controller that exits when its gait is done) and returns the exit
    code. ``executor_factory(node)`` chooses the executor (default SingleThreadedExecutor).
    A ConfigError exits 2 with its message. (``with rclpy.init():`` does not work on
    Jazzy, hence try/finally.) ``-h``/``--help`` (before ``--ros-args``) prints ``node_help``'s
    text (:func:`help_text`) and returns 0 before anything starts (no rclpy, no DDS).
    """
    if help_requested(args):
        if node_help is None:
            print(f"usage: {os.path.basename(sys.argv[0] or 'wbrd')} [--ros-args ...]")
        else:
            print(help_text(node_help), end="")
        return 0
    # rclpy's own SIGINT and SIGTERM handlers shut the context down and wake the executor
    # (a Python handler would only run once a blocked spin returns: never, on a dead /clock).
    rclpy.init(args=args)
    lifeline.start()  # the launcher gone (SIGKILL, terminal closed): stop as on Ctrl-C
    node = None
    code = 0
    try:
        node = node_factory()
        executor = executor_factory(node) if executor_factory else rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        if run is None:
            executor.spin()
        else:
            code = run(node, executor) or 0
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except cfg.ConfigError as exc:
        name = node.get_name() if node is not None else os.path.basename(sys.argv[0] or "wbrd")
        print(f"[{name}] configuration error: {exc}", file=sys.stderr, flush=True)
        code = 2
    except Exception:
        # SIGINT/SIGTERM shut the context down while a loop was publishing: a clean stop.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            try:
                close = getattr(node, "close", None)
                if close:
                    close()
                node.destroy_node()
            except Exception:  # pragma: no cover - best effort at shutdown
                pass
        rclpy.try_shutdown()
    return code
