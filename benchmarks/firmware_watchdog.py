"""The board's watchdog figure: time from the last valid command to PWM off, as the
board's telemetry reports it, for the C firmware in QEMU (lm3s6965evb) and the Python board
core (``wbrd_board_emulator``), each on a real pty (nominal 0.25 s).

Per trial (``tests/firmware/boards.py: watchdog_trip``): re-arm, send one driving command,
then probe every 2 ms with duplicates of it (refused, so they do not feed the watchdog)
until a telemetry frame reports the watchdog tripped with every duty 0; the figure is the
host time from writing the command to reading that frame (it includes the pty both ways,
~0.1-0.5 ms, and the 2 ms probe grain). QEMU runs the guest in host time (no -icount), so
its spread is the host's scheduling.

Prints progress on stderr and, as the LAST line of stdout, one JSON object:
watchdog_ms_{median,min,max}_{qemu,emulator}, trials.

    make -C firmware qemu && .venv/bin/python benchmarks/firmware_watchdog.py [--trials 20]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "firmware"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20, help="watchdog trips per board")
    a = ap.parse_args()

    from boards import Emulator, Link, Qemu, watchdog_trip

    out: dict = {"trials": a.trials}
    for kind, cls in (("qemu", Qemu), ("emulator", Emulator)):
        board = cls(Path(tempfile.mkdtemp(prefix=f"wbrd_wd_{kind}.")))
        try:
            link = Link(board.fd)
            link.read(0.15)
            trips = []
            for k in range(a.trials):
                s, t, before = watchdog_trip(link, 2 * k + 1)
                driven = before and all(b.duty == (50, 0, 0, 0, -50) for b in before)
                if s is None or t is None or t.duty != (0,) * 5 or not driven:
                    raise SystemExit(f"{kind}: trial {k}: no clean watchdog trip ({s}, {t})")
                trips.append(s * 1e3)
            print(f"{kind}: {', '.join(f'{x:.1f}' for x in trips)} ms", file=sys.stderr)
            out[f"watchdog_ms_median_{kind}"] = round(statistics.median(trips), 2)
            out[f"watchdog_ms_min_{kind}"] = round(min(trips), 2)
            out[f"watchdog_ms_max_{kind}"] = round(max(trips), 2)
        finally:
            board.close()
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
