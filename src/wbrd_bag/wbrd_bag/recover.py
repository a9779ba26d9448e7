"""Recovery of a killed bag (the ``wbrd_bag recover DIR`` verb, alias ``reindex``,
:mod:`wbrd_bag.bag_cli`): make a bag whose recorder was killed
complete again, so that every reader (rosbags, the ``mcap`` library, ``ros2 bag``,
Foxglove) opens it whole. No rclpy.

A recorder killed by SIGKILL (or a power cut) leaves MCAP files without summary and footer
("File end magic is invalid" in rosbags), possibly a torn last chunk, and a
``metadata.yaml`` as of its last flush. For each file that does not end in a valid footer,
recovery scans the records up to the tear (every complete chunk, decompressed), writes them
into a new complete MCAP file (same schemas, channels, QoS metadata, messages and metadata
records, chunked and compressed as configured) and replaces the file; the torn original is
kept beside it as ``<file>.torn`` unless ``--no-backup``. Then ``metadata.yaml`` is written
anew from what the files really hold (counts, times, topics), keeping its ``custom_data``.
A complete bag is left as it is (``--force`` rewrites it anyway).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, List

import yaml
from mcap.writer import Writer

from .bag_reader import Scan, bag_files, is_complete, scan
from .bag_writer import (
    FileInfo,
    TopicInfo,
    bag_metadata,
    compression_type,
    write_metadata_yaml,
)


def rewrite(src: Scan, dest: Path, compression: str = "zstd") -> FileInfo:
    """A complete MCAP file at ``dest`` holding everything in ``src``."""
    info = FileInfo(dest.name)
    with open(dest, "wb") as fh:
        w = Writer(fh, chunk_size=4 * 1024 * 1024, compression=compression_type(compression))
        w.start(profile="ros2", library="wbrd_bag recover")
        sid_map = {0: 0}
        for sid, s in src.schemas.items():
            sid_map[sid] = w.register_schema(s.name, s.encoding, s.data)
        cid_map = {}
        for cid, c in src.channels.items():
            cid_map[cid] = w.register_channel(
                c.topic, c.message_encoding, sid_map.get(c.schema_id, 0), dict(c.metadata)
            )
        for m in sorted(src.messages, key=lambda m: m.log_time):
            w.add_message(
                cid_map[m.channel_id],
                log_time=m.log_time,
                data=m.data,
                publish_time=m.publish_time,
                sequence=m.sequence,
            )
            info.add(m.log_time)
        for md in src.metadata:
            if md.name != "rosbag2":  # written anew below, with the true counts
                w.add_metadata(md.name, dict(md.metadata))
        w.finish()
        fh.flush()
        os.fsync(fh.fileno())
    return info


def _topics(scans: List[Scan]) -> Dict[str, TopicInfo]:
    topics: Dict[str, TopicInfo] = {}
    for s in scans:
        for c in s.channels.values():
            sc = s.schemas.get(c.schema_id)
            t = topics.setdefault(
                c.topic,
                TopicInfo(
                    sc.name if sc else "",
                    c.metadata.get("offered_qos_profiles", ""),
                    c.metadata.get("topic_type_hash", ""),
                ),
            )
            t.count += sum(1 for m in s.messages if m.channel_id == c.id)
    return topics


def recover(folder: Path, backup: bool = True, force: bool = False, compression: str = "zstd") -> dict:
    """Recover a bag folder in place; returns what was done (one entry per file)."""
    folder = Path(folder)
    files = bag_files(folder)
    if not files:
        raise FileNotFoundError(f"no .mcap file in {folder}")
    custom: Dict[str, str] = {}
    meta_path = folder / "metadata.yaml"
    if meta_path.is_file():
        try:
            old = yaml.safe_load(meta_path.read_text()) or {}
            custom = dict(old.get("rosbag2_bagfile_information", {}).get("custom_data") or {})
        except yaml.YAMLError:
            custom = {}
    report, scans, infos = [], [], []
    for path in files:
        complete = is_complete(path)
        s = scan(path)
        scans.append(s)
        if complete and not force:
            info = FileInfo(path.name)
            for m in s.messages:
                info.add(m.log_time)
            infos.append(info)
            report.append({"file": path.name, "action": "kept (complete)", "messages": info.count})
            continue
        tmp = path.with_name(path.name + ".recovering")
        info = rewrite(s, tmp, compression)
        info.path = path.name
        if backup:
            os.replace(path, path.with_name(path.name + ".torn"))
        os.replace(tmp, path)
        infos.append(info)
        report.append(
            {
                "file": path.name,
                "action": "rewritten" + (" (torn tail dropped)" if s.torn else ""),
                "messages": info.count,
            }
        )
    meta = bag_metadata(_topics(scans), infos, custom)
    write_metadata_yaml(folder, meta)
    # every rewritten file also carries the rosbag2 record with the true metadata
    return {
        "bag": str(folder),
        "files": report,
        "message_count": meta["rosbag2_bagfile_information"]["message_count"],
    }
