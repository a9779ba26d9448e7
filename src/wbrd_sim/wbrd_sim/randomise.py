"""Randomised plants for Monte Carlo (``wbrd_sim`` section ``random``). Pure (numpy).

``draw_errors(random_cfg, errors_cfg)`` returns the ``errors`` overrides of one plant drawn
uniformly from the ranges with ``random.seed``: link masses (per link), Coulomb and viscous
friction scales (independent), backlash and dead zone per joint, camera noise in
degrees-equivalent, and ``pulses_per_phase`` phase-relative torque pulses appended to
``errors.pulses`` (random joint and sign). The same seed gives the same plant, so the graph
(sim_node builds its Plant through the same path) and the in-process runner agree.

``pinned_ranges(keep)`` turns the other factors off for a one-factor-at-a-time study
(``benchmarks/control_montecarlo.py --only / --without``): their ranges become the nominal
value [v, v]. Every draw still consumes the random stream as before, so a kept factor takes
exactly the value it has in the full random plant of the same seed.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Dict, Iterable

import numpy as np

from wbrd_common.config import merge
from wbrd_common.typed_config import build, to_dict

from .params import ErrorParams, SimParams

#: factor name -> (``random`` keys it covers, their nominal range)
FACTORS: Dict[str, Dict[str, list]] = {
    "masses": {"mass_scale": [1.0, 1.0]},
    "coulomb": {"coulomb_scale": [1.0, 1.0]},
    "viscous": {"viscous_scale": [1.0, 1.0]},
    "backlash": {"backlash_deg": [0.0, 0.0]},
    "dead_zone": {"dead_zone": [0.0, 0.0]},
    "camera_noise": {"camera_noise_deg": [0.0, 0.0]},
    "pulses": {"pulses_per_phase": [0, 0]},
}


def _u(rng: np.random.Generator, rng_range, n=None):
    lo, hi = float(rng_range[0]), float(rng_range[1])
    if hi < lo:
        raise ValueError(f"random: range [{lo}, {hi}] has lo > hi")
    return rng.uniform(lo, hi, n) if n else float(rng.uniform(lo, hi))


def draw_errors(r, errors) -> Dict[str, Any]:
    """One plant's ``errors`` section values (see the module docstring)."""
    rng = np.random.default_rng([int(r.seed), 0x57B2D])
    out: Dict[str, Any] = {
        "mass_scale": [float(v) for v in _u(rng, r.mass_scale, 6)],
        "coulomb_scale": _u(rng, r.coulomb_scale),
        "viscous_scale": _u(rng, r.viscous_scale),
        "joint_backlash_deg": [float(v) for v in _u(rng, r.backlash_deg, 5)],
        "joint_dead_zone": [float(v) for v in _u(rng, r.dead_zone, 5)],
        "camera_noise_deg": _u(rng, r.camera_noise_deg),
    }
    lo, hi = int(r.pulses_per_phase[0]), int(r.pulses_per_phase[1])
    n = int(rng.integers(lo, hi + 1)) if hi >= lo else 0
    entries = [errors.pulses.strip()] if errors.pulses.strip() else []
    for _ in range(n):
        j = int(rng.integers(1, 6))
        tau = _u(rng, r.pulse_torque) * (1.0 if rng.random() < 0.5 else -1.0)
        entries.append(f"{j} {tau:.4f} {_u(rng, r.pulse_start):.4f} {_u(rng, r.pulse_duration):.4f} phase")
    out["pulses"] = "; ".join(entries)
    return out


def pinned_ranges(keep: Iterable[str]) -> Dict[str, list]:
    """``random`` overrides that pin every factor not in ``keep`` to its nominal value (see
    the module docstring); unknown names raise ValueError naming the known ones."""
    keep = set(keep)
    unknown = keep - set(FACTORS)
    if unknown:
        raise ValueError(f"unknown random factor(s) {sorted(unknown)}; known: {sorted(FACTORS)}")
    out: Dict[str, list] = {}
    for name, ranges in FACTORS.items():
        if name not in keep:
            out.update(ranges)
    return out


def randomised(sim: SimParams) -> SimParams:
    """``sim`` with its ``errors`` section drawn from the ``random`` ranges (``draw_errors``),
    validated as the file's section is."""
    drawn = merge(to_dict(sim.errors), draw_errors(sim.random, sim.errors))
    errors = build(ErrorParams, drawn, "wbrd_sim (randomised errors)", prefix="errors.")
    return dataclasses.replace(sim, errors=errors)
