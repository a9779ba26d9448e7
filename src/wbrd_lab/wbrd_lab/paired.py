"""Paired comparison of two Monte-Carlo runs on the same random twins. Pure (numpy).

A median over 20 random twins moves by several per cent when a gain changes in its fourth
digit (each twin's run is a chaotic function of the controller: a phase ends one tick
earlier, a touch-down search starts or not), so two medians are a poor test of a remedy.
Both runs see the *same* twins (same seeds), so the per-twin change is the measure:

    d_s = ln(x_new,s / x_base,s)   for every seed s in both runs

reported as its mean (``change``; -0.05 = 5 % lower, geometric mean), the standard error of
that mean (``se``: ``change`` within +-2 se is not a measured effect), ``wins`` (twins where
the new run is lower) and ``n``. A log change is symmetric (x2 and /2 are +-0.69) and does not
let one bad twin dominate as a difference of means would.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Iterable, Mapping

import numpy as np


def by_seed(runs: Iterable[Mapping[str, Any]], controller: str, key: str = "rms") -> Dict[int, float]:
    """``{seed: run[key]}`` of one controller's random twins (the nominal plant left out) from
    the run records ``benchmarks/control_montecarlo.py`` writes (``runs.json``)."""
    out: Dict[int, float] = {}
    for r in runs:
        if r.get("controller") == controller and r.get("plant") != "nominal":
            out[int(r["plant"])] = float(r[key])
    return out


def paired_log_change(base: Mapping[int, float], new: Mapping[int, float]) -> Dict[str, float]:
    """Mean per-seed log change from ``base`` to ``new`` over the seeds both have (see the
    module docstring). Raises ValueError when fewer than two seeds are shared or a value is
    not positive and finite (a log change of it means nothing)."""
    seeds = sorted(set(base) & set(new))
    if len(seeds) < 2:
        raise ValueError(
            f"paired comparison needs >= 2 twins in both runs, {len(seeds)} shared "
            f"(base seeds {sorted(base)[:3]}..., new seeds {sorted(new)[:3]}...): run both with "
            "the same --first-seed and --plants"
        )
    b = np.array([base[s] for s in seeds], float)
    x = np.array([new[s] for s in seeds], float)
    bad = [
        s for s, u, v in zip(seeds, b, x) if not (u > 0 and v > 0 and math.isfinite(u) and math.isfinite(v))
    ]
    if bad:
        raise ValueError(f"paired comparison: seeds {bad} have a value <= 0 or not finite")
    d = np.log(x / b)
    return {
        "change": float(d.mean()),
        "se": float(d.std(ddof=1) / math.sqrt(len(d))),
        "wins": int(np.count_nonzero(d < 0)),
        "n": len(d),
    }
