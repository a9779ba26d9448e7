"""The stall guard (our addition for the real robot; the paper's only time limit is the phase
time-out Ts): a joint whose commanded duty stays at the cap while its measured angle does not
move is jammed (a gearbox, an obstacle, a cable) and must stop long before Ts. Pure (no rclpy).

Per joint: the guard's window opens when ``|duty| >= duty_fraction x duty_cap`` and remembers
the angle; moving ``min_motion_deg`` from it *in the direction pushed* (or the duty dropping
below, or reversing) closes or re-opens the window; a window open for ``time`` s trips, naming
the joint, its duty and how far it moved. The angle is the observer's position estimate where
the loop has one (camera jitter of +-1 deg on a seized joint, seen on the twin through the
camera, kept re-opening a window on raw measurements), else the measurement. Times are the
measurement stamps (the reference clock, as Ts). Invalid (NaN) angles keep the window as it
is (no evidence either way). Thresholds: config/control.yaml
``stall``; ``ControllerLoop`` feeds it the duty it commands and makes the trip a safe stop.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from wbrd_common import contract

from .params import StallParams


class StallGuard:
    def __init__(self, cfg: StallParams, duty_cap: float):
        self.cfg = cfg
        self.threshold = cfg.duty_fraction * float(duty_cap)
        self.min_motion = math.radians(cfg.min_motion_deg)
        n = contract.N_JOINTS
        self.t0 = np.full(n, np.nan)  # window start per joint (NaN: closed)
        self.y0 = np.zeros(n)
        self.sign = np.zeros(n)

    def reset(self) -> None:
        self.t0[:] = np.nan

    def update(self, t: float, duty, y) -> Optional[str]:
        """One measurement: the duty commanded for it (counts, body numbering) and the
        measured angles (rad). Returns the reason of a trip (the first stalled joint), else None."""
        if not self.cfg.enabled:
            return None
        duty = np.asarray(duty, float)
        y = np.asarray(y, float)
        pushing = np.abs(duty) >= self.threshold
        sign = np.sign(duty)
        ok = np.isfinite(y)
        moved = ok & (self.sign * (y - self.y0) >= self.min_motion)
        restart = pushing & ok & (np.isnan(self.t0) | moved | (sign != self.sign))
        self.t0[~pushing] = np.nan
        self.t0[restart] = t
        self.y0[restart] = y[restart]
        self.sign[restart] = sign[restart]
        held = t - self.t0  # NaN where closed
        over = np.nonzero(np.nan_to_num(held, nan=-1.0) >= self.cfg.time)[0]
        if over.size == 0:
            return None
        j = int(over[0])
        moved_deg = math.degrees(self.sign[j] * (y[j] - self.y0[j])) if ok[j] else float("nan")
        return (
            f"stall: {contract.JOINT_NAMES[j]} at duty {duty[j]:+.0f} (>= {self.threshold:.0f} counts) "
            f"for {held[j]:.2f} s moved {moved_deg:.2f} deg < {self.cfg.min_motion_deg:g} deg"
        )
