"""The Monte Carlo on random twins, pure of the command line: one job (a controller on a
seeded random twin, or the nominal one, through the in-process runner), the summary of a set
of runs (medians, p90, failures, nominal, excess, ratios) and the paired comparison with a
baseline's runs on the same twins (``paired``). The driver is
``benchmarks/control_montecarlo.py`` (worker pool, progress, plot); its docstring names
every figure."""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .inprocess import run
from .paired import by_seed, paired_log_change

CONTROLLERS = ("hadrc", "pd", "pid")
Job = Tuple[str, Optional[int], int, Tuple[str, ...], Mapping[str, Any], Optional[str]]


def run_job(job: Job):
    """(controller, seed, summary) of one job (controller, seed or None = the nominal twin,
    cycles, controller params files, pinned random ranges, scenario); image measurement."""
    ctrl, seed, cycles, files, pinned, scenario = job
    over: Dict[str, Any] = {"measurement": "image"}
    if seed is not None:
        over.update(seed=seed, random={"enabled": True, "seed": seed, **pinned})
    r = run(ctrl, cycles, scenario=scenario, sim_overrides=over, control_files=files)
    return ctrl, seed, r.summary()


def summarise(runs: Sequence[Mapping[str, Any]], ctrls: Sequence[str], out: Dict[str, Any]) -> Dict[str, Any]:
    """Adds the per-controller figures of ``runs`` (records with ``controller``, ``plant``
    = seed or "nominal", and a run summary) to ``out`` and returns it."""
    for c in ctrls:
        rnd = [r for r in runs if r["controller"] == c and r["plant"] != "nominal"]
        nom = next(r for r in runs if r["controller"] == c and r["plant"] == "nominal")
        rms = np.array([r["rms"] for r in rnd])
        en = np.array([r["energy_integral"] for r in rnd])
        out[f"rms_{c}"] = float(np.median(rms))
        out[f"rms_p90_{c}"] = float(np.percentile(rms, 90))
        out[f"energy_{c}"] = float(np.median(en))
        out[f"energy_p90_{c}"] = float(np.percentile(en, 90))
        out[f"failures_{c}"] = int(sum(1 for r in rnd if r["outcome"] != "done" or r["violations"] > 0))
        out[f"failure_reasons_{c}"] = sorted({r["reason"] for r in rnd if r["outcome"] != "done"})
        out[f"rms_{c}_nominal"] = nom["rms"]
        # the error the random factors add, as an independent source (quadrature)
        out[f"rms_excess_{c}"] = float(np.sqrt(max(out[f"rms_{c}"] ** 2 - nom["rms"] ** 2, 0.0)))
        out[f"energy_{c}_nominal"] = nom["energy_integral"]
    if "hadrc" in ctrls:
        out["rms_hadrc_random_over_nominal"] = out["rms_hadrc"] / out["rms_hadrc_nominal"]
        for base in ("pd", "pid"):
            if base in ctrls:
                out[f"rms_hadrc_over_{base}"] = out["rms_hadrc"] / out[f"rms_{base}"]
        if "pd" in ctrls:
            out["energy_hadrc_over_pd"] = out["energy_hadrc"] / out["energy_pd"]
    return out


def paired(
    out: Dict[str, Any],
    runs: Sequence[Mapping[str, Any]],
    base_runs: List[Any],
    ctrls: Sequence[str],
    path: Any,
    log=print,
) -> None:
    """Per-twin paired change against the baseline (wbrd_lab.paired), per controller the
    baseline has: keys paired_{rms,energy}_{change,se}_<c>, paired_wins_<c> (RMS), paired_n_<c>."""
    for c in ctrls:
        if not by_seed(base_runs, c):
            log(f"[montecarlo] baseline {path} has no {c} runs: no paired figures")
            continue
        for key, name in (("rms", "rms"), ("energy_integral", "energy")):
            try:
                p = paired_log_change(by_seed(base_runs, c, key), by_seed(runs, c, key))
            except ValueError as exc:
                raise ValueError(f"--baseline {path}: {exc}") from None
            out[f"paired_{name}_change_{c}"] = p["change"]
            out[f"paired_{name}_se_{c}"] = p["se"]
            if name == "rms":
                out[f"paired_wins_{c}"] = p["wins"]
                out[f"paired_n_{c}"] = p["n"]
                log(
                    f"[montecarlo] {c} against the baseline, per twin: RMS {100 * p['change']:+.1f} % "
                    f"+- {100 * p['se']:.1f} % (se), lower on {p['wins']}/{p['n']} twins"
                )
