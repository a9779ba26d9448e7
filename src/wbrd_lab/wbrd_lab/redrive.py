"""``wbrd_redrive BAG --params FILE`` (the command: ``wbrd_lab.redrive_cli``): what another gain set (or another controller) would have
commanded on a recorded run. Pure (no rclpy): the bag is decoded and written with the bags'
own ros2msg schemas.

The measurements of the recorded run (``joint_states``, and ``board/state`` for the cups, where the twin
recorded it) are fed, in the order the recorder received them, into the controller core
through the controller node's own loop (``wbrd_control.loop.ControllerLoop`` around a
``WbrdController`` built from the parameters the run's controller had — stored in the bag by
the recorder — with ``--params`` files and ``--controller`` laid over them), fed what the
node was fed: ``tick(t = measurement stamp, y, the last sealed flags and alarms received
before that measurement, steady = receive time)``. Only the measurements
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

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.reader import read_ros2_messages

from wbrd_bag.bag_reader import custom_data, mcap_files, node_parameters
from wbrd_bag.bag_writer import BagWriter, qos_yaml
from wbrd_bag.schema import message_definition
from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_common.config import RobotConfig
from wbrd_control.controller import WbrdController
from wbrd_control.loop import ControllerLoop
from wbrd_control.params import from_mapping, with_missing_keys

JOINTS = tuple(f"joint_{i}" for i in range(1, 6))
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
    rec = node_parameters(bag, "wbrd_controller")
    if rec is not None:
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
    sec, nanosec = contract.stamp_parts(t)
    return {"sec": sec, "nanosec": nanosec}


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
    # the arm step checked the live board (its link, e-stop, vacuum): the recorded run was armed
    # where it started, so re-drive starts as the recording's auto_start did, without an arm
    typed = from_mapping({**params, "require_arm": False}, f"controller parameters of {bag}")
    core = WbrdController(typed, RobotConfig.from_params(params))
    loop = ControllerLoop(core, auto_start=bool(typed.auto_start), exit_when_done=False)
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
    sealed: Optional[Tuple[bool, bool]] = None
    alarm = ""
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
                    flags = ("watchdog", "watchdog"), ("e-stop", "estop"), ("fault", "fault")
                    alarm = ", ".join(n for n, f in flags if getattr(ros, f, False))  # (older bags: absent)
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
                tick = loop.tick(t, y, sealed, alarm, steady=msg.log_time * 1e-9)
                if tick.step is None:  # the step failed: the loop's safe stop (as the node answers)
                    step_mode, reference, estimate = tick.mode, None, None
                else:
                    step_mode, reference, estimate = tick.step.mode, tick.step.reference, tick.step.estimate
                duty = tick.duty
                new[round(t, 6)] = duty
                res.ticks += 1
                lt = msg.log_time + 1  # just after the measurement, as the controller answers
                act = {
                    "header": ros_header(t),
                    "duty": [int(d) for d in duty],
                    "rear_pump": bool(tick.pumps[0]),
                    "front_pump": bool(tick.pumps[1]),
                    "enable": True,
                }
                w.write(
                    topic("actuation", "wbrd_interfaces/msg/Actuation"),
                    enc.encode("wbrd_interfaces/msg/Actuation", act),
                    lt,
                )
                if reference is not None and estimate is not None:
                    x, xb, h = reference
                    w.write(
                        topic("reference", "sensor_msgs/msg/JointState"),
                        enc.encode("sensor_msgs/msg/JointState", _joint_state(t, x, xb, h)),
                        lt,
                    )
                    xa, xhb, rho = estimate
                    w.write(
                        topic("estimate", "sensor_msgs/msg/JointState"),
                        enc.encode("sensor_msgs/msg/JointState", _joint_state(t, xa, xhb, rho)),
                        lt,
                    )
                if step_mode != last_mode:
                    w.write(
                        topic("mode", "std_msgs/msg/String", qos_yaml("reliable", "transient_local", 1)),
                        enc.encode("std_msgs/msg/String", {"data": step_mode}),
                        lt,
                    )
                    last_mode = step_mode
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
    out: Dict[float, List[int]] = {}
    for path in mcap_files(bag):
        for m in read_ros2_messages(str(path), topics=[f"{ns}/actuation"]):
            if m.ros_msg.enable:
                out.setdefault(round(_stamp_s(m.ros_msg), 6), []).append(m.log_time_ns)
    return out or None


def ros_header(t: float) -> dict:
    return {"stamp": _stamp_dict(t), "frame_id": ""}
