#!/usr/bin/env python3
"""H-ADRC vs PD vs PID on the twin through the whole node graph (camera images -> vision
node -> controller -> twin), each run recorded to MCAP and summarised by wbrd_report.

Complements benchmarks/control_compare.py (pure-Python planar model, 5 seeds): here the
plant is the pybullet twin and the measurement is the camera pipeline, with the gains of
config/control.yaml. RMS is ||x - x*|| of the twin's ground truth against the reference
at the same stamps, over the recorded run (rad); energy = sum of applied duty squared; a
run that does not finish its gait (safe stop) is reported in ``failed``.

The same walks also go through the in-process runner (wbrd_lab.inprocess, one process, no
DDS), whose ranking must agree with the graph's (the graph is the reference).

Prints progress on stderr and one JSON object as the last stdout line:
``rms_hadrc``, ``rms_pd``, ``rms_pid``, ``energy_*``, ``advance_*`` (m), ``failed``,
``rms_inprocess_*``, ``energy_inprocess_*``, ``ranking_graph``, ``ranking_inprocess``
(controllers by RMS, best first) and ``ranking_agrees``.
Usage: benchmarks/twin_compare.py [--cycles 1] [--out DIR]  (DIR gets <controller>.png)
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
from wbrd_bag.report import load_run, plot, summarise  # noqa: E402  (installed by scripts/setup.sh)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    out = {"cycles": a.cycles, "failed": []}
    with tempfile.TemporaryDirectory() as tmp:
        for ctrl in ("hadrc", "pd", "pid"):
            bags = Path(tmp) / ctrl
            print(f"[twin_compare] {ctrl}: walking {a.cycles} cycle(s) through the graph", file=sys.stderr)
            r = subprocess.run(
                [
                    "bash",
                    str(ROOT / "ros2_ws" / "wbrd_graph.sh"),
                    "sim",
                    "--controller",
                    ctrl,
                    "--cycles",
                    str(a.cycles),
                    "--bag-dir",
                    str(bags),
                    "--log-dir",
                    str(Path(tmp) / f"{ctrl}_logs"),
                ],
                capture_output=True,
                text=True,
                timeout=1800,
            )
            if r.returncode != 0:
                out["failed"].append(ctrl)
            (bag,) = list(bags.iterdir())
            run = load_run(bag)
            s = summarise(run)
            out[f"rms_{ctrl}"] = s["rms_error_rad"]
            out[f"energy_{ctrl}"] = s["energy_duty2"]
            out[f"advance_{ctrl}"] = s["advance_m"]
            print(
                f"[twin_compare] {ctrl}: rc={r.returncode} rms={s['rms_error_rad']:.4f} rad "
                f"energy={s['energy_duty2']:.3g} advance={s['advance_m']:.3f} m",
                file=sys.stderr,
            )
            if a.out:
                plot(run, Path(tmp) / f"{ctrl}.png")
                a.out.mkdir(parents=True, exist_ok=True)
                shutil.copy(Path(tmp) / f"{ctrl}.png", a.out / f"{ctrl}.png")
    from wbrd_lab.inprocess import run as run_inprocess

    for ctrl in ("hadrc", "pd", "pid"):
        ip = run_inprocess(ctrl, a.cycles, measurement="image")
        out[f"rms_inprocess_{ctrl}"] = ip.rms
        out[f"energy_inprocess_{ctrl}"] = ip.energy
        print(
            f"[twin_compare] {ctrl} in-process: {ip.outcome} rms={ip.rms:.4f} rad energy={ip.energy:.3g}",
            file=sys.stderr,
        )
    ranked = lambda key: sorted(("hadrc", "pd", "pid"), key=lambda c: out[f"{key}{c}"])  # noqa: E731
    out["ranking_graph"] = ranked("rms_")
    out["ranking_inprocess"] = ranked("rms_inprocess_")
    out["ranking_agrees"] = out["ranking_graph"] == out["ranking_inprocess"]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
