"""wbrd_bag: bag maintenance verbs, no ROS (the work is in :mod:`wbrd_bag.recover` and
:mod:`wbrd_bag.bag_reader`).

    wbrd_bag recover DIR [--no-backup] [--force] [--compression zstd|lz4|none]
    wbrd_bag reindex DIR          (the same as recover, the ros2 bag spelling)
    wbrd_bag info DIR             topics, counts, time span and custom data (one JSON object)

Exit codes: 0 done (the last stdout line is a JSON object), 1 the bag could not be read or
written, 2 no such bag.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional

from .recover import recover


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
            from .bag_reader import bag_info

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
