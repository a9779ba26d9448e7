"""wbrd_report: the paper's figures and a summary table for one recorded run or several
(bag folders or .mcap files), no ROS. What is computed and drawn: :mod:`wbrd_bag.report`.

    wbrd_report BAG [BAG ...] [--out DIR]

With one bag and no ``--out`` the files go into the bag folder (and ``run.png``). The last
stdout line is the JSON summary. Exit codes: 0 written, 1 a bag could not be read, 2 no such
bag.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .report import load_run, plot, report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_report", description=__doc__.splitlines()[0].split(": ", 1)[1])
    ap.add_argument("bags", type=Path, nargs="+", help="bag folders (or .mcap files)")
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: the bag folder with one bag, else ./wbrd_report)",
    )
    a = ap.parse_args(argv)
    for b in a.bags:
        if not b.exists():
            print(f"wbrd_report: no such bag: {b}", file=sys.stderr)
            return 2
    one = len(a.bags) == 1
    out = a.out or ((a.bags[0] if a.bags[0].is_dir() else a.bags[0].parent) if one else Path("wbrd_report"))
    try:
        result = report(a.bags, out)
        if one:
            plot(load_run(a.bags[0]), out / "run.png")
            result = dict(
                result["runs"][0], plot=str(out / "run.png"), figures=result["figures"], html=result["html"]
            )
    except (OSError, ValueError) as exc:
        print(f"wbrd_report: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
