"""The pipeline's hint from the controller's reference (pure; the camera node and the
in-process runner share it): the last reference (x*, x_b*, stamped with the measurement it
answered) moved on by its rate to a later frame's time, x* + x_b* (t_frame - t_ref). Where
the joints are expected is the prior of a joint rebuilt from a hidden marker
(``MarkerPipeline.process(rgb, hint=...)``, ``chain.hint_sigma_deg``)."""

from __future__ import annotations

from typing import Optional

import numpy as np


class ReferenceHint:
    """The controller's last reference, extrapolated to frames at most ``max_age`` s later."""

    def __init__(self, max_age: float):
        self.max_age = float(max_age)
        self.t: Optional[float] = None
        self.x = np.full(5, np.nan)
        self.xb = np.zeros(5)

    @property
    def known(self) -> bool:
        return self.t is not None

    def update(self, t: float, x, xb) -> None:
        """A reference stamped t (s): x* and x_b* (rad, rad/s; a NaN rate counts as 0). An
        older or repeated stamp than the last one is ignored."""
        if self.t is not None and t <= self.t:
            return
        xb = np.asarray(xb, float)
        self.t, self.x, self.xb = float(t), np.asarray(x, float), np.where(np.isfinite(xb), xb, 0.0)

    def at(self, t_frame: float) -> Optional[np.ndarray]:
        """The expected joint angles at t_frame, or None without a reference from before it
        (and no older than ``max_age``)."""
        if self.t is None:
            return None
        dt = float(t_frame) - self.t
        if not 0.0 < dt <= self.max_age:
            return None
        return self.x + self.xb * dt
