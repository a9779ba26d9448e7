"""The whole controller step, pure (no rclpy): observer + law + supervisor (paper Algorithm 2).

``WbrdController.step(t, y_body, contact)`` is called once per measurement (frame-driven) and
returns one command. Topics are in body numbering; inside, everything (observer state, gains,
limits, nominal model, integral) is in the anchored numbering of the anchor in use
(:class:`~wbrd_control.modes.Anchor`), converted with the reset map
``contract.reverse_numbering`` (reverse order, flip signs) at a switch.

One step, in named parts (paper Algorithm 2, lines 1-6):

1. ``_observe``: predict the ESO (eq. 21) with the applied input of the last period and
   correct it with the measurement (NaN joints are predicted only);
2. ``_start_request``: a requested gait starts at this measurement (frame-driven);
3. ``_reference_and_guard``: the phase reference (eq. 18), the touch-down search and the
   supervisor's guards (eq. 1, Ts, barrier distance), with the reset map on a switch;
4. ``_law``: H-ADRC (eq. 23 with the BLF term and eq. 48) or the PD / PID baseline;
5. ``_saturate_and_feed_back``: duty saturation and the applied torque the observer gets
   in the next period (never the commanded one). With ``hadrc.dead_zone_comp`` c > 0 (our
   extension, not in the paper) the H-ADRC duty gets a PWM dead-zone inverse
   ``+ c tanh(duty / w)`` before saturation and the observer is fed the torque of the
   applied duty less that compensation (what a motor whose dead zone is c gives), so the
   disturbance estimate keeps only the dead zone's mismatch. Measured on random twins through
   the camera (dead zones 0..15 counts): RMS -11 % at the same energy with c = 5.

Reset map decision for the disturbance estimates: positions and rates are mapped exactly;
the disturbance chain rho (and the PID integral, its counterpart) is RESET to zero, because
the lumped disturbance is mode-specific (eq. 17 has one a_s per mode: the model error of
gravity, the dominant part, loads the joints near the new anchor, not the mapped ones).
``disturbance_on_switch: map`` keeps the mapped estimate instead (for comparison).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Union

import numpy as np

from wbrd_common import contract
from wbrd_common.config import ConfigError, RobotConfig

from . import arming
from . import gains as gains_mod
from .eso import ExtendedStateObserver
from .gait import GaitPlan, PhaseReference
from .law import AdaptiveGains, DutyMap, barrier_term, hadrc_accel
from .modes import ACTIVE as _ACTIVE
from .modes import FRONT as _FRONT
from .modes import PHASES as _PHASES
from .modes import REAR as _REAR
from .modes import Anchor, SupervisorState
from .nominal import ChainModel, ScalarModel
from .params import ControllerParams
from .supervisor import Supervisor, SupervisorConfig, Transition

S = SupervisorState
_IDLE, _SWITCHING, _SAFE_STOP = S.IDLE, S.SWITCHING, S.SAFE_STOP
_DEG = math.pi / 180.0


def renumber(values, anchor: Anchor, signed: bool = True) -> np.ndarray:
    """Body <-> anchored numbering of ``anchor`` (identity for the rear, reset map for the
    front: ``contract.reverse_numbering``, inlined as it runs several times per step). Works
    on the last axis, so a stack of vectors is renumbered at once."""
    v = values if isinstance(values, np.ndarray) else np.asarray(values, float)
    if anchor == _REAR:
        return v.copy()
    return -v[..., ::-1] if signed else v[..., ::-1].copy()


@dataclass
class StepResult:
    duty: np.ndarray  # applied (saturated) signed duty, body numbering
    duty_unsat: np.ndarray  # unsaturated, body numbering
    pumps: tuple  # (rear, front)
    mode: SupervisorState
    reference: tuple  # (x*, x_b*, h*) body numbering
    estimate: tuple  # (xhat_a, xhat_b, rhohat_0) body numbering
    delta_norm: float
    transitions: List[Transition] = field(default_factory=list)
    saturated: bool = False


class WbrdController:
    """Observer + law + supervisor for one robot. Not thread-safe (one node callback group)."""

    def __init__(self, params: ControllerParams, robot: RobotConfig, log_cb=None, certify: bool = True):
        if not isinstance(params, ControllerParams):
            raise TypeError("WbrdController takes ControllerParams (wbrd_control.params.load / from_mapping)")
        self.params = c = params
        self.robot = robot
        self.period = robot.control_period
        self.map = DutyMap(robot.motor, c.duty_cap)
        self.gait = GaitPlan.from_params(c.gait)
        adaptive = c.adaptive and c.controller == "hadrc"
        try:
            g_body = gains_mod.design(c.hadrc, self.period, c.adaptive)
        except ValueError as exc:
            raise ConfigError(f"gain design failed: {exc}") from exc
        self.certificate = gains_mod.certify(g_body, self.period, c.certificate) if certify else None
        if self.certificate is not None and not self.certificate.ok:
            raise ConfigError(
                "gain certificate failed: "
                + ", ".join(self.certificate.failed)
                + "\n"
                + self.certificate.text()
            )
        self.gains = {Anchor.REAR: g_body, Anchor.FRONT: g_body.reversed()}
        h = c.hadrc
        self.obs = {a: ExtendedStateObserver(g_body.p, 5, self.gains[a].obs_gain) for a in Anchor}
        self.adapt = {
            a: AdaptiveGains(
                self.gains[a].ka,
                h.adapt_gamma,
                h.adapt_sigma,
                self.gains[a].adapt_min,
                self.gains[a].adapt_max,
                h.v_plus,
                enabled=adaptive,
            )
            for a in Anchor
        }
        if h.scalar_gain:
            sm = ScalarModel(h.b0_inertia)
            self.models: Dict[Anchor, Union[ScalarModel, ChainModel]] = {a: sm for a in Anchor}
        else:
            masses = np.asarray(robot.link_masses) * c.nominal_mass_scale
            self.models = {a: ChainModel.from_robot(robot, a, masses) for a in Anchor}
        # limits, and the barrier's bounds (limits less the sampling margin), anchored numbering
        lo, hi = robot.lower, robot.upper
        self.limits = {Anchor.REAR: (lo.copy(), hi.copy()), Anchor.FRONT: (-hi[::-1], -lo[::-1])}
        self.margin = robot.margin
        self._blf_bounds = {a: (l + self.margin, u - self.margin) for a, (l, u) in self.limits.items()}
        self.base = self._baseline_gains(c)
        self.integral_limit = c.baseline.integral_limit
        self.sup = Supervisor(SupervisorConfig.from_params(c), log_cb=log_cb)
        self.anchor = Anchor.REAR  # numbering / model in use
        self.phase: Optional[PhaseReference] = None
        self.t_prev: Optional[float] = None
        self.v_prev = np.zeros(5)
        self.tau_prev = np.zeros(5)
        self.integral = np.zeros(5)
        self.pending_start: Optional[int] = None
        self.last_y_body = np.zeros(5)
        self.dt = self.period
        # D_T only makes sense with the back-EMF cancelled at the estimated rate (see _inertia)
        self.sampled_emf = c.sampled_emf_model and c.emf_compensation == "estimate"
        self._neg_bt = -self.map.emf_damping * self.period  # -B T
        self._check_emf_mode(c)
        self._use_rho = c.disturbance_estimate
        self._dz_comp = float(h.dead_zone_comp)
        self._error_from_estimate = h.error_source == "estimate"
        self._inertia_key = None
        self._inertia_at = (np.eye(5), np.ones(5), np.zeros(5))

    def _check_emf_mode(self, c: ControllerParams) -> None:
        """``emf_compensation`` other than ``estimate`` leaves the back-EMF to the loop: the
        motor's electrical damping B acts within each held period, and where B T exceeds the
        smallest eigenvalue of D (the EMF time constant is shorter than the period) the
        sampled H-ADRC oscillates with period 2T. On this robot at 20 Hz B T / lambda_min is
        about 3.5 (measured on the twin: every run ended in a phase time-out), so such a
        configuration is refused here instead of failing in a walk."""
        if c.controller != "hadrc" or c.emf_compensation == "estimate":
            return
        lam_min = float(np.linalg.eigvalsh(self.models[Anchor.REAR].mass_gravity(np.zeros(5))[0])[0])
        ratio = -self._neg_bt / lam_min
        if ratio > 1.0:
            raise ConfigError(
                f"emf_compensation: {c.emf_compensation!r} leaves the back-EMF uncancelled, and with "
                f"B T / lambda_min(D) = {ratio:.2f} > 1 (control period {self.period:g} s) the sampled "
                "H-ADRC oscillates; use 'estimate' or a shorter control period"
            )

    def _baseline_gains(self, c: ControllerParams):
        """PD / PID gains per anchor in duty counts per rad (per rad/s, per rad s): the paper's
        section 8 gains are per degree. The gains are symmetric in sign, so the reset map is
        the reversal alone."""
        b = c.baseline
        if c.controller == "pd":
            scales = (b.pd_kp_scale, b.pd_kd_scale, 0.0)
        else:
            scales = (b.pid_kp_scale, b.pid_kd_scale, b.pid_ki_scale)
        kp, kd, ki = (np.asarray(v, float) * s / _DEG for v, s in zip((b.kp, b.kd, b.ki), scales))
        return {Anchor.REAR: (kp, kd, ki), Anchor.FRONT: (kp[::-1], kd[::-1], ki[::-1])}

    # ------------------------------------------------------------------ commands
    def start_gait(self, cycles: Optional[int] = None) -> Optional[str]:
        """Request a gait of ``cycles`` cycles (2 phases each); it starts at the next measurement."""
        if self.sup.estop_latched:
            return "e-stop latched: reset first"
        if self.sup.state is not _IDLE:
            return f"cannot start in state {self.sup.state}"
        refusal = self.sup.not_armed()
        if refusal:
            return refusal
        n = self.params.cycles if cycles is None else int(cycles)
        if n < 1:
            return "cycles must be >= 1"
        self.pending_start = n
        return None

    def stop(self) -> Optional[str]:
        """The operator's stop: a running gait ends in the supervisor's safe stop (duty 0, both
        pumps holding; ``reset`` leaves it); idle stays idle and is disarmed."""
        self.pending_start = None
        if self.sup.state is _SAFE_STOP:
            return None
        if self.sup.active:
            self.sup.fault(
                self._t(), "stop requested: safe stop (duty 0, both pumps holding); reset to leave it"
            )
        else:
            self.sup.armed = False
        return None

    def arm(self, inputs: arming.ArmInputs) -> Optional[str]:
        """Arm when every precondition holds (wbrd_control.arming); else the failed ones, '; '-joined."""
        fails = arming.failed(inputs, self.params.arming, self.robot.lower, self.robot.upper)
        if fails:
            return "; ".join(fails)
        return self.sup.arm(self._t())

    def estop(self) -> None:
        self.pending_start = None
        self.sup.estop(self._t())

    def reset(self) -> Optional[str]:
        err = self.sup.reset(self._t())
        if err is None:
            self.integral[:] = 0.0
            for a in self.adapt.values():
                a.reset()
        return err

    def _t(self) -> float:
        return self.t_prev if self.t_prev is not None else 0.0

    def check_stale(self, steady: Optional[float] = None) -> bool:
        return self.sup.check_stale(time.monotonic() if steady is None else steady, self._t())

    # ------------------------------------------------------------------ numbering
    def _renumber_to(self, new: Anchor) -> None:
        """Apply the reset map to the controller's internal state (observer, gains, integral)."""
        new = Anchor(new)
        old = self.anchor
        if new is old:
            return
        o_old, o_new = self.obs[old], self.obs[new]
        o_new.x[:] = 0.0
        o_new.x[0:2] = -o_old.x[0:2, ::-1]
        keep = self.params.disturbance_on_switch == "map"
        if keep:
            o_new.x[2:] = -o_old.x[2:, ::-1]
        o_new.initialised = o_old.initialised
        self.adapt[new].k = self.adapt[old].k[::-1].copy()
        self.integral = -self.integral[::-1] if keep else np.zeros(5)
        self.tau_prev = -self.tau_prev[::-1]
        self.anchor = new
        self.v_prev = self._accel(self.tau_prev, o_new.x[0].copy())

    def _inertia(self, q):
        """(V, lam, G) at q for the anchor in use, cached per pose: g^-1 = V diag(lam) V^T is
        the inertia of the law and the observer (g = V diag(1/lam) V^T), G the nominal gravity.

        With the back-EMF cancelled at the start of a period (duty map with omega = xhat_b)
        and the duty held, the motor's electrical damping B = eta N^2 kt ke / R acts on the
        rate change within the period: a torque tau held for T changes the rate by
        (I - exp(-B T D^-1)) tau / B, not by T D^-1 tau. The equivalent double-integrator
        inertia is D_T = B T (I - exp(-B T D^-1))^-1 (a matrix function of D, by its
        symmetric eigendecomposition, ``numpy.linalg.eigh``); D_T -> D as B T -> 0.
        ``sampled_emf_model: false`` uses D.
        """
        key = (self.anchor, q.tobytes())
        if key == self._inertia_key:
            return self._inertia_at
        D, G = self.models[self.anchor].mass_gravity(q)
        lam, V = np.linalg.eigh(D)
        if not lam[0] > 0:
            raise ValueError(f"nominal inertia not positive definite at q = {q}")
        if self.sampled_emf:  # lam_T = B T / (1 - exp(-B T / lam))
            lam = self._neg_bt / np.expm1(self._neg_bt / lam)
        self._inertia_at = (V, lam, G if self.params.nominal_gravity else np.zeros(5))
        self._inertia_key = key
        return self._inertia_at

    def _accel(self, tau, q) -> np.ndarray:
        """v = g(q) (tau - G(q)): the input of the observer (anchored numbering)."""
        V, lam, G = self._inertia(q)
        return V.dot(V.T.dot(tau - G) / lam)

    # ------------------------------------------------------------------ the step
    def step(self, t: float, y_body, contact=None, steady: Optional[float] = None) -> StepResult:
        """One measurement in, one command out (see the module docstring for the parts).

        contact: [rear_on_floor, front_on_floor, ...] with NaN = unknown, or None."""
        steady = time.monotonic() if steady is None else steady
        y_body = np.asarray(y_body, float)
        if y_body.shape != (5,):
            raise ValueError(f"measurement must have 5 angles, got shape {y_body.shape}")
        ntr = len(self.sup.transitions)
        seen = self._observe(t, y_body, steady)
        if seen is None:
            return self._zero_result(ntr)
        xa, valid = seen
        xa = self._start_request(t, xa)
        xa, ref, delta, dn = self._reference_and_guard(t, xa, valid, contact)
        if self.sup.state in _ACTIVE:
            duty_u, peak = self._law(xa, ref, delta)
        else:
            duty_u, peak = np.zeros(5), 0.0
            self.integral[:] = 0.0
        if not math.isfinite(peak):
            self.sup.fault(t, "non-finite command")
            duty_u, peak = np.zeros(5), 0.0
        dz = None
        if self._dz_comp > 0.0 and self.params.controller == "hadrc" and self.sup.state in _ACTIVE:
            # PWM dead-zone inverse (our extension): duty + c tanh(duty / w)
            dz = self._dz_comp * np.tanh(duty_u / self.params.hadrc.dead_zone_width)
            duty_u = duty_u + dz
            peak = float(np.abs(duty_u).max())
        saturated = peak > self.map.duty_max
        duty = self._saturate_and_feed_back(duty_u, saturated, xa, dz)
        return self._result(duty, duty_u, ref, dn, ntr, saturated)

    def _observe(self, t, y_body, steady):
        """Predict + correct the observer; (x_a, valid mask or None), or None before the
        first valid measurement. x_a is the measurement, the prediction for NaN joints."""
        all_valid = math.isfinite(y_body.dot(y_body))  # no NaN / inf (nor |y| > 1e154 rad)
        self.sup.measurement(steady, all_valid, t)
        a = self.anchor
        obs = self.obs[a]
        if all_valid:  # fast path: no NaN
            y, valid = renumber(y_body, a), None
        else:
            valid_body = np.isfinite(y_body)
            y = renumber(np.where(valid_body, y_body, 0.0), a)
            valid = renumber(valid_body, a, signed=False)
        if not obs.initialised or self.t_prev is None:
            if not all_valid:
                return None
            obs.reset(y)
        else:
            # stamps have 1 ns resolution (builtin_interfaces/Time): the period is a whole
            # number of ns; rounding removes the float noise of t_k - t_{k-1} (and lets the
            # observer reuse its model for a repeated period)
            dt = round(t - self.t_prev, 9)
            if 0.0 < dt <= 10.0 * self.period:
                self.dt = dt
                obs.update(y, self.v_prev, dt, valid)
            else:  # time jump: restart the observer here
                self.dt = self.period
                obs.reset(y if all_valid else np.where(valid, y, obs.position))
        self.t_prev = t
        xa = y if all_valid else np.where(valid, y, obs.position)
        # (x_a is not changed after this: no copy needed in the rear numbering)
        self.last_y_body = xa if a is _REAR else renumber(xa, a)
        return xa, valid

    def _start_request(self, t, xa):
        """A requested gait starts at this measurement, from the measured pose."""
        if self.pending_start is None or self.sup.state is not _IDLE:
            return xa
        n, self.pending_start = self.pending_start, None
        pose_body = self.last_y_body
        first = self.gait.first_phase(pose_body)
        if self.sup.start(t, first, 2 * n) is not None:
            return xa
        self._renumber_to(first)
        self.phase = self.gait.phase(first, pose_body, t)
        return renumber(pose_body, self.anchor)

    def _reference(self, t):
        """(3, 5) [x*, x_b*, h*] in the anchored numbering; in idle / safe stop the estimate
        with zero rate and acceleration (the law does not run there)."""
        if self.phase is not None and self.sup.state in _ACTIVE:
            ref = self.phase.stacked(t)  # a fresh array
            return ref if self.anchor is _REAR else renumber(ref, self.anchor)
        ref = np.zeros((3, 5))
        ref[0] = self.obs[self.anchor].position
        return ref

    def _reference_and_guard(self, t, xa, valid, contact):
        """Reference, tracking error and the supervisor's guards; on a transition the new
        phase (reset map, then the reference of the new anchor). Returns (xa, ref, Delta, ||Delta||)."""
        ref = self._reference(t)
        delta = xa - ref[0]
        dn = math.sqrt(delta.dot(delta))
        sup, phase = self.sup, self.phase
        # the barrier distance of the measured angles matters to the active states only
        bdist = self._barrier_distance(xa, valid) if sup.state in _ACTIVE else math.inf
        free_on_floor = self._free_end_on_floor(contact)
        done = phase is not None and phase.done(t)
        if (
            sup.state in _PHASES
            and done
            and free_on_floor is False
            and dn <= sup.cfg.sw_star
            and phase.start_touchdown(t)
        ):
            sup.note(
                t,
                f"reference final, ||Delta|| = {dn:.4f} <= SW*, free end not on the floor: touch-down search",
            )
        state_before = sup.state
        tr = sup.update(t, dn, done, free_on_floor, bdist)
        if tr is None:
            return xa, ref, delta, dn
        if tr.new is _SWITCHING and phase is not None:
            self.phase = phase.hold(t)
        elif tr.old is _SWITCHING and tr.new.is_phase:
            anchor = tr.new.anchor
            self._renumber_to(anchor)
            xa = renumber(self.last_y_body, anchor)
            self.phase = self.gait.phase(anchor, self.last_y_body, t)
        if tr.new is not state_before:
            ref = self._reference(t)
            delta = xa - ref[0]
            dn = math.sqrt(delta.dot(delta))
        return xa, ref, delta, dn

    def _barrier_distance(self, xa, valid) -> float:
        """Smallest distance (rad) of a measured angle to a Table 1 limit."""
        lo, hi = self.limits[self.anchor]
        gap = np.minimum(xa - lo, hi - xa)
        if valid is None:
            return float(gap.min())
        return float(gap[valid].min()) if valid.any() else math.inf

    def _free_end_on_floor(self, contact) -> Optional[bool]:
        if contact is None or len(contact) < 2:
            return None
        v = float(contact[contract.PUMP_FRONT if self.anchor is _REAR else contract.PUMP_REAR])
        if not math.isfinite(v):
            return None
        return v >= 0.5

    def _law(self, xa, ref, delta):
        """Unsaturated duty of the configured law and its largest magnitude (NaN / inf when
        the law failed)."""
        c = self.params
        xhat = self.obs[self.anchor].x
        if c.controller == "hadrc":
            duty_u = self._hadrc(xa, xhat, ref, delta)
        else:
            duty_u = self._baseline(xhat, ref, delta)
        mag = np.abs(duty_u)
        peak = float(mag.max())
        if c.controller == "hadrc" and self.sup.state in _PHASES:
            dmax = self.map.duty_max
            self.adapt[self.anchor].update(delta, self.dt, mag > dmax if peak > dmax else None)
        return duty_u, peak

    def _emf_rate(self, xhat, xb_ref):
        """omega of the duty map (back-EMF compensation): xhat_b, x_b* or none."""
        mode = self.params.emf_compensation
        if mode == "estimate":
            return xhat[1]
        return xb_ref if mode == "reference" else 0.0

    def _hadrc(self, xa, xhat, ref, delta):
        """eq. 23: tau = g^-1(x_a) a + G(x_a), a = -K_a Delta_a - K_b (xhat_b - x_b*) + h*
        - rhohat_0 + a_blf, then the duty map. Delta_a = x_a - x* as in the paper, or (our
        extension, ``hadrc.error_source: estimate``) xhat_a - x*: the observer's position, so
        the camera's noise reaches the K_a term filtered by the observer (the supervisor's
        guards and the adaptation keep the measured Delta)."""
        h = self.params.hadrc
        a = self.anchor
        ad = self.adapt[a]
        ka = ad.k
        kb = self.gains[a].kb * np.sqrt(ka / ad.k0) if ad.enabled else self.gains[a].kb
        x_ref = ref[0]
        a_blf = None
        if self.params.barrier:
            lo_m, hi_m = self._blf_bounds[a]
            z = xhat[0] + xhat[1] * h.barrier_horizon - x_ref
            a_blf = barrier_term(z, ka, x_ref - lo_m, hi_m - x_ref, h.barrier_gain)
        if self._error_from_estimate:  # our extension (hadrc.error_source): the observer's position
            delta = xhat[0] - x_ref
        acc = hadrc_accel(delta, xhat[1], ref[1], ref[2], xhat[2], ka, kb, self._use_rho, a_blf)
        V, lam, G = self._inertia(xa)
        tau = V.dot(lam * V.T.dot(acc))
        tau += G
        return self.map.duty(tau, self._emf_rate(xhat, ref[1]))

    def _baseline(self, xhat, ref, delta):
        """PD / PID on Delta and xhat_b - x_b* (duty counts), PID with conditional
        integration and a clamp (anti-windup)."""
        kp, kd, ki = self.base[self.anchor]
        duty_u = -(kp * delta + kd * (xhat[1] - ref[1]))
        if self.params.controller == "pid":
            trial = duty_u - ki * self.integral
            sat = np.abs(trial) >= self.map.duty_max
            grow = np.sign(delta) == np.sign(self.integral)
            self.integral = np.where(~(sat & grow), self.integral + delta * self.dt, self.integral)
            lim = self.integral_limit / np.maximum(ki, 1e-12)
            self.integral = np.clip(self.integral, -lim, lim)
            duty_u = duty_u - ki * self.integral
        return duty_u

    def _saturate_and_feed_back(self, duty_u, saturated, xa, dz=None):
        """Applied duty (zero unless a phase or a switch is active); the observer's next
        input is the torque that duty gives (paper: feed the applied input). The duty is
        rounded to whole PWM counts here, as the actuation and the board carry it (8-bit
        PWM, Algorithm 2), so the observer sees exactly what is applied."""
        if self.sup.state not in _ACTIVE:
            duty = np.zeros(5)
        else:
            duty = np.rint(self.map.saturate(duty_u) if saturated else duty_u)
        seen = duty
        if dz is not None and self.sup.state in _ACTIVE:
            # dead-zone inverse (our extension): the board gets duty (compensated), the motor
            # is taken to lose the compensation in its dead zone: the observer gets the rest
            seen = np.clip(duty - dz, -self.map.duty_max, self.map.duty_max)
        tau_app = self.map.applied_torque(seen, self.obs[self.anchor].rate)
        self.tau_prev = tau_app
        self.v_prev = self._accel(tau_app, xa)
        return duty

    def _result(self, duty, duty_u, ref, dn, ntr, saturated) -> StepResult:
        """The step's outputs in body numbering (fresh arrays: the observer state is updated
        in place)."""
        est = self.obs[self.anchor].x[:3]
        if self.anchor is _FRONT:  # the reset map of all 8 vectors at once
            out = np.empty((8, 5))
            out[0] = duty
            out[1] = duty_u
            out[2:5] = ref
            out[5:8] = est
            out = -out[:, ::-1]
            duty, duty_u, ref, est = out[0], out[1], out[2:5], out[5:8]
        else:
            est = est.copy()
        return StepResult(
            duty,
            duty_u,
            self.sup.pumps,
            self.sup.state,
            (ref[0], ref[1], ref[2]),
            (est[0], est[1], est[2]),
            dn,
            self.sup.transitions[ntr:],
            saturated,
        )

    def _zero_result(self, ntr) -> StepResult:
        z = np.zeros(5)
        nan = np.full(5, np.nan)
        self.v_prev = z.copy()
        return StepResult(
            z,
            z.copy(),
            self.sup.pumps,
            self.sup.state,
            (nan, z, z),
            (nan, z, z),
            float("nan"),
            self.sup.transitions[ntr:],
        )
