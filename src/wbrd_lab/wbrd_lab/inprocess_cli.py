"""``wbrd_inprocess``: the command of the in-process runner (the run itself:
``wbrd_lab.inprocess``).

Run as the command (``wbrd_inprocess`` / ``python -m wbrd_lab.inprocess_cli``), set before
numpy is imported:

* no cyclic garbage collection: importing numpy, OpenCV, the controller and the vision
  allocates many long-lived objects (~60 young-generation collections, ~50 ms of the
  start-up) and the loop makes no reference cycles (checked: gc.collect() after a run finds
  none); the process ends right after the run (main());
* one OpenBLAS thread unless the caller chose otherwise: the lock-step loop is one thread
  and its matrices are tiny (4x4, 2x2: never split over threads, same results), but idle
  OpenBLAS workers spin after each call (~0.25 s of CPU per walk, taken from a 2-core box).
"""

from __future__ import annotations

import gc
import os
import sys

_COMMAND = __name__ == "__main__" or os.path.basename(sys.argv[0]) == "wbrd_inprocess"
if _COMMAND:
    gc.disable()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402

from wbrd_common import config as cfg  # noqa: E402

from . import inprocess  # noqa: E402


def main(argv=None) -> int:
    """The ``wbrd_inprocess`` command. Run as the command (the console script, or
    ``python -m wbrd_lab.inprocess_cli``) the process ends right after its output is flushed,
    skipping the interpreter's teardown of pybullet / OpenCV / numpy (~0.1 s of a ~1 s run;
    every client is already disconnected and nothing is left to write), unless a profiler or
    tracer (coverage) is installed."""
    code = _main(argv)
    if argv is None and os.path.basename(sys.argv[0]) == "wbrd_inprocess":
        _exit_now(code)
    return code


def _exit_now(code: int) -> None:
    sys.stdout.flush()
    sys.stderr.flush()
    if sys.getprofile() is None and sys.gettrace() is None:  # (profilers, coverage: let them write)
        os._exit(code)
    raise SystemExit(code)


def _main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="wbrd_inprocess",
        description="the in-process runner: controller loop, twin, renderer and vision in one process",
    )
    ap.add_argument("--controller", choices=("hadrc", "pd", "pid"), default="hadrc")
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--scenario", default=None, help="name in config/scenarios/ or a path")
    ap.add_argument("--seed", type=int, default=None)
    ap.add_argument("--measurement", choices=("image", "joint_states"), default=None)
    ap.add_argument("--params-file", action="append", default=[], help="extra controller params file")
    ap.add_argument("--plot", default=None, help="write a PNG of the run here")
    a = ap.parse_args(argv)
    try:
        res = inprocess.run(
            a.controller,
            a.cycles,
            a.scenario,
            seed=a.seed,
            measurement=a.measurement,
            control_files=a.params_file,
            progress=lambda s: print(s, file=sys.stderr),
        )
    except (cfg.ConfigError, ValueError) as exc:
        print(f"wbrd_inprocess: {exc}", file=sys.stderr)
        return 2
    if a.plot:
        inprocess.plot(res, a.plot)
    print(json.dumps(res.summary()))
    return 0 if res.outcome == "done" else 3


if __name__ == "__main__":
    _exit_now(main())
