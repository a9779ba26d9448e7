"""Re-vision of a recorded run (pure: the bag is decoded by mcap-ros2-support, no rclpy): the
frames the camera node measured (``camera/compressed``) run through the pipeline again with the
parameters given, and the result compared, frame by frame (same stamp), with the
``joint_states`` the node published during the run.

The node's own sequence is replayed: frames in stamp order, the controller's ``reference``
(the prior of a rebuilt joint) fed in the order the recorder received it, so with the run's
parameters and every frame in the bag (``frames_every: 1``) the angles are the recorded ones
bit for bit. With other parameters the differences per joint say what the change does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterator, List, Tuple

import numpy as np

from .hint import ReferenceHint
from .params import VisionConfig
from .pipeline import MarkerPipeline
from .sources import SourceError, decode_compressed


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _key(msg) -> Tuple[int, int]:
    return (msg.header.stamp.sec, msg.header.stamp.nanosec)


def decode_frame(fmt: str, data) -> np.ndarray:
    """A sensor_msgs/CompressedImage's data -> HxWx3 uint8 RGB (ValueError if undecodable)."""
    try:
        return decode_compressed(fmt, data)
    except SourceError as exc:
        raise ValueError(str(exc)) from exc


def _events(bag: Path, ns: str) -> Iterator[Tuple[int, str, Any]]:
    from mcap_ros2.reader import read_ros2_messages

    from wbrd_bag.bag_reader import mcap_files

    topics = [f"{ns}/camera/compressed", f"{ns}/joint_states", f"{ns}/reference"]
    for path in mcap_files(bag):
        for m in read_ros2_messages(str(path), topics=topics):
            yield m.log_time_ns, m.channel.topic[len(ns) + 1 :], m.ros_msg


@dataclass
class Revision:
    """Recorded vs re-measured angles (rad) on the frames found in the bag, stamp order."""

    stamps: np.ndarray  # (N,) s
    recorded: np.ndarray  # (N, 5)
    again: np.ndarray  # (N, 5)
    frames: int  # camera/compressed messages in the bag
    unmatched: int  # frames without a recorded joint_states of the same stamp
    notes: List[str] = field(default_factory=list)

    def summary(self) -> Dict[str, Any]:
        """Per joint: frames where both are valid, RMS and max |difference| (deg), frames whose
        validity differs; ``identical``: the re-vision equals the recording bit for bit."""
        both = np.isfinite(self.recorded) & np.isfinite(self.again)
        d = np.where(both, np.degrees(self.again - self.recorded), 0.0)
        n = both.sum(axis=0)
        same = np.array_equal(self.recorded, self.again, equal_nan=True)
        return {
            "frames": self.frames,
            "compared": int(len(self.stamps)),
            "unmatched": self.unmatched,
            "identical": bool(same and len(self.stamps) > 0),
            "valid_both": n.tolist(),
            "validity_differs": (np.isfinite(self.recorded) != np.isfinite(self.again)).sum(axis=0).tolist(),
            "rms_diff_deg": [float(np.sqrt(np.sum(d[:, j] ** 2) / n[j])) if n[j] else None for j in range(5)],
            "max_diff_deg": [float(np.abs(d[:, j]).max()) if n[j] else None for j in range(5)],
            "notes": self.notes,
        }


def revise(bag: Path, cfg: VisionConfig, ns: str = "/wbrd", reference_max_age: float = 0.25) -> Revision:
    """Run ``cfg``'s pipeline again on the bag's ``camera/compressed`` frames (see module)."""
    recorded: Dict[Tuple[int, int], np.ndarray] = {}
    frames: List[Tuple[float, Tuple[int, int], str, Any]] = []
    refs: List[Tuple[int, float, np.ndarray, np.ndarray]] = []
    for t_log, name, msg in _events(bag, ns):
        if name == "joint_states":
            recorded.setdefault(_key(msg), np.array(msg.position, float))
        elif name == "camera/compressed":
            frames.append((_stamp(msg), _key(msg), msg.format, msg.data))
        else:
            refs.append((t_log, _stamp(msg), np.array(msg.position, float), np.array(msg.velocity, float)))
    frames.sort(key=lambda f: f[0])
    refs.sort(key=lambda r: r[1])
    pipe = MarkerPipeline(cfg)
    hint = ReferenceHint(reference_max_age)
    stamps, rec, again = [], [], []
    unmatched, r = 0, 0
    seen = set()
    for t, key, fmt, data in frames:
        if key in seen:  # the same frame again (a re-sent measurement): measured once
            continue
        seen.add(key)
        # the references the node had when it measured this frame: those stamped before it
        # (each answers an earlier frame)
        while r < len(refs) and refs[r][1] < t:
            hint.update(refs[r][1], refs[r][2], refs[r][3] if refs[r][3].size == 5 else np.zeros(5))
            r += 1
        m = pipe.process(decode_frame(fmt, data), hint=hint.at(t))
        if key not in recorded:
            unmatched += 1
            continue
        stamps.append(t)
        rec.append(recorded[key])
        again.append(np.asarray(m.angles, float))
    notes = []
    if not frames:
        notes.append(f"no {ns}/camera/compressed in the bag (camera node frames_every 0?)")
    return Revision(
        np.array(stamps),
        np.array(rec).reshape(-1, 5),
        np.array(again).reshape(-1, 5),
        len(frames),
        unmatched,
        notes,
    )
