"""Small synthetic bags for the bag, replay and report tests (CDR from the bags' own schemas)."""

from pathlib import Path

import numpy as np
from wbrd_lab.redrive import _Encoders, _joint_state

from wbrd_bag.bag_writer import BagWriter, qos_yaml

ENC = _Encoders()
T0 = 1_000_000_000


def joint_state_raw(k: int, t: float = None) -> bytes:
    """Measurement k: position = 0.01 k on every joint, stamp 0.05 k s."""
    return ENC.encode(
        "sensor_msgs/msg/JointState",
        _joint_state(0.05 * k if t is None else t, position=np.full(5, 0.01 * k)),
    )


def gait_like_bag(folder: Path, n: int = 40, topics=("joint_states",), period: float = 0.05) -> Path:
    """``n`` JointState messages per topic at 1/period Hz (log time = T0 + k period)."""
    bag = BagWriter(folder)
    for t in topics:
        bag.add_topic(f"/wbrd/{t}", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(n):
        for j, t in enumerate(topics):
            bag.write(f"/wbrd/{t}", joint_state_raw(k), T0 + int(k * period * 1e9) + j)
    bag.close()
    return folder


def index_of(position0: float) -> int:
    return int(round(position0 / 0.01))
