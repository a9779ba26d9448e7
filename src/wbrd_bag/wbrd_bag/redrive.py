"""``wbrd_redrive BAG --params FILE``: what another gain set (or another controller) would have
commanded on a recorded run. Pure (no rclpy): the bag is decoded and written with the bags'
own ros2msg schemas.

The measurements of the recorded run (``joint_states``, and ``board/state`` for the cups, where the twin
recorded it) are fed, in the order the recorder received them, into the controller core
(``wbrd_control.controller.WbrdController``, built from the parameters the run's controller
had — stored in the bag by the recorder — with ``--params`` files and ``--controller`` laid
over them), exactly as the controller node does: ``step(t = measurement stamp, y, contact =
the last contact received before that measurement, steady = receive time)``, the gait
started on the first valid measurement when ``auto_start`` was set. Only the measurements
the recorded controller answered are fed (those with a recorded, enabled ``actuation`` of the
same stamp logged after them): a measurement the controller never received (e.g. published before
its subscription had matched at start-up) would otherwise shift the whole run; their number
is ``skipped_measurements``. The new bag holds

* the new controller's ``actuation``, ``reference``, ``estimate``, ``mode`` (the names the
  report reads, so ``wbrd_report`` compares it with other runs),
* the recorded ones as ``recorded/actuation``, ``recorded/reference``, ``recorded/estimate``,
  ``recorded/mode``,
* ``redrive/duty_difference`` (sensor_msgs/JointState, ``effort`` = new - recorded duty per
  joint, counts, stamp = the measurement's),
* every other recorded topic unchanged (joint_states, sim/*, board/state, /clock ...).

**Limit: open loop.** The recorded measurements are what the robot did under the RECORDED
commands; the new commands never act on the plant, so the new bag says what a gain change
would have commanded at each recorded state, not how the robot would have moved (no
feedback). With the recorded parameters it must reproduce the recorded commands (the test
checks within 1 duty count); the difference is meaningful only while the two command
histories stay close.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .bag_reader import custom_data, mcap_files, node_parameters
from .bag_writer import BagWriter, qos_yaml
from .schema import message_definition

JOINTS = tuple(f"joint_{i}" for i in range(1, 6))
DUTY_MAX = 255
RENAMED = ("actuation", "reference", "estimate", "mode")


def _merge(base: Dict[str, Any], over: Dict[str, Any]) -> Dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def controller_params(
    bag: Path, params_files: Sequence[Path] = (), controller: Optional[str] = None
) -> Dict[str, Any]:
    """The controller's nested parameters: as recorded in the bag (else config/), then each
    params file's ``/**`` and ``/**/wbrd_controller`` sections, then ``controller``."""
    from wbrd_common import config as cfg

    rec = node_parameters(bag, "wbrd_controller")
    if rec is not None:
        from wbrd_control.params import with_missing_keys

        params, filled = with_missing_keys(next(iter(rec.values()))["ros__parameters"])
        if filled:
            print(
                f"wbrd_redrive: the bag was recorded before {', '.join(filled)} existed: "
                "using the values that reproduce that controller",
                file=sys.stderr,
            )
    else:
        print(
            "wbrd_redrive: the bag holds no controller parameters (recorded before they were stored): "
            "starting from config/",
            file=sys.stderr,
        )
        params = cfg.load_node_params("wbrd_controller")
    for f in params_files:
        doc = yaml.safe_load(Path(f).read_text()) or {}
        for key in ("/**", "wbrd_controller", "/**/wbrd_controller", "/wbrd/wbrd_controller"):
            sec = (doc.get(key) or {}).get("ros__parameters")
            if sec:
                params = _merge(params, sec)
    if controller:
        params = _merge(params, {"controller": controller})
    return params


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _stamp_dict(t: float) -> dict:
    sec = int(np.floor(t))
    return {"sec": sec, "nanosec": int(round((t - sec) * 1e9)) % 1_000_000_000}


def _positions(js) -> np.ndarray:
    out = np.full(5, np.nan)
    for n, v in zip(js.name, js.position):
        if n in JOINTS:
            out[JOINTS.index(n)] = v
    return out


