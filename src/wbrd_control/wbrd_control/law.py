"""H-ADRC law (paper eq. 23), BLF barrier term (eq. 29-30 spirit), adaptive gains (eq. 48),
and the torque -> signed-duty mapping of the DC gear motors.

All arrays are in the anchored numbering of the active mode (the controller converts).

Law (eq. 23), with the nominal drift f0 = -D^-1 G optionally taken out of the disturbance:

    a   = -K_a Delta_a - K_b (xhat_b - x_b*) + h* - rhohat_0 + a_blf
    tau = g^-1(x_a) a + G(x_a) = D(x_a) a + G(x_a)

The observer is then fed v = D^-1(x_a) (tau_applied - G(x_a)), tau_applied from the
saturated duty (see DutyMap.applied_torque), so rho only holds what the model does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from wbrd_common.motor import DcMotor
from wbrd_common.robot_params import MotorSection


class DutyMap:
    """Torque <-> signed duty of the joint motors: the inverse of the project's one motor
    model (``wbrd_common.motor.DcMotor``, config/robot.yaml ``motor``):

        duty = d_max / V_s (R tau / (eta N kt) + ke N omega)   (armature current for tau + back-EMF)

    ``applied_torque`` is the forward model for a (saturated) duty, with the driver's current
    limit, so the observer sees the torque the motor can actually give.
    """

    def __init__(self, motor: MotorSection, cap: Optional[float] = None):
        self.motor = m = DcMotor.from_params(motor)
        # the largest |duty| commanded: the H-bridge's 255, or a lower cap (controller duty_cap)
        self.duty_max = m.duty_max if cap is None else min(float(m.duty_max), float(cap))
        # duty_for_torque with the constants folded (every step)
        self._per_tau = m.resistance / (m.k_torque * m.volts_per_duty)
        self._per_rate = m.k_emf / m.volts_per_duty
        # DcMotor.torque(volts_per_duty * duty, omega) folded the same way
        a = m.k_torque / m.resistance
        self._tau_per_duty = a * m.volts_per_duty
        self._tau_per_rate = a * m.k_emf
        self._tau_lim = m.k_torque * m.current_limit

    def duty(self, tau, omega) -> np.ndarray:
        """``DcMotor.duty_for_torque``, unclipped."""
        return self._per_tau * tau + self._per_rate * omega

    def saturate(self, duty) -> np.ndarray:
        """Duty clipped to +-duty_max (the H-bridge's range, or the cap)."""
        return np.minimum(np.maximum(duty, -self.duty_max), self.duty_max)

    def applied_torque(self, duty, omega) -> np.ndarray:
        """Output torque for an already saturated duty (|duty| <= duty_max)."""
        tau = self._tau_per_duty * duty
        tau -= self._tau_per_rate * omega
        np.maximum(tau, -self._tau_lim, out=tau)
        return np.minimum(tau, self._tau_lim, out=tau)

    @property
    def emf_damping(self) -> float:
        """Electrical damping of a motor at fixed duty, at the output, N m s / rad."""
        return self.motor.emf_damping


def barrier_term(z, ka, k_lo, k_hi, gain: float, r_max: float = 0.98) -> np.ndarray:
    """BLF bend of the command (eq. 29-30 spirit), per joint.

    The log barrier V_i = 1/2 ln(k_i^2 / (k_i^2 - z_i^2)) has gradient z/(k^2 - z^2); scaling
    by K_a k^2 turns the proportional term K_a z into K_a z / (1 - r^2), r = z/k. The extra
    acceleration returned here is that difference, -gain * K_a z r^2 / (1 - r^2): negligible
    near the reference, unbounded toward the barrier. k is the side of the interval the error
    points to (k_hi = upper - margin - x*, k_lo = x* - lower - margin), so the barrier follows
    each joint's limits and its reference. r is clipped at r_max (sampled system; the
    supervisor's safe stop is the next line of defence).
    """
    z = np.asarray(z, float)
    k = np.where(z >= 0.0, k_hi, k_lo)
    np.maximum(k, 1e-3, out=k)
    r2 = z / k  # +-r: squared below
    r2 *= r2
    np.minimum(r2, r_max * r_max, out=r2)
    return (-gain * ka) * z * r2 / (1.0 - r2)


@dataclass
class AdaptiveGains:
    """Adaptive K_a per joint (paper eq. 48, Remark 2), bounded, with leakage.

    Eq. 48 as printed, dK/dt = -(V+ - |Delta|_H^2)^-1 Omega^-1 H_K Delta, is a vector for a
    matrix gain (the dimensions do not agree). Interpretation implemented here (diagonal
    K_a, H = I, Omega^-1 = gamma, and the Delta Delta^T factor that makes the update of
    K_a come out of the trace term of eq. 49):

        dk_i/dt = gamma * Delta_i^2 / (V+ - |Delta|^2) - sigma (k_i - k_min,i)

    projected on [k_min, k_max] and frozen while the duty saturates (anti-windup). The gain
    rises with the error (and the faster the nearer |Delta|^2 gets to V+, the BLF level),
    and leaks back to k_min when tracking is good, which is what lowers the energy. K_b keeps
    the design damping: K_b = K_b0 sqrt(K_a / K_a0).
    """

    k0: np.ndarray
    gamma: float
    sigma: float
    min_scale: float
    max_scale: float
    v_plus: float
    enabled: bool

    def __post_init__(self):
        self.k0 = np.asarray(self.k0, float)
        self.k = self.k0.copy()
        self.k_min = self.min_scale * self.k0
        self.k_max = self.max_scale * self.k0

    def reset(self) -> None:
        self.k = self.k0.copy()

    def update(self, delta, dt: float, frozen: Optional[np.ndarray]) -> np.ndarray:
        """One step of eq. 48 (as interpreted above); ``frozen``: joints whose duty saturates."""
        if not self.enabled:
            return self.k
        d = np.asarray(delta, float)
        gap = max(self.v_plus - float(d.dot(d)), 1e-3 * self.v_plus)
        dk = d * d
        dk *= self.gamma / gap
        dk -= self.sigma * (self.k - self.k_min)
        if frozen is not None:
            dk = np.where(frozen, np.minimum(dk, 0.0), dk)
        dk *= dt
        k = self.k + dk
        np.maximum(k, self.k_min, out=k)
        np.minimum(k, self.k_max, out=k)
        self.k = k
        return k


def hadrc_accel(
    delta_a, xhat_b, xb_ref, h_ref, rho0, ka, kb, use_rho: bool = True, a_blf: Optional[np.ndarray] = None
) -> np.ndarray:
    """The bracket of eq. 23 (desired joint acceleration, anchored numbering)."""
    a = h_ref - ka * delta_a
    a -= kb * (xhat_b - xb_ref)
    if use_rho:
        a -= rho0
    if a_blf is not None:
        a += a_blf
    return a
