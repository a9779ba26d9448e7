"""``wbrd_bag recover DIR`` (alias ``reindex``): make a bag whose recorder was killed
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

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Dict, List, Optional

import yaml
from mcap.writer import Writer

from .bag_reader import Scan, bag_files, bag_info, is_complete, scan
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


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="wbrd_bag", description="bag maintenance: recover/reindex a killed bag, info"
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("recover", "reindex"):
        p = sub.add_parser(name, help="rewrite a killed (unfinished) bag into a complete one")
        p.add_argument("bag", type=Path, help="bag folder")
        p.add_argument("--no-backup", action="store_true", help="do not keep the torn files as <file>.torn")
        p.add_argument("--force", action="store_true", help="rewrite complete files too")
        p.add_argument("--compression", default="zstd", help="zstd | lz4 | none")
    p = sub.add_parser("info", help="topics, counts, time span and custom data of a bag (JSON)")
    p.add_argument("bag", type=Path)
    a = ap.parse_args(argv)
    if not a.bag.exists():
        print(f"wbrd_bag: no such bag: {a.bag}", file=sys.stderr)
        return 2
    try:
        if a.cmd == "info":
            print(json.dumps(bag_info(a.bag)))
            return 0
        out = recover(a.bag, backup=not a.no_backup, force=a.force, compression=a.compression)
    except (OSError, ValueError) as exc:
        print(f"wbrd_bag {a.cmd}: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
