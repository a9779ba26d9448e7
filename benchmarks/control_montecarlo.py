#!/usr/bin/env python3
"""Monte-Carlo evaluation of H-ADRC vs PD vs PID on randomised twins through the camera.

N seeded random plants (config/sim.yaml ``random``: masses x0.7..1.3 per link, Coulomb and
viscous friction x0.5..2.5, backlash 0..1.5 deg and dead zone 0..15 counts per joint,
0..2 torque pulses per phase, camera noise 0.3..0.8 deg), each walked by every controller
with the in-process runner (the job and the figures: wbrd_lab.montecarlo; the run:
wbrd_lab.inprocess: controller loop + pybullet twin + renderer +
vision pipeline, lock-stepped as the graph), plus the nominal plant (config as is).

RMS = sqrt(mean ||x - x*||^2) of the twin's ground truth against the reference (rad);
energy = integral of u^2 dt over the run (duty counts^2 s, the paper's Fig. 12b measure);
a failure = a time-out, a safe stop or a true angle beyond a Table 1 limit.

Prints progress on stderr and one JSON object as the last stdout line: ``rms_<c>`` and
``energy_<c>`` (medians over the plants), ``rms_p90_<c>``, ``energy_p90_<c>``,
``failures_<c>``, ``rms_<c>_nominal``, ``energy_<c>_nominal`` for c in hadrc, pd, pid, and
the ratios ``rms_hadrc_over_pd``, ``rms_hadrc_over_pid``, ``energy_hadrc_over_pd``,
``rms_hadrc_random_over_nominal``, and ``rms_excess_<c>`` = sqrt(median^2 - nominal^2): the
error the random factors add to the nominal one if the two are independent (camera noise and
the nominal twin's own error add roughly so; a controller that tracks the nominal twin
worse has a lower random / nominal ratio for the same excess).
``--scenario NAME`` (config/scenarios/ or a path) is merged under every plant, the nominal
one included (e.g. ``antialiased_camera``). One factor at a time: ``--only camera_noise``
keeps that factor of each random plant (the value it has in the full plant of the same seed)
and pins the others to nominal; ``--without dead_zone,camera_noise`` pins those and keeps
the rest (factors: masses, coulomb, viscous, backlash, dead_zone, camera_noise, pulses).
The JSON also names the scenario (``scenario``) and the factors kept (``factors``);
``--controllers hadrc`` runs a subset (the ratios need the controllers they name).
Usage: benchmarks/control_montecarlo.py [--plants 20] [--cycles 1] [--jobs 1] [--first-seed 1000]
       [--params-file FILE] [--scenario NAME] [--controllers hadrc,pd,pid]
       [--only F[,F..] | --without F[,F..]] [--out DIR] [--baseline DIR|runs.json]
       (DIR gets montecarlo.png and runs.json)
``--baseline`` compares with an earlier run's runs.json on the same twins, twin by twin
(wbrd_lab.paired: the mean per-twin log change and its standard error; a median of 20 twins
moves by several per cent on a fourth-digit gain change, the paired change does not).
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from wbrd_lab.montecarlo import CONTROLLERS, paired, run_job, summarise  # noqa: E402  (installed by scripts/setup.sh)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=20)
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (one pybullet client each)")
    ap.add_argument("--first-seed", type=int, default=1000, help="plants use seeds first..first+N-1")
    ap.add_argument("--params-file", action="append", default=[], help="extra controller params file")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--scenario", default=None, help="twin scenario under every plant (name or path)")
    ap.add_argument(
        "--controllers", default=",".join(CONTROLLERS), help="comma list (the ratios need all three)"
    )
    ap.add_argument(
        "--baseline",
        type=Path,
        default=None,
        help="runs.json (or its --out DIR) of an earlier run on the same twins: per-twin paired change",
    )
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--only", default=None, help="keep only these random factors (comma list)")
    which.add_argument("--without", default=None, help="pin these random factors to nominal")
    a = ap.parse_args(argv)
    from wbrd_sim.randomise import FACTORS, pinned_ranges

    names = [f for f in (a.only or a.without or "").split(",") if f]
    try:  # names an unknown factor: pinned_ranges says which are known
        pinned_ranges(names)
    except ValueError as exc:
        ap.error(str(exc))
    kept = names if a.only else [f for f in FACTORS if f not in names]
    pinned = pinned_ranges(kept)
    ctrls = [c for c in a.controllers.split(",") if c]
    if not ctrls or set(ctrls) - set(CONTROLLERS):
        ap.error(f"--controllers: a comma list of {', '.join(CONTROLLERS)}")
    seeds = [None] + list(range(a.first_seed, a.first_seed + a.plants))  # None = nominal plant
    base_runs = _load_baseline(ap, a.baseline, seeds[1:]) if a.baseline else None
    jobs = [(c, s, a.cycles, tuple(a.params_file), pinned, a.scenario) for s in seeds for c in ctrls]
    runs = []
    with ProcessPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        for i, (ctrl, seed, s) in enumerate(ex.map(run_job, jobs), 1):
            runs.append({"controller": ctrl, "plant": "nominal" if seed is None else seed, **s})
            print(
                f"[montecarlo] {i}/{len(jobs)} {ctrl} plant {runs[-1]['plant']}: {s['outcome']} "
                f"rms={s['rms']:.4f} energy={s['energy_integral']:.4g} ({s['wall_s']:.1f} s)",
                file=sys.stderr,
            )
    out = {"plants": a.plants, "cycles": a.cycles, "scenario": a.scenario or "", "factors": kept}
    summarise(runs, ctrls, out)
    if base_runs is not None:
        try:
            paired(out, runs, base_runs, ctrls, a.baseline, log=lambda m: print(m, file=sys.stderr))
        except ValueError as exc:
            raise SystemExit(f"control_montecarlo.py: {exc}") from None
    if a.out:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "runs.json").write_text(json.dumps(runs, indent=1))
        _plot(runs, a.out / "montecarlo.png", ctrls)
    print(json.dumps(out))
    return 0


def _load_baseline(ap, path: Path, seeds):
    """The run records of ``--baseline`` (a runs.json or the --out DIR holding one); refused
    before anything runs when it shares fewer than two twins with ``seeds``."""
    f = path / "runs.json" if path.is_dir() else path
    try:
        runs = json.loads(f.read_text())
    except (OSError, ValueError) as exc:
        ap.error(f"--baseline {f}: {exc}")
    if not isinstance(runs, list) or not all(isinstance(r, dict) and "plant" in r for r in runs):
        ap.error(f"--baseline {f}: not a runs.json of control_montecarlo.py (a list of run records)")
    shared = {r["plant"] for r in runs} & set(seeds)
    if len(shared) < 2:
        ap.error(
            f"--baseline {f}: {len(shared)} of its twins are in this run (seeds {seeds[0]}..{seeds[-1]}); "
            "use the baseline's --first-seed and --plants"
        )
    return runs


def _plot(runs, path: Path, ctrls=CONTROLLERS) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for k, (key, label) in enumerate(
        (("rms", "RMS ||Delta|| [rad]"), ("energy_integral", "energy [counts^2 s]"))
    ):
        data = [[r[key] for r in runs if r["controller"] == c and r["plant"] != "nominal"] for c in ctrls]
        ax[k].boxplot(data, tick_labels=list(ctrls), whis=(10, 90))
        for i, c in enumerate(ctrls, 1):
            nom = next(r[key] for r in runs if r["controller"] == c and r["plant"] == "nominal")
            ax[k].plot(i, nom, "r*", ms=10, label="nominal plant" if i == 1 else None)
        ax[k].set_ylabel(label)
    ax[0].legend()
    fig.suptitle(
        f"Monte Carlo on {len({r['plant'] for r in runs}) - 1} random twins (camera), whiskers p10-p90"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
