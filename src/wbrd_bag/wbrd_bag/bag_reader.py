"""Reading a bag written by wbrd_recorder or rosbag2 (MCAP storage), no rclpy."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterator, List, Optional

import yaml
import struct

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    data: bytes
    log_time: int       # ns, receive time
    publish_time: int   # ns, send time
    qos: str


def mcap_files(bag: Path) -> List[Path]:
    bag = Path(bag)
    if bag.is_file():
        return [bag]
    meta = bag / "metadata.yaml"
    if meta.is_file():
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return [bag / p for p in info["relative_file_paths"]]
    files = sorted(bag.glob("*.mcap"))  # a recorder that was killed left no metadata.yaml
    if not files:
        raise FileNotFoundError(f"no .mcap file in {bag}")
    return files


def _scan_unfinished(path: Path, topics: Optional[List[str]]) -> List[BagMessage]:
    """Records of a file whose writer was killed (no footer/summary): scan to the tear."""
    schemas, channels, out = {}, {}, []
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    ch = channels[rec.channel_id]
                    if topics is None or ch.topic in topics:
                        sc = schemas.get(ch.schema_id)
                        out.append(BagMessage(ch.topic, sc.name if sc else "", rec.data, rec.log_time,
                                              rec.publish_time, ch.metadata.get("offered_qos_profiles", "")))
        except (McapError, EOFError, ValueError, KeyError):
            pass  # the torn tail of the last chunk
    out.sort(key=lambda m: m.log_time)
    return out


def read_messages(bag: Path, topics: Optional[List[str]] = None) -> Iterator[BagMessage]:
    """Messages in log-time order; a bag whose recorder was killed is read up to the tear."""
    for path in mcap_files(bag):
        try:
            with open(path, "rb") as fh:
                reader = make_reader(fh)
                got = [BagMessage(channel.topic, schema.name if schema else "", msg.data, msg.log_time,
                                  msg.publish_time, channel.metadata.get("offered_qos_profiles", ""))
                       for schema, channel, msg in reader.iter_messages(topics=topics, log_time_order=True)]
        except (McapError, EOFError, ValueError, struct.error):
            got = _scan_unfinished(path, topics)
        yield from got


def topic_counts(bag: Path) -> Dict[str, int]:
    counts: Dict[str, int] = {}
    for m in read_messages(bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
    return counts
