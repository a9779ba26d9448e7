#!/usr/bin/env python3
"""Where the H-ADRC's random / nominal RMS ratio goal (<= 1.3) can be met: a frontier.

The control-quality goal (README, "Control quality") asks for H-ADRC's median RMS on the
random twins to be <= 1.3 x its RMS on the nominal twin. The random twins carry camera noise (0.3-0.8 deg), the nominal twin none; the
noise-driven error adds to the nominal error roughly in quadrature, so a controller that
tracks the nominal twin worse meets the ratio more easily. This benchmark walks H-ADRC
settings from the tuned defaults (config/control.yaml) to lower bandwidths, each on the same
N random twins and the nominal twin (through the camera, one gait cycle, as
control_montecarlo.py), and reports for each: the random median, the nominal RMS, their
ratio, the median energy, failures, and the per-twin paired RMS change against the
defaults (wbrd_lab.paired: mean log change +- its standard error).

Settings: ``defaults``; ``bandwidth xS`` (wc and wo of every joint times S); ``joint 3
slower`` and ``joints 1, 5 slower`` (wc 6, wo 11 rad/s on those body joints only).

Prints progress on stderr and one JSON object as the last stdout line: ``settings`` (a list
of {name, rms_random, rms_nominal, ratio, energy, failures, failure_reasons, paired_change,
paired_se}; null where a setting did not run, e.g. the certificate rejected it),
``meeting_ratio`` (the names with ratio <= 1.3 and no failure) and
``least_cost_meeting_ratio`` (the one of those with the lowest paired change, or null).
``--out DIR`` writes DIR/ratio_frontier.png (random median against nominal RMS, the
ratio-1.3 line) and DIR/frontier.json.
Usage: benchmarks/ratio_frontier.py [--plants 20] [--jobs 2] [--first-seed 1000] [--out DIR]
       [--scales 0.9,0.8,0.7,0.6] [--no-joints]
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import List, Optional

import numpy as np

RATIO_GOAL = 1.3
SCALES = (0.9, 0.8, 0.7, 0.6)
SLOW_WC, SLOW_WO = 6.0, 11.0  # rad/s on the slowed joints (``joint 3 slower``, ``joints 1, 5 slower``)


def settings(scales=SCALES, joints=True):
    """[(name, control_changes)] from the defaults of config/control.yaml."""
    from wbrd_lab.inprocess import controller_params

    p, _ = controller_params("hadrc", 1, (), None)
    wc, wo = np.asarray(p.hadrc.wc, float), np.asarray(p.hadrc.wo, float)
    out = [("defaults", {})]
    for s in scales:
        out.append((f"bandwidth x{s:g}", {"hadrc.wc": list(wc * s), "hadrc.wo": list(wo * s)}))
    for name, idx in (("joint 3 slower", [2]), ("joints 1, 5 slower", [0, 4])) if joints else ():
        c, o = wc.copy(), wo.copy()
        c[idx], o[idx] = SLOW_WC, SLOW_WO
        out.append((name, {"hadrc.wc": list(c), "hadrc.wo": list(o)}))
    return out


def one(job):
    from wbrd_lab.inprocess import run

    name, changes, seed = job
    over = {"measurement": "image"}
    if seed is not None:
        over.update(seed=seed, random={"enabled": True, "seed": seed})
    try:
        r = run("hadrc", 1, sim_overrides=over, control_changes=changes)
    except Exception as exc:  # noqa: BLE001 - a setting the certificate rejects is a failure
        return (
            name,
            seed,
            {
                "outcome": "error",
                "reason": str(exc).splitlines()[0],
                "rms": float("nan"),
                "energy_integral": float("nan"),
                "violations": 0,
            },
        )
    return name, seed, r.summary()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (one pybullet client each)")
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument(
        "--scales", default=",".join(f"{s:g}" for s in SCALES), help="bandwidth scales (comma list)"
    )
    ap.add_argument("--no-joints", action="store_true", help="leave out the one-joint settings")
    a = ap.parse_args(argv)
    try:
        scales = [float(v) for v in a.scales.split(",") if v]
    except ValueError:
        ap.error(f"--scales: a comma list of numbers, got {a.scales!r}")
    if not all(0.0 < v <= 2.0 for v in scales):
        ap.error("--scales: each in (0, 2]")
    if a.plants < 2:
        ap.error("--plants must be >= 2 (the paired change needs two twins)")
    from wbrd_lab.paired import paired_log_change

    sets = settings(scales, not a.no_joints)
    twins = list(range(a.first_seed, a.first_seed + a.plants))
    seeds: List[Optional[int]] = [None, *twins]
    jobs = [(n, ch, s) for n, ch in sets for s in seeds]
    res = {}
    with ProcessPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        for i, (name, seed, s) in enumerate(ex.map(one, jobs), 1):
            res[(name, seed)] = s
            print(
                f"[frontier] {i}/{len(jobs)} {name} plant {'nominal' if seed is None else seed}: {s['outcome']} "
                f"rms={s['rms']:.4f}",
                file=sys.stderr,
            )
    rows = []
    base = {s: res[("defaults", s)]["rms"] for s in twins}
    for name, _ in sets:
        rnd = [res[(name, s)] for s in twins]
        fails = sum(1 for r in rnd if r["outcome"] != "done" or r["violations"] > 0)
        row = {
            "name": name,
            "rms_random": float(np.median([r["rms"] for r in rnd])),
            "rms_nominal": float(res[(name, None)]["rms"]),
            "energy": float(np.median([r["energy_integral"] for r in rnd])),
            "failures": fails + int(res[(name, None)]["outcome"] != "done"),
            "failure_reasons": sorted(
                {r["reason"] for r in [*rnd, res[(name, None)]] if r["outcome"] != "done"}
            ),
        }
        row["ratio"] = row["rms_random"] / row["rms_nominal"]
        try:
            p = paired_log_change(base, {s: res[(name, s)]["rms"] for s in twins})
            row["paired_change"], row["paired_se"] = p["change"], p["se"]
        except ValueError:  # a failed run (NaN): no paired figure
            row["paired_change"] = row["paired_se"] = float("nan")
        rows.append(row)
        print(
            f"[frontier] {name:20s} random {row['rms_random']:.4f} nominal {row['rms_nominal']:.4f} "
            f"ratio {row['ratio']:.2f} paired {100 * row['paired_change']:+.1f} +- "
            f"{100 * row['paired_se']:.1f} % failures {row['failures']}",
            file=sys.stderr,
        )
    meeting = [r for r in rows if r["ratio"] <= RATIO_GOAL and r["failures"] == 0]
    least = min(meeting, key=lambda r: r["paired_change"]) if meeting else None
    out = {
        "plants": a.plants,
        # NaN (a setting that did not run) as null: the last line stays strict JSON
        "settings": [
            {k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()} for r in rows
        ],
        "meeting_ratio": [r["name"] for r in meeting],
        "least_cost_meeting_ratio": least["name"] if least else None,
    }
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "frontier.json").write_text(json.dumps(out, indent=1))
        _plot(rows, a.out / "ratio_frontier.png", a.plants)
    print(json.dumps(out))
    return 0


def _plot(rows, path: Path, plants: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    x = np.array([r["rms_nominal"] for r in rows])
    y = np.array([r["rms_random"] for r in rows])
    ok = np.array([r["ratio"] <= RATIO_GOAL and r["failures"] == 0 for r in rows])
    ax.plot(x[~ok], y[~ok], "o", color="tab:red", label="ratio > 1.3")
    ax.plot(x[ok], y[ok], "s", color="tab:green", label="ratio <= 1.3")
    for r, xi, yi in zip(rows, x, y):
        ax.annotate(f" {r['name']} ({100 * r['paired_change']:+.0f} %)", (xi, yi), fontsize=8)
    xs = np.array([0.8 * np.nanmin(x), 1.2 * np.nanmax(x)])
    ax.plot(xs, RATIO_GOAL * xs, "k--", lw=1, label="random = 1.3 x nominal")
    ax.axhline(y[0], color="grey", lw=0.8, ls=":", label="defaults, random median")
    ax.set_xlim(xs[0], xs[1])
    ax.set_ylim(0.9 * min(np.nanmin(y), RATIO_GOAL * xs[0]), 1.1 * np.nanmax(y))
    ax.set_xlabel("RMS on the nominal twin [rad]")
    ax.set_ylabel(f"median RMS on {plants} random twins [rad]")
    ax.set_title("H-ADRC settings: ratio goal against tracking\n(label: per-twin RMS change vs defaults)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
