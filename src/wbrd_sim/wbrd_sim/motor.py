"""DC gear motor + H-bridge driven by signed PWM duty (paper Algorithm 2), one per joint.

Pure numpy, no pybullet: the plant calls :meth:`MotorBank.torque` once per physics step
with the joint rates and gets the output torques to apply (TORQUE_CONTROL).

Model (output side of the gearbox, per joint; parameters from ``config/robot.yaml motor``).
The electrical part is the project's one motor model, :class:`wbrd_common.motor.DcMotor`
(the controller's duty mapping inverts the same one); this bank adds the plant-side
deviations around it:

* dead-zone: ``|duty| < dead_zone`` gives 0 V (driver/motor static dead band);
* armature voltage ``V = V_s duty / duty_max`` (duty clipped to +-duty_max), current
  ``i = clip((V - ke N omega) / R, +-I_max)``, torque ``eta N kt i`` (``DcMotor``);
* output torque ``tau = eta N kt i - b omega - F_c tanh(omega / omega_s)`` (viscous and
  Coulomb friction at the output; ``coulomb_model: smooth``, the default: pybullet's joint
  motors stay disabled at force 0). Option ``coulomb_model: constraint``: the plant keeps
  pybullet's zero-velocity motor limited to ``F_c`` instead (true stiction) and this
  model leaves the Coulomb term out;
* rotor inertia ``J N^2`` is in the URDF (``make_urdf(rotor_inertia=...)``);
* backlash ``beta`` (rad at the output): the motor side angle ``psi`` leads or lags the
  joint by at most ``beta/2``; while the gap is open no torque is transmitted and the motor
  side turns at its no-load speed ``V/(ke N)`` (its own inertia is small: tau_m ~ 10 ms is
  neglected), so a torque reversal costs the time to cross the gap.

The paper does not give the motor data; the values in robot.yaml are a plausible small
12 V gear motor sized so that the cantilevered chain is held with > 20 % margin below stall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from wbrd_common.motor import DcMotor
from wbrd_common.robot_params import MotorSection


@dataclass
class MotorErrors:
    """Plant-side deviations from the nominal motor (scenario parameters)."""

    friction_scale: float = 1.0  # multiplies Coulomb and viscous friction
    dead_zone: Any = 0.0  # duty counts with no output (scalar or one per joint)
    backlash: Any = 0.0  # rad at the output, total lost motion (scalar or per joint)
    coulomb_scale: float = 1.0  # multiplies the Coulomb friction only (x friction_scale)
    viscous_scale: float = 1.0  # multiplies the viscous friction only (x friction_scale)
    coulomb_model: str = "smooth"  # smooth | constraint
    smooth_speed: float = 0.02  # rad/s, omega_s of the smooth Coulomb model


class MotorBank:
    """The five joint motors (body numbering)."""

    def __init__(self, motor: MotorSection, errors: MotorErrors = MotorErrors(), n: int = 5):
        if errors.coulomb_model not in ("constraint", "smooth"):
            raise ValueError(f"coulomb_model must be constraint|smooth, got {errors.coulomb_model!r}")
        self.dead_zone = np.broadcast_to(np.asarray(errors.dead_zone, float), (n,)).copy()
        self.backlash = np.broadcast_to(np.asarray(errors.backlash, float), (n,)).copy()
        if (
            min(errors.friction_scale, errors.coulomb_scale, errors.viscous_scale) < 0
            or np.any(self.dead_zone < 0)
            or np.any(self.backlash < 0)
        ):
            raise ValueError("friction scales, dead_zone and backlash must be >= 0")
        self.m = motor
        self.e = errors
        self.n = n
        self.coulomb = motor.coulomb_friction * errors.friction_scale * errors.coulomb_scale
        self.viscous = motor.viscous_friction * errors.friction_scale * errors.viscous_scale
        self._half = (self.backlash / 2.0).tolist()
        self._visc = np.broadcast_to(np.asarray(self.viscous, float), (n,)).tolist()
        self._coul = np.broadcast_to(np.asarray(self.coulomb, float), (n,)).tolist()
        self.dc = DcMotor.from_params(motor)
        self.reset()

    def reset(self) -> None:
        # psi - theta in [-beta/2, beta/2]; starts in contact on the + side.
        self.gap = list(self._half)
        self.engaged = [1] * self.n  # +1 / -1: side in contact, 0: gap open
        self.current = [0.0] * self.n

    def voltage(self, duty: Sequence[float]) -> list:
        """Armature voltages: non-finite duty and the dead zone give 0 V, then ``DcMotor``."""
        d = np.asarray(duty, float)
        d = np.where(np.isfinite(d) & (np.abs(d) >= self.dead_zone), d, 0.0)
        return self.dc.voltage(d).tolist()

    def torque(self, volts: Sequence[float], omega: Sequence[float], dt: float) -> list:
        """Output torques (N m) for the armature voltages and joint rates; updates backlash.

        Called once per physics step (1 kHz) with five joints: plain float arithmetic, the
        same formulas as ``DcMotor.current`` (numpy on 5-element arrays costs more than the
        arithmetic itself)."""
        dc = self.dc
        ke, res, ilim, k_t = dc.k_emf, dc.resistance, dc.current_limit, dc.k_torque
        smooth = self.e.smooth_speed if self.e.coulomb_model == "smooth" else 0.0
        visc, coul, halves = self._visc, self._coul, self._half
        out = []
        for j in range(self.n):
            w = float(omega[j])
            v = float(volts[j])
            i = (v - ke * w) / res
            if i > ilim:
                i = ilim
            elif i < -ilim:
                i = -ilim
            fric = -visc[j] * w
            if smooth:
                fric -= coul[j] * math.tanh(w / smooth)
            half = halves[j]
            if half > 0.0:
                eng = self.engaged[j]
                if eng == 0:
                    # gap open: motor side turns at no-load speed relative to the joint.
                    self.gap[j] += (v / ke - w) * dt
                    if self.gap[j] >= half:
                        self.gap[j], eng = half, 1
                    elif self.gap[j] <= -half:
                        self.gap[j], eng = -half, -1
                    self.engaged[j] = eng
                if eng == 0 or k_t * i * eng < 0.0:
                    # gap open, or the torque would pull away from the contact side: it opens.
                    self.engaged[j] = 0
                    i = 0.0
            self.current[j] = i
            out.append(k_t * i + fric)
        return out

    def duty_for_torque(self, tau: Sequence[float], omega: Sequence[float]) -> np.ndarray:
        """Inverse of the nominal model (what a controller's duty mapping computes), clipped."""
        return self.dc.saturate(self.dc.duty_for_torque(np.asarray(tau, float), np.asarray(omega, float)))
