"""Distance on the floor (pure): the end markers' plane positions through the calibration's
homography and the distance advanced, the camera's counterpart of the twin's ``sim/advance``
(the mid-point of the two tips, toward +x, since the first frame in which both were seen).

Without a homography there is no metric plane: nothing is measured (None).
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from .calibration import to_work
from .params import Calibration


def end_positions(points: np.ndarray, calib: Calibration) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """(rear tip, front tip) plane positions (x forward, z up, m) of a frame's 7 image points
    (markers 0 and 6), or None without a homography or when a tip is not seen."""
    if calib.homography is None:
        return None
    ends = np.asarray(points, float).reshape(-1, 2)[[0, -1]]
    if not np.all(np.isfinite(ends)):
        return None
    w = to_work(ends, calib)
    xz = np.c_[w[:, 0], -w[:, 1]]
    return xz[0], xz[1]


class AdvanceMeter:
    """Distance advanced toward +x since the first frame with both tips seen (m); NaN before
    it, and for a frame whose tips are not both seen (no guess)."""

    def __init__(self, calib: Calibration):
        self.calib = calib
        self.start: Optional[float] = None

    @property
    def enabled(self) -> bool:
        return self.calib.homography is not None

    def update(self, points: np.ndarray) -> float:
        ends = end_positions(points, self.calib)
        if ends is None:
            return math.nan
        mid = 0.5 * float(ends[0][0] + ends[1][0])
        if self.start is None:
            self.start = mid
        return mid - self.start
