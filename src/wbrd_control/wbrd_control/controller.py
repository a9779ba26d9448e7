"""The whole controller step, pure (no rclpy): observer + law + supervisor (paper Algorithm 2).

``WbrdController.step(t, y_body, contact)`` is called once per measurement (frame-driven) and
returns one command. Topics are in body numbering; inside, everything (observer state, gains,
limits, nominal model, integral) is in the anchored numbering of the mode in use, converted
with the reset map ``contract.reverse_numbering`` (reverse order, flip signs) at a switch.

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
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from wbrd_common import contract
from wbrd_common.config import ConfigError, RobotConfig

from . import gains as gains_mod
from .eso import ExtendedStateObserver
from .gait import GaitPlan, PhaseReference
from .law import AdaptiveGains, DutyMap, barrier_term, hadrc_accel
from .nominal import NominalModel, ScalarModel
from .supervisor import Supervisor, SupervisorConfig, Transition

CONTROLLERS = ("hadrc", "pd", "pid")


def renumber(values, mode: str, signed: bool = True) -> np.ndarray:
    """Body <-> anchored numbering of ``mode`` (identity for a, reset map for b)."""
    v = values if isinstance(values, np.ndarray) else np.asarray(values, float)
    if mode == "a":
        return v.copy()
    # == contract.reverse_numbering (inlined: this runs ~15 times per step)
    return -v[::-1] if signed else v[::-1].copy()


@dataclass
class StepResult:
    duty: np.ndarray              # applied (saturated) signed duty, body numbering
    duty_unsat: np.ndarray        # unsaturated, body numbering
    pumps: tuple                  # (rear, front)
    mode: str
    reference: tuple              # (x*, x_b*, h*) body numbering
    estimate: tuple               # (xhat_a, xhat_b, rhohat_0) body numbering
    delta_norm: float
    transitions: List[Transition] = field(default_factory=list)
    saturated: bool = False


@dataclass
class ControlConfig:
    controller: str
    adaptive: bool
    use_rho: bool
    use_barrier: bool
    cycles: int
    period: float
    nominal_gravity: bool
    emf: str
    disturbance_on_switch: str
    hadrc: Dict[str, Any]
    baseline: Dict[str, Any]
    certificate: Dict[str, Any]
    gait: GaitPlan
    supervisor: SupervisorConfig
    nominal_mass_scale: float

    @classmethod
    def from_params(cls, params: Mapping[str, Any], robot: RobotConfig) -> "ControlConfig":
        try:
            ctrl = str(params["controller"])
            if ctrl not in CONTROLLERS:
                raise ConfigError(f"controller must be one of {CONTROLLERS}, got {ctrl!r}")
            emf = str(params.get("emf_compensation", "reference"))
            if emf not in ("estimate", "reference", "none"):
                raise ConfigError("emf_compensation must be estimate | reference | none")
            dos = str(params.get("disturbance_on_switch", "reset"))
            if dos not in ("reset", "map"):
                raise ConfigError("disturbance_on_switch must be reset | map")
            h = dict(params["hadrc"])
            h["_adaptive"] = bool(params.get("adaptive", True))
            return cls(
                controller=ctrl, adaptive=bool(params.get("adaptive", True)),
                use_rho=bool(params.get("disturbance_estimate", True)),
                use_barrier=bool(params.get("barrier", True)),
                cycles=int(params.get("cycles", 1)), period=robot.control_period,
                nominal_gravity=bool(params.get("nominal_gravity", True)), emf=emf,
                disturbance_on_switch=dos, hadrc=h, baseline=dict(params["baseline"]),
                certificate=dict(params["certificate"]),
                gait=GaitPlan.from_params(params["gait"]),
                supervisor=SupervisorConfig.from_params(params["supervisor"],
                                                        float(params.get("stale_limit", 0.5)),
                                                        int(params.get("max_invalid_frames", 5))),
                nominal_mass_scale=float(params.get("nominal_mass_scale", 1.0)),
            )
        except KeyError as exc:
            raise ConfigError(f"missing controller parameter {exc.args[0]}") from exc
        except ValueError as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError(str(exc)) from exc


class WbrdController:
    """Observer + law + supervisor for one robot. Not thread-safe (one node callback group)."""

    def __init__(self, params: Mapping[str, Any], robot: Optional[RobotConfig] = None,
                 log_cb=None, certify: bool = True):
        self.robot = robot or RobotConfig.from_params(params)
        self.cfg = ControlConfig.from_params(params, self.robot)
        c = self.cfg
        self.map = DutyMap(self.robot.motor)
        try:
            g_body = gains_mod.design(c.hadrc, c.period)
        except (KeyError, ValueError) as exc:
            raise ConfigError(f"gain design failed: {exc}") from exc
        self.certificate = gains_mod.certify(g_body, c.period, c.certificate) if certify else None
        if self.certificate is not None and not self.certificate.ok:
            raise ConfigError("gain certificate failed: " + ", ".join(self.certificate.failed)
                              + "\n" + self.certificate.text())
        self.gains = {"a": g_body, "b": g_body.reversed()}
        p = g_body.p
        self.obs = {m: ExtendedStateObserver(p, 5, self.gains[m].obs_gain) for m in ("a", "b")}
        self.adapt = {m: AdaptiveGains(self.gains[m].ka, float(c.hadrc["adapt_gamma"]),
                                       float(c.hadrc["adapt_sigma"]), self.gains[m].adapt_min,
                                       self.gains[m].adapt_max, float(c.hadrc["v_plus"]),
                                       enabled=c.adaptive and c.controller == "hadrc")
                      for m in ("a", "b")}
        masses = np.asarray(self.robot.link_masses) * c.nominal_mass_scale
        if bool(c.hadrc.get("scalar_gain", False)):
            sm = ScalarModel(float(c.hadrc["b0_inertia"]))
            self.models = {"a": sm, "b": sm}
        else:
            self.models = {m: NominalModel(self.robot, m, link_masses=masses) for m in ("a", "b")}
        # limits (anchored numbering per mode)
        lo, hi = self.robot.lower, self.robot.upper
        self.limits = {"a": (lo.copy(), hi.copy()), "b": (-hi[::-1].copy(), -lo[::-1].copy())}
        self.margin = self.robot.margin
        b = c.baseline
        deg = math.pi / 180.0
        # duty counts per rad (per rad/s, per rad s): paper gains are per degree
        self.base = {}
        for name, kp_s, kd_s, ki_s in (("pd", b["pd_kp_scale"], b["pd_kd_scale"], 0.0),
                                       ("pid", b["pid_kp_scale"], b["pid_kd_scale"], b["pid_ki_scale"])):
            kp = np.asarray(b["kp"], float) * float(kp_s) / deg
            kd = np.asarray(b["kd"], float) * float(kd_s) / deg
            ki = np.asarray(b["ki"], float) * float(ki_s) / deg
            self.base[name] = {"a": (kp, kd, ki), "b": (kp[::-1], kd[::-1], ki[::-1])}
        self.integral_limit = float(b["integral_limit"])
        self.sup = Supervisor(c.supervisor, log_cb=log_cb)
        self.mode = "a"                   # numbering / model in use
        self.phase: Optional[PhaseReference] = None
        self.t_prev: Optional[float] = None
        self.v_prev = np.zeros(5)
        self.tau_prev = np.zeros(5)
        self.integral = np.zeros(5)
        self.pending_start: Optional[int] = None
        self.last_y_body = np.zeros(5)
        self.dt = c.period
        self.sampled_emf = bool(params.get("sampled_emf_model", True)) and c.emf == "estimate"
        self._deff_key = None
        self._deff = (np.eye(5), np.eye(5))

    # ------------------------------------------------------------------ commands
    def start_gait(self, cycles: Optional[int] = None) -> Optional[str]:
        """Request a gait of ``cycles`` cycles (2 phases each); it starts at the next measurement."""
        if self.sup.estop_latched:
            return "e-stop latched: reset first"
        if self.sup.state != "idle":
            return f"cannot start in state {self.sup.state}"
        n = self.cfg.cycles if cycles is None else int(cycles)
        if n < 1:
            return "cycles must be >= 1"
        self.pending_start = n
        return None

    def stop(self) -> Optional[str]:
        self.pending_start = None
        return self.sup.stop(self._t(), "stop requested")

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
    def _renumber_to(self, new: str) -> None:
        """Apply the reset map to the controller's internal state (observer, gains, integral)."""
        old = self.mode
        if new == old:
            return
        o_old, o_new = self.obs[old], self.obs[new]
        o_new.x[:] = 0.0
        o_new.x[0:2] = -o_old.x[0:2, ::-1]
        if self.cfg.disturbance_on_switch == "map":
            o_new.x[2:] = -o_old.x[2:, ::-1]
        o_new.initialised = o_old.initialised
        self.adapt[new].k = self.adapt[old].k[::-1].copy()
        if self.cfg.disturbance_on_switch == "map":
            self.integral = -self.integral[::-1]
        else:
            self.integral = np.zeros(5)
        self.tau_prev = -self.tau_prev[::-1]
        self.mode = new
        self.v_prev = self._accel(self.tau_prev, o_new.x[0])

    def _inertia(self, q) -> np.ndarray:
        """The inertia g^-1 of the law and observer: D(q), or its sampled-data version.

        With the back-EMF cancelled at the start of a period (duty map with omega = xhat_b)
        and the duty held, the motor's electrical damping B = eta N^2 kt ke / R acts on the
        rate change within the period: a torque tau held for T changes the rate by
        (I - exp(-B T D^-1)) tau / B, not by T D^-1 tau. The equivalent double-integrator
        inertia is D_T = B T (I - exp(-B T D^-1))^-1 (a matrix function of D, by eigh);
        D_T -> D as B T -> 0. ``sampled_emf_model: false`` uses D.
        """
        return self._inertia_pair(q)[0]

    def _inertia_pair(self, q):
        """(g^-1, g) at q, cached per pose and mode."""
        key = (self.mode, np.asarray(q, float).tobytes())
        if self._deff_key == key:
            return self._deff
        D = self.models[self.mode].mass_matrix(q)
        if self.sampled_emf:
            lam, V = np.linalg.eigh(D)
            bt = self.map.emf_damping * self.cfg.period
            lam_eff = bt / -np.expm1(-bt / lam)
            self._deff = ((V * lam_eff) @ V.T, (V / lam_eff) @ V.T)
        else:
            self._deff = (D, np.linalg.inv(D))
        self._deff_key = key
        return self._deff

    def _accel(self, tau, q) -> np.ndarray:
        """v = g(q) (tau - G(q)): the input of the observer (anchored numbering)."""
        model = self.models[self.mode]
        Dinv = self._inertia_pair(q)[1]
        rhs = tau - model.gravity(q) if self.cfg.nominal_gravity else tau
        return Dinv @ rhs

    # ------------------------------------------------------------------ the step
    def step(self, t: float, y_body, contact=None, steady: Optional[float] = None) -> StepResult:
        steady = time.monotonic() if steady is None else steady
        y_body = np.asarray(y_body, float)
        if y_body.shape != (5,):
            raise ValueError(f"measurement must have 5 angles, got shape {y_body.shape}")
        valid_body = np.isfinite(y_body)
        all_valid = bool(valid_body.all())
        ntr = len(self.sup.transitions)
        self.sup.measurement(steady, all_valid, t)
        m = self.mode
        obs = self.obs[m]
        if all_valid:                       # fast path: no NaN
            y = renumber(y_body, m)
            valid = None
        else:
            y = renumber(np.where(valid_body, y_body, 0.0), m)
            valid = renumber(valid_body.astype(float), m, signed=False) > 0.5
        period = self.cfg.period
        # ---- observer (predict with the applied input of the last period, correct with y)
        if not obs.initialised or self.t_prev is None:
            if all_valid:
                obs.reset(y)
                self.t_prev = t
            else:
                return self._zero_result(t, ntr)
        else:
            dt = t - self.t_prev
            self.dt = dt if 0.0 < dt <= 10.0 * period else period
            if dt <= 0.0 or dt > 10.0 * period:
                obs.reset(y if all_valid else np.where(valid, y, obs.position))
            else:
                obs.update(y, self.v_prev, dt, valid)
            self.t_prev = t
        xa = y if all_valid else np.where(valid, y, obs.position)
        self.last_y_body = renumber(xa, m)
        # ---- start request (frame-driven: the phase starts at this measurement)
        if self.pending_start is not None and self.sup.state == "idle":
            n = self.pending_start
            self.pending_start = None
            pose_body = self.last_y_body
            first = self.cfg.gait.first_phase(pose_body)
            if self.sup.start(t, first, 2 * n) is None:
                self._renumber_to(first)
                m, obs = self.mode, self.obs[self.mode]
                xa = renumber(pose_body, m)
                self.phase = self.cfg.gait.phase(first, pose_body, t)
        # ---- reference and supervisor
        x_ref, xb_ref, h_ref = self._reference(t, obs)
        delta = xa - x_ref
        dn = math.sqrt(float(delta @ delta))
        lo, hi = self.limits[m]
        gap = np.minimum(xa - lo, hi - xa)
        if all_valid:
            bdist = float(gap.min())
        else:
            bdist = float(gap[valid].min()) if valid.any() else np.inf
        free_on_floor = self._free_end_on_floor(contact)
        if (self.sup.state in ("a", "b") and self.phase is not None and self.phase.done(t)
                and free_on_floor is False and dn <= self.sup.cfg.sw_star
                and self.phase.start_touchdown(t)):
            self.sup.note(t, f"reference final, ||Delta|| = {dn:.4f} <= SW*, free end not on the "
                             "floor: touch-down search")
        state_before = self.sup.state
        tr = self.sup.update(t, dn, self.phase is not None and self.phase.done(t), free_on_floor, bdist)
        if tr is not None:
            if tr.new == "switching" and self.phase is not None:
                self.phase = self.phase.hold(t)
            elif tr.old == "switching" and tr.new in ("a", "b"):
                self._renumber_to(tr.new)
                m, obs = self.mode, self.obs[self.mode]
                xa = renumber(self.last_y_body, m)
                self.phase = self.cfg.gait.phase(tr.new, self.last_y_body, t)
            if tr.new != state_before:
                x_ref, xb_ref, h_ref = self._reference(t, obs)
                delta = xa - x_ref
                dn = math.sqrt(float(delta @ delta))
        # ---- law
        state = self.sup.state
        if state in ("a", "b", "switching"):
            duty_u, omega = self._law(t, xa, obs, x_ref, xb_ref, h_ref, delta)
        else:
            duty_u, omega = np.zeros(5), obs.rate.copy()
            self.integral[:] = 0.0
        if not np.isfinite(duty_u).all():
            self.sup.fault(t, "non-finite command")
            duty_u = np.zeros(5)
        duty = self.map.saturate(duty_u)
        if self.sup.state not in ("a", "b", "switching"):
            duty = np.zeros(5)
        # applied torque: the observer is fed the saturated input
        tau_app = self.map.applied_torque(duty, obs.rate)
        self.tau_prev = tau_app
        self.v_prev = self._accel(tau_app, xa)
        saturated = bool((np.abs(duty_u) > self.map.duty_max).any())
        return StepResult(
            duty=renumber(duty, m), duty_unsat=renumber(duty_u, m), pumps=self.sup.pumps,
            mode=self.sup.state,
            reference=(renumber(x_ref, m), renumber(xb_ref, m), renumber(h_ref, m)),
            estimate=(renumber(obs.position, m), renumber(obs.rate, m), renumber(obs.disturbance, m)),
            delta_norm=dn, transitions=list(self.sup.transitions[ntr:]), saturated=saturated)

    def _zero_result(self, t, ntr) -> StepResult:
        z = np.zeros(5)
        nan = np.full(5, np.nan)
        self.v_prev = z.copy()
        return StepResult(z, z.copy(), self.sup.pumps, self.sup.state, (nan, z, z), (nan, z, z),
                          float("nan"), list(self.sup.transitions[ntr:]))

    def _reference(self, t, obs):
        m = self.mode
        if self.sup.state in ("a", "b", "switching") and self.phase is not None:
            xr, xbr, hr = self.phase(t)
            return renumber(xr, m), renumber(xbr, m), renumber(hr, m)
        return obs.position.copy(), np.zeros(5), np.zeros(5)

    def _free_end_on_floor(self, contact) -> Optional[bool]:
        if contact is None:
            return None
        c = np.asarray(contact, float)
        if c.shape[0] < 2:
            return None
        idx = contract.PUMP_FRONT if self.mode == "a" else contract.PUMP_REAR
        v = c[idx]
        if not np.isfinite(v):
            return None
        return bool(v >= 0.5)

    def _law(self, t, xa, obs, x_ref, xb_ref, h_ref, delta):
        m = self.mode
        c = self.cfg
        xhat = obs.x
        if c.emf == "estimate":
            omega = xhat[1]
        elif c.emf == "reference":
            omega = xb_ref
        else:
            omega = np.zeros(5)
        if c.controller == "hadrc":
            ad = self.adapt[m]
            ka = ad.k
            kb = self.gains[m].kb * np.sqrt(ad.k / ad.k0)
            a_blf = None
            if c.use_barrier:
                lo, hi = self.limits[m]
                z = xhat[0] + xhat[1] * float(c.hadrc["barrier_horizon"]) - x_ref
                a_blf = barrier_term(z, ka, x_ref - (lo + self.margin), (hi - self.margin) - x_ref,
                                     float(c.hadrc["barrier_gain"]))
            acc = hadrc_accel(delta, xhat[1], xb_ref, h_ref, xhat[2], ka, kb, c.use_rho, a_blf)
            model = self.models[m]
            D = self._inertia(xa)
            tau = D @ acc
            if c.nominal_gravity:
                tau = tau + model.gravity(xa)
            duty_u = self.map.duty(tau, omega)
            if self.sup.state in ("a", "b"):
                ad.update(delta, self.dt, np.abs(duty_u) > self.map.duty_max)
            return duty_u, omega
        kp, kd, ki = self.base[c.controller][m]
        deg_err = delta
        duty_u = -(kp * deg_err + kd * (xhat[1] - xb_ref))
        if c.controller == "pid":
            # conditional integration + clamp (anti-windup)
            trial = duty_u - ki * self.integral
            sat = np.abs(trial) >= self.map.duty_max
            grow = np.sign(delta) == np.sign(self.integral)
            upd = ~(sat & grow)
            self.integral = np.where(upd, self.integral + delta * self.dt, self.integral)
            lim = self.integral_limit / np.maximum(ki, 1e-12)
            self.integral = np.clip(self.integral, -lim, lim)
            duty_u = duty_u - ki * self.integral
        return duty_u, omega

    def close(self) -> None:
        for mdl in {id(v): v for v in self.models.values()}.values():
            mdl.close()
