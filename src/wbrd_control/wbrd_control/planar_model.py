"""Pure-numpy planar model of the anchored 6-link chain + DC gear motors (test/benchmark plant).

Independent of pybullet (the nominal model uses pybullet; this plant is derived by hand, so
comparing the two checks both). Mode b: the chain is the reversed one, and the state is in
the contract's mode-b numbering (reset map: reverse order, flip signs), which is MINUS the
chain's own pitch-down angles (see nominal.py), handled by ``sign``. Links k = 0..5 in the anchored numbering; link 0 is fixed
and level at the anchor; joint i sits between link i and link i+1; absolute pitch-down angle
phi_k = sum_{i<k} q_i (contract: positive angle = next link pitches down). In the x-z plane
the unit vector of link k is e_k = (cos phi_k, -sin phi_k) and its centre of mass is at the
middle of its length.

    M(q) qdd + c(q, qd) + G(q) = tau_motor + tau_friction + tau_disturbance

M = sum_k m_k Jc_k^T Jc_k + I_k Jphi_k^T Jphi_k + J_rotor N^2 I, c from the centripetal
accelerations of the centres (Jphi is constant, so the rotational part has no bias).

Motor (quasi-static armature, inductance neglected): i = clip((V d/255 - ke N qd)/R, +-i_max),
tau = eta N kt i. Friction: Coulomb (tanh-smoothed) + viscous. Integrated with semi-implicit
Euler at ``physics_dt`` under a duty held for one control period (sample-and-hold).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from wbrd_common.config import MotorParams, RobotConfig


@dataclass
class PlanarChain:
    lengths: np.ndarray           # 6 link lengths, anchored order
    masses: np.ndarray            # 6 link masses
    height: float                 # link body height (for the rotational inertia)
    rotor: float                  # reflected rotor inertia J N^2
    g: float = 9.81
    sign: float = 1.0             # -1 for mode b: q (contract reset-map numbering) = -q_chain

    def __post_init__(self):
        self.lengths = np.asarray(self.lengths, float)
        self.masses = np.asarray(self.masses, float)
        L, m = self.lengths, self.masses
        self.inertia = m * (L ** 2 + self.height ** 2) / 12.0
        # W[k, j]: lever of link j's direction in the centre of link k (j <= k)
        W = np.zeros((6, 6))
        for k in range(6):
            W[k, :k] = L[:k]
            W[k, k] = L[k] / 2.0
        self.W = W
        # P[j, i] = 1 if phi_j depends on q_i (i < j)
        self.P = np.tril(np.ones((6, 5)), -1)

    @classmethod
    def from_robot(cls, robot: RobotConfig, mode: str = "a", mass_scale=1.0) -> "PlanarChain":
        L = np.asarray(robot.link_lengths, float)
        m = np.asarray(robot.link_masses, float) * np.asarray(mass_scale, float)
        if mode == "b":
            L, m = L[::-1], m[::-1]
        return cls(L, m, robot.link_height, robot.motor.reflected_inertia,
                   sign=-1.0 if mode == "b" else 1.0)

    def phis(self, q):
        return np.concatenate(([0.0], np.cumsum(q)))

    def dynamics(self, q, qd):
        """M(q), bias c(q, qd) + G(q) in this mode's numbering (see ``sign``)."""
        sg = self.sign
        q = sg * np.asarray(q, float)
        qd = sg * np.asarray(qd, float)
        phi = self.phis(q)
        phid = np.concatenate(([0.0], np.cumsum(qd)))
        c, s = np.cos(phi), np.sin(phi)
        # derivative of e_j wrt phi_j: (-sin, -cos)
        ex_p, ez_p = -s, -c
        # Jc[k] (2 x 5): d c_k / d q_i = sum_j W[k, j] * e'_j * P[j, i]
        Ax = self.W * ex_p[None, :]       # (6 links k, 6 dirs j)
        Az = self.W * ez_p[None, :]
        Jx = Ax @ self.P                  # (6, 5)
        Jz = Az @ self.P
        m = self.masses
        M = (Jx.T * m) @ Jx + (Jz.T * m) @ Jz + (self.P.T * self.inertia) @ self.P
        M[np.diag_indices(5)] += self.rotor
        # centripetal acceleration of the centres: -sum_j W[k, j] phid_j^2 e_j
        w2 = phid ** 2
        ax = -(self.W * (c * w2)[None, :]).sum(axis=1)
        az = -(self.W * (-s * w2)[None, :]).sum(axis=1)
        bias = Jx.T @ (m * ax) + Jz.T @ (m * az) + Jz.T @ (m * self.g)
        return M, sg * bias

    def points(self, q):
        """x-z of the 7 joint/tip points (anchor tip first), chain frame (anchor tip at 0,
        x along the chain: world -x in mode b)."""
        phi = self.phis(self.sign * np.asarray(q, float))
        e = np.stack([np.cos(phi), -np.sin(phi)], axis=1)
        return np.vstack([[0.0, 0.0], np.cumsum(self.lengths[:, None] * e, axis=0)])


def motor_torque(motor: MotorParams, duty, qd):
    """Output torque of the gear motor at signed duty and joint rate (quasi-static armature)."""
    v = motor.supply_voltage * np.asarray(duty, float) / motor.duty_max
    i = (v - motor.back_emf_constant * motor.gear_ratio * qd) / motor.resistance
    i = np.clip(i, -motor.current_limit, motor.current_limit)
    return motor.gear_efficiency * motor.gear_ratio * motor.torque_constant * i


@dataclass
class PlanarPlant:
    """Anchored chain + motors + friction + disturbance, sample-and-hold duty."""

    robot: RobotConfig
    mass_scale: float = 1.0
    friction_scale: float = 1.0
    disturbance: Optional[Callable[[float, str], np.ndarray]] = None   # (t, mode) -> torque (anchored)
    physics_dt: float = 1e-3
    mode: str = "a"
    q: np.ndarray = field(default_factory=lambda: np.zeros(5))
    qd: np.ndarray = field(default_factory=lambda: np.zeros(5))
    t: float = 0.0

    def __post_init__(self):
        self.chains = {m: PlanarChain.from_robot(self.robot, m, self.mass_scale) for m in ("a", "b")}
        self.motor = self.robot.motor
        self.coulomb = self.motor.coulomb_friction * self.friction_scale
        self.viscous = self.motor.viscous_friction * self.friction_scale
        self.q = np.asarray(self.q, float).copy()
        self.qd = np.asarray(self.qd, float).copy()

    def switch(self, mode: str) -> None:
        """Re-anchor at the other end: reset map (reverse order, flip signs) of q and qd."""
        if mode != self.mode:
            self.q = -self.q[::-1]
            self.qd = -self.qd[::-1]
            self.mode = mode

    def step(self, duty_anchored, duration: float) -> None:
        """Hold the duty (anchored numbering of the current mode) for ``duration`` s."""
        chain = self.chains[self.mode]
        n = max(1, int(round(duration / self.physics_dt)))
        dt = duration / n
        duty = np.asarray(duty_anchored, float)
        for _ in range(n):
            M, bias = chain.dynamics(self.q, self.qd)
            tau = motor_torque(self.motor, duty, self.qd)
            tau = tau - self.coulomb * np.tanh(self.qd / 0.02) - self.viscous * self.qd
            if self.disturbance is not None:
                tau = tau + self.disturbance(self.t, self.mode)
            qdd = np.linalg.solve(M, tau - bias)
            self.qd = self.qd + dt * qdd
            self.q = self.q + dt * self.qd
            self.t += dt
