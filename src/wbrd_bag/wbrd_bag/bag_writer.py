"""A rosbag2-compatible MCAP bag writer (no rclpy): one folder, ``<name>_0.mcap`` plus
``metadata.yaml``, readable by ``ros2 bag info/play`` and Foxglove.

Layout (rosbag2 Jazzy, storage "mcap"): profile ``ros2``; schemas ``pkg/msg/Type`` with
encoding ``ros2msg``; channels with message encoding ``cdr`` and metadata
``offered_qos_profiles`` (YAML) and ``topic_type_hash``; log_time = receive time,
publish_time = send time; a ``rosbag2`` metadata record; chunk indexes + summary.

The Python mcap writer keeps a whole chunk in memory, so :meth:`flush` is called at a
fixed period: a killed recorder loses at most that period; everything before it stays
readable (the file then lacks its summary, which readers rebuild by scanning).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Optional

import yaml
from mcap.writer import CompressionType, Writer

from .schema import message_definition, type_hash

ROS_DISTRO = "jazzy"
_INF_SEC, _INF_NSEC = 9223372036, 854775807


def qos_yaml(reliability: str = "reliable", durability: str = "volatile", depth: int = 10) -> str:
    """``offered_qos_profiles`` as rosbag2 Jazzy writes it (a YAML list of profiles)."""
    inf = {"sec": _INF_SEC, "nsec": _INF_NSEC}
    prof = {"history": "keep_last", "depth": int(depth), "reliability": reliability,
            "durability": durability, "deadline": inf, "lifespan": inf,
            "liveliness": "automatic", "liveliness_lease_duration": inf,
            "avoid_ros_namespace_conventions": False}
    return yaml.safe_dump([prof], sort_keys=False)


@dataclass
class _Topic:
    channel_id: int
    type: str
    qos: str
    hash: str
    count: int = 0


@dataclass
class BagWriter:
    folder: Path
    flush_period: float = 1.0
    compression: bool = True
    _topics: Dict[str, _Topic] = field(default_factory=dict)
    _schemas: Dict[str, int] = field(default_factory=dict)

    def __post_init__(self):
        self.folder = Path(self.folder)
        if self.folder.exists() and any(self.folder.iterdir()):
            raise FileExistsError(f"bag folder {self.folder} exists and is not empty")
        self.folder.mkdir(parents=True, exist_ok=True)
        self.file_name = f"{self.folder.name}_0.mcap"
        self._stream = open(self.folder / self.file_name, "wb")
        self._writer = Writer(self._stream, chunk_size=4 * 1024 * 1024,
                              compression=CompressionType.ZSTD if self.compression else CompressionType.NONE)
        self._writer.start(profile="ros2", library="wbrd_bag (rosbag2-compatible)")
        self._last_flush = time.monotonic()
        self._t0: Optional[int] = None
        self._t1 = 0
        self._count = 0
        self._closed = False

    def add_topic(self, name: str, type_name: str, qos: str) -> None:
        if name in self._topics:
            return
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(type_name, "ros2msg",
                                               message_definition(type_name).encode())
            self._schemas[type_name] = sid
        h = type_hash(type_name) or ""
        cid = self._writer.register_channel(name, "cdr", sid,
                                            {"offered_qos_profiles": qos, "topic_type_hash": h})
        self._topics[name] = _Topic(cid, type_name, qos, h)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: Optional[int] = None) -> None:
        if self._closed:
            raise ValueError("bag is closed")
        t = self._topics[topic]
        self._writer.add_message(t.channel_id, log_time=log_time_ns, data=data,
                                 publish_time=publish_time_ns if publish_time_ns else log_time_ns,
                                 sequence=t.count)
        t.count += 1
        self._count += 1
        self._t0 = log_time_ns if self._t0 is None else min(self._t0, log_time_ns)
        self._t1 = max(self._t1, log_time_ns)
        if time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        self._writer.flush()
        self._stream.flush()
        self._last_flush = time.monotonic()

    def metadata(self) -> dict:
        t0 = self._t0 or 0
        dur = max(0, self._t1 - t0)
        topics = [{"topic_metadata": {"name": n, "type": t.type, "serialization_format": "cdr",
                                      "offered_qos_profiles": t.qos, "type_description_hash": t.hash},
                   "message_count": t.count} for n, t in self._topics.items()]
        return {"rosbag2_bagfile_information": {
            "version": 9, "storage_identifier": "mcap",
            "duration": {"nanoseconds": dur}, "starting_time": {"nanoseconds_since_epoch": t0},
            "message_count": self._count, "topics_with_message_count": topics,
            "compression_format": "", "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name, "starting_time": {"nanoseconds_since_epoch": t0},
                       "duration": {"nanoseconds": dur}, "message_count": self._count}],
            "custom_data": {}, "ros_distro": ROS_DISTRO}}

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        meta = self.metadata()
        self._writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False),
                                              "ros_distro": ROS_DISTRO})
        self._writer.finish()
        self._stream.close()
        with open(self.folder / "metadata.yaml", "w") as fh:
            yaml.safe_dump(meta, fh, sort_keys=False)

    @property
    def message_count(self) -> int:
        return self._count
