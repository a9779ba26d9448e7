"""The one DC gear motor model (pure numpy), used by the controller's duty map, the twin's
motor bank and the planar test plant.

Per joint, output side of the gearbox, parameters from ``config/robot.yaml`` ``motor``
(:class:`wbrd_common.robot_params.MotorSection`); armature inductance neglected (L/R << 1 ms):

* voltage from signed duty (paper Algorithm 2): ``V = V_s clip(d, +-d_max) / d_max``;
* armature current with back-EMF and the driver's current limit:
  ``i = clip((V - ke N omega) / R, +-I_max)``;
* output torque ``tau = eta N kt i``;
* inverse (the controller's duty mapping, below the current limit):
  ``d = d_max / V_s (R tau / (eta N kt) + ke N omega)``.

Friction, dead zone and backlash are plant-side deviations (``wbrd_sim.motor.MotorBank``
adds them around this model); the controller only knows the nominal motor.
Every function takes scalars or numpy arrays (element-wise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robot_params import MotorSection


@dataclass(frozen=True)
class DcMotor:
    """Constants of the nominal motor model, precomputed once from :class:`MotorSection`."""

    resistance: float  # R, ohm
    current_limit: float  # I_max, A
    k_torque: float  # eta N kt: output torque per armature ampere, N m / A
    k_emf: float  # ke N: back-EMF per output rad/s, V s / rad
    volts_per_duty: float  # V_s / d_max, V per duty count
    duty_max: float  # d_max (the contract's PWM resolution)

    @classmethod
    def from_params(cls, m: MotorSection) -> DcMotor:
        return cls(
            float(m.resistance),
            float(m.current_limit),
            m.gear_efficiency * m.gear_ratio * m.torque_constant,
            m.back_emf_constant * m.gear_ratio,
            m.supply_voltage / m.duty_max,
            float(m.duty_max),
        )

    def saturate(self, duty):
        """Duty clipped to +-d_max (the H-bridge's range)."""
        return np.minimum(np.maximum(duty, -self.duty_max), self.duty_max)

    def voltage(self, duty):
        """Armature voltage for a signed duty (clipped to +-d_max)."""
        return self.volts_per_duty * self.saturate(duty)

    def current(self, volts, omega):
        """Armature current (A): back-EMF at output rate ``omega``, driver current limit."""
        i = (volts - self.k_emf * omega) / self.resistance
        return np.minimum(np.maximum(i, -self.current_limit), self.current_limit)

    def torque(self, volts, omega):
        """Output torque (N m) at armature voltage ``volts`` and output rate ``omega``:
        ``k_torque * current(volts, omega)``, with the constants folded (the controller
        calls it every step)."""
        a = self.k_torque / self.resistance
        tau = a * volts - (a * self.k_emf) * omega
        lim = self.k_torque * self.current_limit
        return np.minimum(np.maximum(tau, -lim), lim)

    def torque_from_duty(self, duty, omega):
        """Output torque (N m) for a signed duty (clipped) at output rate ``omega``."""
        return self.torque(self.voltage(duty), omega)

    def duty_for_torque(self, tau, omega):
        """Inverse model: the (unclipped) duty that gives ``tau`` at ``omega`` below the
        current limit (armature current for tau, plus the back-EMF)."""
        return (self.resistance / self.k_torque * tau + self.k_emf * omega) / self.volts_per_duty

    @property
    def emf_damping(self) -> float:
        """Electrical damping of a motor at fixed duty, at the output: d tau / d omega =
        -eta N^2 kt ke / R (N m s / rad), below the current limit."""
        return self.k_torque * self.k_emf / self.resistance