@dataclass
class RedriveResult:
    ticks: int = 0
    compared: int = 0
    max_abs_difference: float = 0.0
    rms_difference: float = 0.0
    over_one_count: int = 0
    skipped: int = 0
    controller: str = ""
    differences: List[np.ndarray] = field(default_factory=list)

    def summary(self) -> dict:
        return {
            "ticks": self.ticks,
            "compared": self.compared,
            "controller": self.controller,
            "max_abs_duty_difference": self.max_abs_difference,
            "rms_duty_difference": self.rms_difference,
            "ticks_over_1_count": self.over_one_count,
            "skipped_measurements": self.skipped,
        }


class _Encoders:
    """CDR encoders per type, from the same schema text the bag carries."""

    def __init__(self):
        self._enc: Dict[str, Any] = {}

    def encode(self, type_name: str, msg: dict) -> bytes:
        from mcap_ros2._dynamic import serialize_dynamic

        if type_name not in self._enc:
            self._enc[type_name] = serialize_dynamic(type_name, message_definition(type_name))[type_name]
        return self._enc[type_name](msg)


def _joint_state(t: float, position=None, velocity=None, effort=None) -> dict:
    f = lambda v: [float(x) for x in v] if v is not None else []
    return {
        "header": {"stamp": _stamp_dict(t), "frame_id": ""},
        "name": list(JOINTS),
        "position": f(position),
        "velocity": f(velocity),
        "effort": f(effort),
    }


