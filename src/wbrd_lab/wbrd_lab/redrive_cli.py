"""``wbrd_redrive``: the command of re-drive (the re-drive itself: ``wbrd_lab.redrive``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional, Sequence

from . import redrive


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="wbrd_redrive",
        description="what another gain set (or controller) would have commanded on a recorded run",
    )
    ap.add_argument("bag", type=Path, help="recorded bag folder (twin or hardware)")
    ap.add_argument(
        "--params",
        type=Path,
        action="append",
        default=[],
        help="params file laid over the recorded controller parameters (repeatable)",
    )
    ap.add_argument("--controller", choices=("hadrc", "pd", "pid"), help="another control law")
    ap.add_argument("--out", type=Path, help="new bag folder (default: <bag>_redrive_<controller>)")
    a = ap.parse_args(argv)
    if not a.bag.exists():
        print(f"wbrd_redrive: no such bag: {a.bag}", file=sys.stderr)
        return 2
    for f in a.params:
        if not f.is_file():
            print(f"wbrd_redrive: no such params file: {f}", file=sys.stderr)
            return 2
    try:
        params = redrive.controller_params(a.bag, a.params, a.controller)
        out = a.out or a.bag.with_name(f"{a.bag.name}_redrive_{params.get('controller', 'x')}")
        res = redrive.redrive(a.bag, out, params, label=" ".join(str(f) for f in a.params))
    except (OSError, ValueError, KeyError) as exc:
        print(f"wbrd_redrive: {exc}", file=sys.stderr)
        return 1
    s = res.summary()
    s["bag"] = str(out)
    print(json.dumps(s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
