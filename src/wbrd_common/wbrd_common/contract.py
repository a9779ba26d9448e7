"""The WBRD interface contract: topic names, types, QoS, joint numbering, units, validity.

Pure data, no rclpy: every node, the recorder and the tests read this module, so the
controller, the twin, the vision node and the bridge agree before they meet.

Conventions (also written in ``config/robot.yaml`` and the README):

* All topics are *relative* names; the graph script runs every node in one namespace
  (:data:`NAMESPACE`). ``/diagnostics`` and ``/clock`` are absolute, as in ROS 2.
* **Body numbering**: ``joint_1 .. joint_5`` from the rear end to the front end on every
  topic, whichever pump holds. The controller converts to the anchored numbering of the
  paper (Table 1: theta_{1,i} <-> theta_{2,6-i}) internally, never on a topic.
* **Sign**: a positive joint angle is a positive rotation of link i+1 relative to link i
  about the URDF joint axis (+y, the robot's left), i.e. the next link pitches down. A
  positive duty drives the angle positive. The vision node reads the same sign.
* **Units**: rad, rad/s, s, N, m. ``Actuation.duty`` is the signed PWM duty in [-255, 255]
  (sign = direction bit of Algorithm 2).
* **One actuation per measurement**: the controller answers every ``joint_states`` message
  with exactly one ``actuation`` (wbrd_interfaces/Actuation: 5 duties, both pumps, enable)
  stamped with the measurement's stamp; the bridge sends one serial frame per actuation and
  the twin applies duties and pumps together.
* **Validity**: NaN in ``JointState.position`` is the only invalid marker.
* The robot walks toward +x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

NAMESPACE = "/wbrd"
N_JOINTS = 5
JOINT_NAMES: Tuple[str, ...] = tuple(f"joint_{i}" for i in range(1, N_JOINTS + 1))
DUTY_MAX = 255
PUMP_REAR, PUMP_FRONT = 0, 1  # index of the rear / front end in (rear, front) pairs


def stamp_parts(t: float) -> Tuple[int, int]:
    """Time ``t`` (s) as builtin_interfaces/Time's (sec, nanosec): 1 ns resolution, nanosec
    in [0, 1e9) (a fraction that rounds up to a whole second carries into sec). The one
    conversion: ``wbrd_common.ros.sec_to_stamp``, the in-process runner and re-drive use it."""
    sec = math.floor(t)
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return int(sec), nsec


def stamp_time(t: float) -> float:
    """``t`` as a node reads it back from its stamp (``sec + nanosec * 1e-9``)."""
    sec, nsec = stamp_parts(t)
    return sec + nsec * 1e-9


# Supervisor states published on `mode` (std_msgs/String, transient local).
SUPERVISOR_STATES = ("idle", "a", "b", "switching", "safe_stop")


@dataclass(frozen=True)
class QoSSpec:
    """A QoS profile as plain data (converted to rclpy by ``wbrd_common.ros.qos``).

    ``durability`` is the publishers' (writers'); ``reader_durability``, where given, the
    subscribers' (None: the same). A transient-local writer with volatile readers keeps its
    last ``depth`` samples for a reader that asks for them (the recorder, which joins the
    graph's DDS matching at its own pace and must not lose the first ticks), while the nodes
    that act on a message (twin, bridge, controller) never get an old one replayed."""

    reliability: str = "reliable"  # reliable | best_effort
    durability: str = "volatile"  # volatile | transient_local
    depth: int = 10
    reader_durability: Optional[str] = None
    reader_depth: Optional[int] = None  # the subscribers' history depth (None: ``depth``)

    def reader(self) -> QoSSpec:
        """The subscribers' profile."""
        return QoSSpec(
            self.reliability, self.reader_durability or self.durability, self.reader_depth or self.depth
        )


# lock-step needs every sample: reliable; history for the recorder: transient-local writers.
# SENSOR keeps 10 s at 20 Hz: on a loaded machine a recorder's reader can match a writer a
# few seconds late (a lost discovery announcement waits for the next one, ~3 s), and the
# run's first ticks must still reach the bag. (Images: 2; the twin waits for the recorder's
# reader on its measurement topic before the first tick.)
SENSOR = QoSSpec("reliable", "transient_local", 200, reader_durability="volatile")
IMAGE = QoSSpec("reliable", "transient_local", 2, reader_durability="volatile")
# State topics: a late subscriber gets the current value (its reader keeps 1), while the
# writer keeps the last 100 changes for a recorder that matches late (it asks for all of them)
LATCHED = QoSSpec("reliable", "transient_local", 100, reader_depth=1)
CLOCK = QoSSpec("reliable", "volatile", 1)


@dataclass(frozen=True)
class Topic:
    name: str
    type: str  # "pkg/msg/Type"
    qos: QoSSpec
    meaning: str


TOPICS: Dict[str, Topic] = {
    t.name: t
    for t in (
        Topic(
            "camera/image_raw",
            "sensor_msgs/msg/Image",
            IMAGE,
            "camera or twin frames (rgb8), stamped at capture",
        ),
        Topic(
            "joint_states",
            "sensor_msgs/msg/JointState",
            SENSOR,
            "measured joint angles joint_1..joint_5 rear to front, rad, NaN = invalid, stamp = capture time",
        ),
        Topic(
            "actuation",
            "wbrd_interfaces/msg/Actuation",
            SENSOR,
            "one per measurement, same stamp: 5 signed duties in [-255, 255], rear and front "
            "pump, enable; one serial frame",
        ),
        Topic(
            "board/state",
            "wbrd_interfaces/msg/BoardState",
            SENSOR,
            "what the board (or the twin standing in for it) applied and senses: duties, pumps, "
            "vacuum kPa + sealed, watchdog / e-stop / fault, frame counters, last sequence, duty cap in force",
        ),
        Topic(
            "estop",
            "std_msgs/msg/Bool",
            SENSOR,
            "e-stop request to the bridge: true latches it (only the safe frame goes out, the board "
            "latches too); cleared only by the bridge's ~/estop_reset service",
        ),
        Topic("mode", "std_msgs/msg/String", LATCHED, "idle | a | b | switching | safe_stop"),
        Topic(
            "reference",
            "sensor_msgs/msg/JointState",
            SENSOR,
            "x* (position), x_b* (velocity), h* (effort), body numbering",
        ),
        Topic(
            "estimate",
            "sensor_msgs/msg/JointState",
            SENSOR,
            "xhat_a (position), xhat_b (velocity), rhohat_0 (effort), body numbering",
        ),
        Topic(
            "sim/contact",
            "wbrd_interfaces/msg/Contact",
            SENSOR,
            "twin ground truth only: per end on-floor, normal force N, pump constraint held",
        ),
        Topic(
            "sim/joint_states",
            "sensor_msgs/msg/JointState",
            SENSOR,
            "twin ground truth: position, velocity, effort = joint torque N m",
        ),
        Topic(
            "sim/advance",
            "std_msgs/msg/Float64",
            SENSOR,
            "twin: distance the robot advanced toward +x since reset, m",
        ),
        Topic(
            "camera/compressed",
            "sensor_msgs/msg/CompressedImage",
            # a recorder that matches late must still get the first frames: 20 kept
            QoSSpec("reliable", "transient_local", 20, reader_durability="volatile"),
            "the frames the camera node measured (every frames_every-th; PNG or JPEG), same stamp "
            "as their joint_states: what a re-vision of the bag reads",
        ),
        Topic(
            "camera/advance",
            "std_msgs/msg/Float64",
            SENSOR,
            "camera with a floor homography: distance the mid-point of the end markers advanced "
            "toward +x since the first frame both were seen, m (NaN: not both seen); one per frame; "
            "the hardware's sim/advance",
        ),
        Topic(
            "camera/overlay",
            "sensor_msgs/msg/Image",
            IMAGE,
            "optional vision overlay (markers, chain, angles)",
        ),
        # health; the writers keep their last statuses for a late reader that asks for them
        # (wbrd_ctl status answers at once), ordinary readers (the recorder, rqt) are volatile
        Topic(
            "/diagnostics",
            "diagnostic_msgs/msg/DiagnosticArray",
            QoSSpec("reliable", "transient_local", 5, reader_durability="volatile"),
            "health",
        ),
        Topic("/clock", "rosgraph_msgs/msg/Clock", CLOCK, "sim time from the twin"),
    )
}

# Which node publishes / subscribes what (node names = config keys = executable names).
# "optional" topics may be absent depending on parameters (e.g. the overlay).
NODE_IO: Dict[str, Dict[str, Tuple[str, ...]]] = {
    "wbrd_controller": {
        "pub": ("actuation", "mode", "reference", "estimate", "/diagnostics"),
        "sub": ("joint_states", "board/state"),
    },
    "wbrd_sim": {
        "pub": (
            "camera/image_raw",
            "joint_states",
            "sim/joint_states",
            "sim/advance",
            "sim/contact",
            "board/state",
            "/clock",
            "/diagnostics",
        ),
        "sub": ("actuation",),
        # camera/image_raw or joint_states, by `measurement`; in HIL (hil.link set) the twin
        # takes serial frames instead of `actuation` and the bridge publishes `board/state`
        "optional": ("camera/image_raw", "joint_states", "actuation", "board/state"),
    },
    "wbrd_camera": {
        "pub": ("joint_states", "camera/advance", "camera/compressed", "camera/overlay", "/diagnostics"),
        "sub": ("camera/image_raw", "reference"),
        # camera/advance with a homography (calibration) only, camera/compressed with frames_every
        "optional": (
            "camera/advance",
            "camera/compressed",
            "camera/overlay",
            "camera/image_raw",
            "reference",
        ),
    },
    "wbrd_bridge": {
        "pub": ("board/state", "/diagnostics"),
        "sub": ("actuation", "estop"),
    },
    "wbrd_recorder": {
        "pub": ("/diagnostics",),
        "sub": (),
    },
}

# Executables per package (unique across packages; names say what they start).
EXECUTABLES: Dict[str, Tuple[str, ...]] = {
    "wbrd_control": ("wbrd_controller",),
    "wbrd_sim": ("wbrd_sim",),
    "wbrd_vision": ("wbrd_camera",),
    "wbrd_bridge": ("wbrd_bridge", "wbrd_board_check"),
    "wbrd_bag": ("wbrd_recorder", "wbrd_player", "wbrd_foxglove"),
}

# The node each executable starts, and the config file holding its section.
NODE_CONFIG: Dict[str, str] = {
    "wbrd_controller": "control.yaml",
    "wbrd_sim": "sim.yaml",
    "wbrd_camera": "vision.yaml",
    "wbrd_bridge": "bridge.yaml",
    "wbrd_bringup": "bridge.yaml",  # the bring-up command's thresholds
    "wbrd_recorder": "recorder.yaml",
    "wbrd_player": "recorder.yaml",
    "wbrd_foxglove": "recorder.yaml",
}


def reverse_numbering(values, flip_sign: bool = True):
    """Body numbering <-> the numbering anchored at the front end (mode b).

    Reverses the joint order and, for angles and rates, flips the sign: the rotation of
    link i relative to link i+1 is minus that of link i+1 relative to link i. Works on the
    last axis of an array; applying it twice is the identity.
    """
    import numpy as np

    v = np.asarray(values, dtype=float)[..., ::-1]
    return -v if flip_sign else v.copy()