def redrive(
    bag: Path, out: Path, params: Dict[str, Any], ns: str = "/wbrd", label: str = ""
) -> RedriveResult:
    """Re-drive ``bag`` into a new bag folder ``out`` (see the module docstring)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from wbrd_common.config import RobotConfig
    from wbrd_control.controller import WbrdController
    from wbrd_control.params import from_mapping

    typed = from_mapping(params, f"controller parameters of {bag}")
    core = WbrdController(typed, RobotConfig.from_params(params))
    auto_start = bool(typed.auto_start)
    started = False
    enc = _Encoders()
    res = RedriveResult(controller=str(getattr(typed.controller, "value", typed.controller)))
    recorded: Dict[float, np.ndarray] = {}
    new: Dict[float, np.ndarray] = {}
    meta = dict(custom_data(bag))
    meta.update(
        {"controller": res.controller, "redrive_of": str(bag), "redrive": label or "re-drive (open loop)"}
    )
    w = BagWriter(out, flush_period=5.0, custom_data=meta)
    w.add_metadata(
        "wbrd_params/wbrd_controller",
        {"yaml": yaml.safe_dump({"/**/wbrd_controller": {"ros__parameters": params}}, sort_keys=True)},
    )

    def topic(name: str, type_name: str, qos: str = "") -> str:
        full = f"{ns}/{name}" if not name.startswith("/") else name
        w.add_topic(full, type_name, qos or qos_yaml())
        return full

    answered = _answered(bag, ns)
    contact: Optional[List[float]] = None
    sealed: Optional[Tuple[bool, bool]] = None
    last_mode = None
    for path in mcap_files(bag):
        with open(path, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for schema, channel, msg, ros in reader.iter_decoded_messages(log_time_order=True):
                name = channel.topic[len(ns) + 1 :] if channel.topic.startswith(ns + "/") else channel.topic
                qos = channel.metadata.get("offered_qos_profiles", "")
                assert schema is not None  # decoded messages carry their schema
                if name in RENAMED:
                    w.write(
                        topic(f"recorded/{name}", schema.name, qos), msg.data, msg.log_time, msg.publish_time
                    )
                    if name == "actuation":
                        recorded[round(_stamp_s(ros), 6)] = np.array(
                            ros.duty if ros.enable else [0] * 5, float
                        )
                    continue
                w.write(topic(name, schema.name, qos), msg.data, msg.log_time, msg.publish_time)
                if name == "board/state":
                    # the controller node's view of the cups: the board's sealed flags
                    sealed = (bool(ros.rear_sealed), bool(ros.front_sealed))
                    contact = [float(sealed[0]), float(sealed[1])]
                    continue
                if name != "joint_states":
                    continue
                t = _stamp_s(ros)
                y = _positions(ros)
                if round(t, 6) in new:
                    res.skipped += 1  # a re-sent measurement: the node answered it from its cache
                    continue
                if answered is not None and not any(
                    lt >= msg.log_time for lt in answered.get(round(t, 6), ())
                ):
                    res.skipped += 1  # the recorded controller never saw it (lost before matching)
                    continue
                if auto_start and not started and np.all(np.isfinite(y)):
                    started = core.start_gait() is None
                if sealed is not None:
                    core.sup.check_anchor(t, sealed)  # as the controller node does
                step = core.step(t, y, contact, steady=msg.log_time * 1e-9)
                duty = np.clip(np.rint(step.duty), -DUTY_MAX, DUTY_MAX)
                new[round(t, 6)] = duty
                res.ticks += 1
                lt = msg.log_time + 1  # just after the measurement, as the controller answers
                act = {
                    "header": ros_header(t),
                    "duty": [int(d) for d in duty],
                    "rear_pump": bool(step.pumps[0]),
                    "front_pump": bool(step.pumps[1]),
                    "enable": True,
                }
                w.write(
                    topic("actuation", "wbrd_interfaces/msg/Actuation"),
                    enc.encode("wbrd_interfaces/msg/Actuation", act),
                    lt,
                )
                x, xb, h = step.reference
                w.write(
                    topic("reference", "sensor_msgs/msg/JointState"),
                    enc.encode("sensor_msgs/msg/JointState", _joint_state(t, x, xb, h)),
                    lt,
                )
                xa, xhb, rho = step.estimate
                w.write(
                    topic("estimate", "sensor_msgs/msg/JointState"),
                    enc.encode("sensor_msgs/msg/JointState", _joint_state(t, xa, xhb, rho)),
                    lt,
                )
                if step.mode != last_mode:
                    w.write(
                        topic("mode", "std_msgs/msg/String", qos_yaml("reliable", "transient_local", 1)),
                        enc.encode("std_msgs/msg/String", {"data": step.mode}),
                        lt,
                    )
                    last_mode = step.mode
    # the difference, once both sides are known (the recorded actuation follows its measurement)
    for t in sorted(new):
        if t in recorded:
            d = new[t] - recorded[t]
            res.differences.append(d)
            w.write(
                topic("redrive/duty_difference", "sensor_msgs/msg/JointState"),
                enc.encode("sensor_msgs/msg/JointState", _joint_state(t, effort=d)),
                int(t * 1e9),
            )
    getattr(core, "close", lambda: None)()
    w.close()
    if res.differences:
        D = np.abs(np.array(res.differences))
        res.compared = len(D)
        res.max_abs_difference = float(D.max())
        res.rms_difference = float(np.sqrt(np.mean(D**2)))
        res.over_one_count = int(np.sum(np.any(D > 1, axis=1)))
    return res


def _answered(bag: Path, ns: str) -> Optional[Dict[float, List[int]]]:
    """Recorded answers by stamp -> their log times (None: the bag has no actuation). Only
    enabled actuations answer a measurement; a disabled one carries pumps only (start-up,
    service replies) and is stamped with the time it was sent."""
    from mcap_ros2.reader import read_ros2_messages

    out: Dict[float, List[int]] = {}
    for path in mcap_files(bag):
        for m in read_ros2_messages(str(path), topics=[f"{ns}/actuation"]):
            if m.ros_msg.enable:
                out.setdefault(round(_stamp_s(m.ros_msg), 6), []).append(m.log_time_ns)
    return out or None


def ros_header(t: float) -> dict:
    return {"stamp": _stamp_dict(t), "frame_id": ""}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_redrive", description=__doc__.splitlines()[0].strip("`"))
    ap.add_argument("bag", type=Path, help="recorded bag folder (twin or hardware)")
    ap.add_argument(
        "--params",
        type=Path,
        action="append",
        default=[],
        help="params file laid over the recorded controller parameters (repeatable)",
    )
    ap.add_argument("--controller", choices=("hadrc", "pd", "pid"), help="another control law")
    ap.add_argument("--out", type=Path, help="new bag folder (default: <bag>_redrive_<controller>)")
    a = ap.parse_args(argv)
    if not a.bag.exists():
        print(f"wbrd_redrive: no such bag: {a.bag}", file=sys.stderr)
        return 2
    for f in a.params:
        if not f.is_file():
            print(f"wbrd_redrive: no such params file: {f}", file=sys.stderr)
            return 2
    try:
        params = controller_params(a.bag, a.params, a.controller)
        out = a.out or a.bag.with_name(f"{a.bag.name}_redrive_{params.get('controller', 'x')}")
        res = redrive(a.bag, out, params, label=" ".join(str(f) for f in a.params))
    except (OSError, ValueError, KeyError) as exc:
        print(f"wbrd_redrive: {exc}", file=sys.stderr)
        return 1
    s = res.summary()
    s["bag"] = str(out)
    print(json.dumps(s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
