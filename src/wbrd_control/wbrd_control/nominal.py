"""Nominal rigid-body model per mode: D(x_a) and G(x_a) for g(x_a) = D^-1(x_a) (paper eq. 2, 9, 23).

One source of truth: the chain comes from ``wbrd_common.urdf.make_urdf`` (the URDF the twin
loads), with the controller's own (possibly wrong) masses. Each mode has its own pybullet
DIRECT client with the chain's base fixed at the anchored end:

* mode a (rear pump holds): the body chain, base = link_1, anchored numbering = body numbering;
* mode b (front pump holds): ``make_urdf(reverse=True)``, base = the front link. The
  controller's mode-b numbering is the contract's reset map q_b = reverse_numbering(q_body)
  (reverse order, flip signs): relative rotations about the world +y axis. The reversed
  URDF measures its angles in its OWN frame, whose x axis points along the chain (world -x
  once anchored at the front), so in its convention (positive = next link pitches down
  along the chain) q_urdf = q_body[::-1] = -q_b. Hence D_b(q_b) = D_urdf(-q_b) and
  G_b(q_b) = -G_urdf(-q_b) (the Jacobian of q_urdf = -q_b is -I). Checked against an
  independent potential-energy computation from the front end in tests/control.

Choice: pybullet ``calculateMassMatrix`` (about 2 us per call here) rather than pinocchio (not
installed, +480 MB) or our own CRBA, so the controller and the twin share one dynamics engine.
Gravity G(x_a) is ``calculateInverseDynamics`` with zero rates and accelerations. The
reflected rotor inertia J*N^2 of the gear motors is added to the diagonal of D (the twin adds
it to the link inertia; for a geared joint the diagonal is the standard approximation).
Results are cached for the last pose (the law and the observer ask for the same x_a).
"""
from __future__ import annotations

import os
import tempfile
from typing import Optional, Sequence

import numpy as np

from wbrd_common.config import RobotConfig
from wbrd_common.urdf import make_urdf

MODES = ("a", "b")


class NominalModel:
    """D(q), G(q) of the anchored chain for one mode, q in that mode's anchored numbering."""

    def __init__(self, robot: RobotConfig, mode: str = "a",
                 link_masses: Optional[Sequence[float]] = None, gravity: float = 9.81):
        import pybullet as pb

        if mode not in MODES:
            raise ValueError(f"mode must be 'a' or 'b', got {mode!r}")
        self.mode = mode
        self._pb = pb
        self.cid = pb.connect(pb.DIRECT)
        text = make_urdf(robot, reverse=(mode == "b"), link_masses=link_masses,
                         cups=False, markers=False)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"wbrd_nominal_{mode}_")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            self.body = pb.loadURDF(path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                                    physicsClientId=self.cid)
        finally:
            os.unlink(path)
        pb.setGravity(0, 0, -gravity, physicsClientId=self.cid)
        self.n = pb.getNumJoints(self.body, physicsClientId=self.cid)
        if self.n != 5:
            raise ValueError(f"nominal chain has {self.n} joints, expected 5")
        self.rotor = robot.motor.reflected_inertia
        self.sign = -1.0 if mode == "b" else 1.0
        self._zeros = [0.0] * self.n
        self._last_q: Optional[bytes] = None
        self._D = np.eye(self.n)
        self._G = np.zeros(self.n)

    def _update(self, q) -> None:
        q = np.asarray(q, float)
        key = q.tobytes()
        if key == self._last_q:
            return
        pb = self._pb
        ql = (self.sign * q).tolist()
        D = np.array(pb.calculateMassMatrix(self.body, ql, physicsClientId=self.cid))
        D[np.diag_indices(self.n)] += self.rotor
        self._D = D
        self._G = self.sign * np.array(pb.calculateInverseDynamics(self.body, ql, self._zeros, self._zeros,
                                                                   physicsClientId=self.cid))
        self._last_q = key

    def mass_matrix(self, q) -> np.ndarray:
        """D(q) incl. reflected rotor inertia (kg m^2), anchored numbering of this mode."""
        self._update(q)
        return self._D

    def gravity(self, q) -> np.ndarray:
        """G(q) (N m): the joint torques that hold the chain still against gravity."""
        self._update(q)
        return self._G

    def close(self) -> None:
        try:
            self._pb.disconnect(physicsClientId=self.cid)
        except Exception:  # pragma: no cover - already disconnected
            pass


class ScalarModel:
    """The scalar-gain option: D = b0 I, no gravity (for comparison with D^-1(x_a))."""

    def __init__(self, inertia: float, n: int = 5):
        if not inertia > 0:
            raise ValueError("b0_inertia must be > 0")
        self._D = inertia * np.eye(n)
        self._G = np.zeros(n)

    def mass_matrix(self, q) -> np.ndarray:
        return self._D

    def gravity(self, q) -> np.ndarray:
        return self._G

    def close(self) -> None:
        pass
