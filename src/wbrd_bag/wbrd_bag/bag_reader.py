"""Reading a bag written by wbrd_recorder or rosbag2 (MCAP storage), no rclpy; also the
records of a file whose writer was killed (``scan``, up to the tear: what ``recover`` rewrites)."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    data: bytes
    log_time: int  # ns, receive time
    publish_time: int  # ns, send time
    qos: str


MAGIC = b"\x89MCAP0\r\n"


def is_complete(path: Path) -> bool:
    """Whether an MCAP file ends in a footer and the closing magic (what rosbags checks)."""
    size = path.stat().st_size
    if size < 8 + 37:
        return False
    with open(path, "rb") as fh:
        head = fh.read(8)
        fh.seek(-37, 2)
        tail = fh.read(37)
    return head == MAGIC and tail[-8:] == MAGIC and tail[0] == 0x02


@dataclass
class Scan:
    """What the readable part of one MCAP file holds."""

    schemas: Dict[int, Schema]
    channels: Dict[int, Channel]
    messages: List[Message]
    metadata: List[Metadata]
    torn: bool  # the scan ended at a tear (not at the footer)


def scan(path: Path) -> Scan:
    """Every record up to the end or the first broken one (a torn chunk, a cut record)."""
    schemas, channels, messages, metadata = {}, {}, [], []
    torn = False
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    if rec.channel_id in channels:
                        messages.append(rec)
                elif isinstance(rec, Metadata):
                    metadata.append(rec)
        except Exception:  # McapError, EOFError, struct/zstd/lz4 errors on a cut chunk or record
            torn = True
    return Scan(schemas, channels, messages, metadata, torn)


def bag_files(folder: Path) -> List[Path]:
    """The bag's .mcap files in split order (``<name>_0.mcap``, ``_1`` ...)."""

    def index(p: Path) -> Tuple[int, str]:
        tail = p.stem.rsplit("_", 1)[-1]
        return (int(tail) if tail.isdigit() else 1 << 30, p.name)

    return sorted(Path(folder).glob("*.mcap"), key=index)


def mcap_files(bag: Path) -> List[Path]:
    """The bag's .mcap files in order: those metadata.yaml names (if they exist), else every
    ``*.mcap`` of the folder in split order."""
    bag = Path(bag)
    if bag.is_file():
        return [bag]
    meta = bag / "metadata.yaml"
    if meta.is_file():
        info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
        files = [bag / p for p in info.get("relative_file_paths", [])]
        if files and all(f.is_file() for f in files):
            return files
    files = bag_files(bag)
    if not files:
        raise FileNotFoundError(f"no .mcap file in {bag}")
    return files


def metadata(bag: Path) -> dict:
    """``rosbag2_bagfile_information`` of metadata.yaml ({} without one)."""
    meta = Path(bag) / "metadata.yaml"
    if not meta.is_file():
        return {}
    return (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})


def custom_data(bag: Path) -> Dict[str, str]:
    """The bag's ``custom_data`` (recorder: controller, scenario, graph mode, ...)."""
    return dict(metadata(bag).get("custom_data") or {}) if Path(bag).is_dir() else {}


def node_parameters(bag: Path, node: str) -> Optional[dict]:
    """The parameters ``node`` ran with, as the recorder stored them (MCAP metadata record
    ``wbrd_params/<node>``: key ``yaml`` = a ros__parameters file body), or None."""
    for path in mcap_files(bag):
        for md in scan(path).metadata:
            if md.name == f"wbrd_params/{node}":
                return yaml.safe_load(md.metadata["yaml"])
    return None


def bag_info(bag: Path) -> dict:
    """Topics with types and counts, time span, files and custom data (what ``ros2 bag info`` shows)."""
    counts: Dict[str, int] = {}
    types: Dict[str, str] = {}
    t0: Optional[int] = None
    t1: Optional[int] = None
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
        types[m.topic] = m.type
        t0 = m.log_time if t0 is None else min(t0, m.log_time)
        t1 = m.log_time if t1 is None else max(t1, m.log_time)
    return {
        "bag": str(bag),
        "files": [p.name for p in mcap_files(bag)],
        "message_count": sum(counts.values()),
        "duration_s": (t1 - t0) * 1e-9 if t0 is not None and t1 is not None else 0.0,
        "topics": {t: {"type": types[t], "count": c} for t, c in sorted(counts.items())},
        "custom_data": custom_data(bag),
    }


def _scan_unfinished(path: Path, topics: Optional[List[str]]) -> List[BagMessage]:
    """Messages of a file whose writer was killed (no footer/summary), up to the tear."""
    s = scan(path)
    out = []
    for rec in s.messages:
        ch = s.channels[rec.channel_id]
        if topics is None or ch.topic in topics:
            sc = s.schemas.get(ch.schema_id)
            out.append(
                BagMessage(
                    ch.topic,
                    sc.name if sc else "",
                    rec.data,
                    rec.log_time,
                    rec.publish_time,
                    ch.metadata.get("offered_qos_profiles", ""),
                )
            )
    out.sort(key=lambda m: m.log_time)
    return out


def read_messages(bag: Path, topics: Optional[List[str]] = None) -> Iterator[BagMessage]:
    """Messages in log-time order; a bag whose recorder was killed is read up to the tear."""
    for path in mcap_files(bag):
        try:
            with open(path, "rb") as fh:
                reader = make_reader(fh)
                got = [
                    BagMessage(
                        channel.topic,
                        schema.name if schema else "",
                        msg.data,
                        msg.log_time,
                        msg.publish_time,
                        channel.metadata.get("offered_qos_profiles", ""),
                    )
                    for schema, channel, msg in reader.iter_messages(topics=topics, log_time_order=True)
                ]
        except (McapError, EOFError, ValueError, struct.error):
            got = _scan_unfinished(path, topics)
        yield from got


def topic_counts(bag: Path) -> Dict[str, int]:
    counts: Dict[str, int] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    return counts
