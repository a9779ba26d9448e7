#!/usr/bin/env python3
"""Decoder fuzz speed: the 100 000-stream fuzz of tests/bridge/test_protocol.py (random noise,
valid, corrupted and truncated frames, a sentinel per stream, fed in random chunks) timed
end to end; the test asserts what it decodes, this script how long it takes (it was a timed
assertion, "< 20 s", in the test).

Prints one JSON object as the last stdout line: ``fuzz_s``, ``streams``, ``frames``,
``corrupt``, ``frames_per_s``.

    .venv/bin/python benchmarks/protocol_fuzz.py [--streams 100000]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "bridge"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--streams", type=int, default=100_000)
    a = ap.parse_args()
    from test_protocol import _fuzz  # the test's own generator: one copy of the fuzz

    t0 = time.perf_counter()
    sent, got, corrupt = _fuzz(seed=20240601, n_streams=a.streams)
    elapsed = time.perf_counter() - t0
    if got != sent:
        print("decoder lost or invented frames", file=sys.stderr)
        return 1
    out = {
        "fuzz_s": round(elapsed, 3),
        "streams": a.streams,
        "frames": len(sent),
        "corrupt": corrupt,
        "frames_per_s": round(len(sent) / elapsed),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
