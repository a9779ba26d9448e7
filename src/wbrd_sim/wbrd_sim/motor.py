"""DC gear motor + H-bridge driven by signed PWM duty (paper Algorithm 2), one per joint.

Pure numpy, no pybullet: the plant calls :meth:`MotorBank.torque` once per physics step
with the joint rates and gets the output torques to apply (TORQUE_CONTROL).

Model (output side of the gearbox, per joint; parameters from ``config/robot.yaml motor``,
the same ones the controller's duty mapping ``duty = 255/V (R tau/(eta N kt) + ke N omega)``
inverts):

* dead-zone: ``|duty| < dead_zone`` gives 0 V (driver/motor static dead band);
* armature voltage ``V = V_s duty / duty_max`` (duty clipped to +-duty_max);
* current ``i = clip((V - ke N omega) / R, +-I_max)`` (back-EMF, driver current limit;
  armature inductance neglected: L/R << 1 ms);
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
from typing import Sequence

import numpy as np

from wbrd_common.config import MotorParams


@dataclass
class MotorErrors:
    """Plant-side deviations from the nominal motor (scenario parameters)."""

    friction_scale: float = 1.0      # multiplies Coulomb and viscous friction
    dead_zone: float = 0.0           # duty counts with no output
    backlash: float = 0.0            # rad at the output, total lost motion
    coulomb_model: str = "smooth"    # smooth | constraint
    smooth_speed: float = 0.02       # rad/s, omega_s of the smooth Coulomb model


class MotorBank:
    """The five joint motors (body numbering)."""

    def __init__(self, motor: MotorParams, errors: MotorErrors = MotorErrors(), n: int = 5):
        if errors.coulomb_model not in ("constraint", "smooth"):
            raise ValueError(f"coulomb_model must be constraint|smooth, got {errors.coulomb_model!r}")
        if errors.friction_scale < 0 or errors.dead_zone < 0 or errors.backlash < 0:
            raise ValueError("friction_scale, dead_zone and backlash must be >= 0")
        self.m = motor
        self.e = errors
        self.n = n
        self.coulomb = motor.coulomb_friction * errors.friction_scale
        self.viscous = motor.viscous_friction * errors.friction_scale
        self._k_t = motor.gear_efficiency * motor.gear_ratio * motor.torque_constant
        self._ke_n = motor.back_emf_constant * motor.gear_ratio
        self.reset()

    def reset(self) -> None:
        # psi - theta in [-beta/2, beta/2]; starts in contact on the + side.
        self.gap = [self.e.backlash / 2.0] * self.n
        self.engaged = [1] * self.n        # +1 / -1: side in contact, 0: gap open
        self.current = [0.0] * self.n

    def voltage(self, duty: Sequence[float]) -> list:
        dmax = float(self.m.duty_max)
        dz = self.e.dead_zone
        vs = self.m.supply_voltage
        out = []
        for d in duty:
            d = float(d)
            if not math.isfinite(d) or abs(d) < dz:
                d = 0.0
            d = max(-dmax, min(dmax, d))
            out.append(vs * d / dmax)
        return out

    def torque(self, volts: Sequence[float], omega: Sequence[float], dt: float) -> list:
        """Output torques (N m) for the armature voltages and joint rates; updates backlash."""
        m = self.m
        r, ilim = m.resistance, m.current_limit
        half = self.e.backlash / 2.0
        smooth = self.e.coulomb_model == "smooth"
        out = []
        for j in range(self.n):
            w = omega[j]
            v = volts[j]
            if half > 0.0:
                eng = self.engaged[j]
                if eng == 0:
                    # gap open: motor side turns at no-load speed relative to the joint.
                    self.gap[j] += (v / self._ke_n - w) * dt
                    if self.gap[j] >= half:
                        self.gap[j], eng = half, 1
                    elif self.gap[j] <= -half:
                        self.gap[j], eng = -half, -1
                    self.engaged[j] = eng
                if eng == 0:
                    self.current[j] = 0.0
                    t = -self.viscous * w
                    if smooth:
                        t -= self.coulomb * math.tanh(w / self.e.smooth_speed)
                    out.append(t)
                    continue
            i = (v - self._ke_n * w) / r
            i = ilim if i > ilim else (-ilim if i < -ilim else i)
            tm = self._k_t * i
            if half > 0.0 and tm * self.engaged[j] < 0.0:
                # torque would pull away from the contact side: the gap opens.
                self.engaged[j] = 0
                tm = 0.0
                i = 0.0
            self.current[j] = i
            t = tm - self.viscous * w
            if smooth:
                t -= self.coulomb * math.tanh(w / self.e.smooth_speed)
            out.append(t)
        return out

    def duty_for_torque(self, tau: Sequence[float], omega: Sequence[float]) -> np.ndarray:
        """Inverse of the nominal model (what a controller's duty mapping computes)."""
        m = self.m
        tau = np.asarray(tau, float)
        omega = np.asarray(omega, float)
        d = m.duty_max / m.supply_voltage * (
            m.resistance * tau / (m.gear_efficiency * m.gear_ratio * m.torque_constant)
            + m.back_emf_constant * m.gear_ratio * omega)
        return np.clip(d, -m.duty_max, m.duty_max)
