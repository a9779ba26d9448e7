"""The controller node's parameters (config/control.yaml, section ``wbrd_controller``), typed.

Pure (no rclpy). No field has a default: the values live only in config/control.yaml; a
missing, unknown, mistyped or out-of-range value is a ConfigError naming the key, the file
and the allowed range (the node exits 2). The node declares these with descriptors
(``wbrd_common.ros.declare_typed``); tests, benchmarks and ``wbrd_certify`` use :func:`load`.
Units as in the file: rad, s, rad/s; degrees where the key ends in ``_deg``.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Tuple

from wbrd_common import contract
from wbrd_common.config import ConfigError, RobotConfig, config_dir, load_node_params
from wbrd_common.robot_params import RobotParams
from wbrd_common.typed_config import build, param, section, source_of, to_dict

NODE = "wbrd_controller"
CONTROLLERS = ("hadrc", "pd", "pid")
POSES = ("arch", "flat")


@dataclass(frozen=True)
class GaitParams:
    """Gait reference (paper eq. 18), body numbering."""

    arch_deg: Tuple[float, ...] = param("arch pose", "deg", ge=-180.0, le=180.0, length=5)
    flat_deg: Tuple[float, ...] = param("flat pose", "deg", ge=-180.0, le=180.0, length=5)
    lift_deg: float = param(
        "lift of the free end (C2 bump on the two joints next to it)", "deg", ge=0.0, le=45.0
    )
    phase_duration: float = param("reference from start pose to target pose", "s", gt=0.0, le=60.0)
    target_a: str = param("target pose of a phase with the rear pump holding", choices=POSES)
    target_b: str = param("target pose of a phase with the front pump holding", choices=POSES)
    start_phase: str = param(
        "first phase (auto: the one whose target is farther)", choices=("auto", "a", "b")
    )
    touchdown_rate_deg: float = param(
        "touch-down search rate on the joints next to the free end", "deg/s", ge=0.0, le=90.0
    )
    touchdown_max_deg: float = param("touch-down search depth at most", "deg", ge=0.0, le=45.0)


@dataclass(frozen=True)
class SupervisorParams:
    """Hybrid supervisor (paper sections 3-4, eq. 1)."""

    sw_star: float = param("guard ||Delta|| <= SW* (once the reference is final)", "rad", gt=0.0, le=1.0)
    ts: float = param("a phase must meet its guard within Ts, else safe stop", "s", gt=0.0, le=600.0)
    overlap: float = param(
        "both pumps hold for this long before the old anchor is released", "s", ge=0.0, le=10.0
    )
    barrier_stop_deg: float = param(
        "safe stop when a measured angle is this close to a Table 1 limit", "deg", ge=0.0, le=45.0
    )
    contact_required: bool = param("where `contact` reports the free end, it must be on the floor")


@dataclass(frozen=True)
class ArmingParams:
    """The arm step's preconditions (``~/arm``; wbrd_control.arming): what must hold before
    a gait may start where ``require_arm`` is set (the hw and hil graphs)."""

    joint_margin_deg: float = param(
        "every measured angle at least this far inside its Table 1 limit", "deg", ge=0.0, le=45.0
    )
    max_measurement_age: float = param(
        "the last valid measurement at most this old (steady clock)", "s", gt=0.0, le=10.0
    )
    max_board_state_age: float = param(
        "the last board/state report at most this old (steady clock)", "s", gt=0.0, le=10.0
    )


@dataclass(frozen=True)
class StallParams:
    """The stall guard (wbrd_control.stall): a joint pushing at the duty cap that does not move
    -> safe stop naming the joint (a jammed gearbox, an obstacle), long before Ts."""

    enabled: bool = param("the stall guard is on")
    duty_fraction: float = param("|duty| >= this x duty_cap counts as pushing at the cap", gt=0.0, le=1.0)
    time: float = param("pushing at the cap for this long ...", "s", gt=0.0, le=60.0)
    min_motion_deg: float = param(
        "... while the measured angle moves less than this -> safe stop", "deg", gt=0.0, le=45.0
    )


@dataclass(frozen=True)
class HadrcParams:
    """H-ADRC law (eq. 23), observer (eq. 17, 21), barrier (eq. 29-30), adaptation (eq. 48)."""

    p: int = param("disturbance chain order (0 = classic 3-state ESO)", ge=0, le=4)
    gain_design: str = param("gain design", choices=("bandwidth", "riccati"))
    wc: Tuple[float, ...] = param(
        "controller bandwidth (K_a = wc^2, K_b = 2 wc)", "rad/s", gt=0.0, le=1000.0, length=5
    )
    wo: Tuple[float, ...] = param(
        "observer bandwidth (all poles at -wo, ZOH)", "rad/s", gt=0.0, le=1000.0, length=5
    )
    q_ctrl: Tuple[float, ...] = param(
        "riccati design: LQR weights [Delta_a, Delta_b] (time-scaled)", gt=0.0, length=2
    )
    r_ctrl: float = param("riccati design: LQR input weight", gt=0.0)
    q_obs: float = param("riccati design: Kalman process weight on the chain top (per sample)", gt=0.0)
    r_obs: float = param("riccati design: measurement noise variance", "rad^2", gt=0.0)
    error_source: str = param(
        "Delta_a of the law's K_a term: measurement (x_a - x*, eq. 23) | estimate (xhat_a - x*, "
        "our extension: the observer's position, less camera noise in the command)",
        choices=("measurement", "estimate"),
    )
    scalar_gain: bool = param("g = 1/b0 (scalar inertia) instead of D^-1(x_a)")
    b0_inertia: float = param("scalar nominal inertia for scalar_gain", "kg m^2", gt=0.0)
    barrier_gain: float = param("BLF term = -gain K_a z r^2/(1 - r^2)", ge=0.0, le=100.0)
    barrier_horizon: float = param(
        "predicted position x + xhat_b horizon enters the BLF", "s", ge=0.0, le=1.0
    )
    adapt_gamma: float = param("eq. 48 adaptation rate gamma", "1/(rad^2 s)", ge=0.0)
    adapt_sigma: float = param("leakage sigma of the adaptive K_a", "1/s", ge=0.0)
    adapt_min_scale: float = param("adaptive K_a lower bound, x K_a0", gt=0.0, le=1.0)
    adapt_max_scale: float = param("adaptive K_a upper bound, x K_a0", ge=1.0, le=100.0)
    v_plus: float = param("V+ of the BLF (eq. 20)", "rad^2", gt=0.0)
    dead_zone_comp: float = param(
        "our extension: PWM dead-zone inverse, duty + c tanh(duty / w) (the "
        "observer is fed the uncompensated duty's torque); 0 = off",
        "counts",
        ge=0.0,
        le=60.0,
    )
    dead_zone_width: float = param("w of the dead-zone inverse's smooth sign", "counts", gt=0.0, le=60.0)


@dataclass(frozen=True)
class BaselineParams:
    """PD / PID baselines: the paper's section 8 gains, read as duty counts per deg."""

    kp: Tuple[float, ...] = param("proportional gains", "duty/deg", ge=0.0, length=5)
    kd: Tuple[float, ...] = param("derivative gains", "duty/(deg/s)", ge=0.0, length=5)
    ki: Tuple[float, ...] = param("integral gains", "duty/(deg s)", ge=0.0, length=5)
    pd_kp_scale: float = param("PD: scale of kp", ge=0.0)
    pd_kd_scale: float = param("PD: scale of kd", ge=0.0)
    pid_kp_scale: float = param("PID: scale of kp", ge=0.0)
    pid_kd_scale: float = param("PID: scale of kd", ge=0.0)
    pid_ki_scale: float = param("PID: scale of ki", ge=0.0)
    integral_limit: float = param("anti-windup clamp of the integral term", "duty", ge=0.0, le=255.0)


@dataclass(frozen=True)
class CertificateParams:
    """Gain certificate (Remark 4, Theorem 1, eq. 24-28), scaled coordinates."""

    lambda1: float = param("Young-inequality weight lambda_1 (eq. 26-27)", gt=0.0)
    lambda2: float = param("Young-inequality weight lambda_2 (eq. 26)", gt=0.0)
    lambda3: float = param("Young-inequality weight lambda_3 (eq. 27)", gt=0.0)
    q_r: float = param("Q_R = q_r I of the Riccati condition (eq. 26)", gt=0.0)
    q_l: float = param("Q_L = q_l I of the Lyapunov condition (eq. 27)", gt=0.0)
    epsilon: float = param("epsilon of eq. 27", gt=0.0)
    period_min: float = param("the discrete checks run over [period_min, period_max]", "s", gt=0.0, le=1.0)
    period_max: float = param("the discrete checks run over [period_min, period_max]", "s", gt=0.0, le=1.0)

    def __post_init__(self):
        if not self.period_min <= self.period_max:
            raise ConfigError(
                f"parameter 'certificate.period_min' = {self.period_min} must be <= "
                f"certificate.period_max = {self.period_max}"
            )


@dataclass(frozen=True)
class ControllerParams:
    """config/control.yaml, section ``/**/wbrd_controller``."""

    controller: str = param("control law", choices=CONTROLLERS)
    adaptive: bool = param("eq. 48 adaptive K_a (bounded, with leakage)")
    disturbance_estimate: bool = param("false = ablation: rhohat_0 not used by the law")
    barrier: bool = param("BLF term (eq. 29-30 spirit) in the law")
    auto_start: bool = param("start the gait on the first valid measurement")
    exit_when_done: bool = param("exit 0 after `cycles`, exit 3 after a safe stop")
    cycles: int = param("gait cycles per start_gait (1 cycle = 2 phases)", ge=1, le=10000)
    duty_cap: int = param(
        "the largest |duty| the controller commands (the law saturates here and the observer "
        "is fed the capped duty); config/profiles/first_walk.yaml lowers it",
        "counts",
        ge=1,
        le=contract.DUTY_MAX,
    )
    require_arm: bool = param(
        "start_gait is refused until ~/arm has checked the preconditions (the hw and hil graphs set it)"
    )
    stale_limit: float = param(
        "no valid measurement for this long on the steady clock -> safe stop", "s", gt=0.0, le=60.0
    )
    max_invalid_frames: int = param(
        "consecutive NaN measurements tolerated (observer predicts)", ge=0, le=1000
    )
    watchdog_period: float = param(
        "steady-clock timer that checks for stale measurements", "s", gt=0.0, le=10.0
    )
    executor: str = param(
        "rclpy executor: events (rclpy.experimental.EventsExecutor: ~1 ms less from measurement "
        "to actuation) | single (SingleThreadedExecutor)",
        choices=("events", "single"),
    )
    nominal_mass_scale: float = param("nominal model masses = robot.link_masses x this", gt=0.0, le=10.0)
    nominal_gravity: bool = param("the nominal drift includes gravity G(x_a)")
    emf_compensation: str = param(
        "omega in the duty map: xhat_b | x_b* | 0", choices=("estimate", "reference", "none")
    )
    sampled_emf_model: bool = param("g^-1 = D_T, the inertia seen over one held period (controller.py)")
    disturbance_on_switch: str = param(
        "rho (and the PID integral) at the reset map", choices=("reset", "map")
    )
    gait: GaitParams = section("gait reference")
    supervisor: SupervisorParams = section("hybrid supervisor")
    arming: ArmingParams = section("the arm step's preconditions")
    stall: StallParams = section("stall guard")
    hadrc: HadrcParams = section("H-ADRC law and observer")
    baseline: BaselineParams = section("PD / PID baselines")
    certificate: CertificateParams = section("gain certificate")


_ROBOT_SECTIONS = frozenset(f.name for f in dataclasses.fields(RobotParams))


# Keys added after bags were first recorded, with the value that reproduces what the
# controller did before the key existed: a bag's recorded parameters lack them, and re-drive
# (wbrd_lab.redrive) fills them from here, not from today's defaults.
BEFORE_KEY_EXISTED: Dict[str, Any] = {
    "hadrc.error_source": "measurement",
    "executor": "single",
    "duty_cap": contract.DUTY_MAX,
    "require_arm": False,
    "arming.joint_margin_deg": 5.0,
    "arming.max_measurement_age": 0.5,
    "arming.max_board_state_age": 1.0,
    "stall.enabled": False,
    "stall.duty_fraction": 0.9,
    "stall.time": 1.0,
    "stall.min_motion_deg": 1.0,
}


def with_missing_keys(values: Mapping[str, Any]) -> Tuple[Dict[str, Any], List[str]]:
    """``values`` (nested) with the BEFORE_KEY_EXISTED keys it lacks filled in; the keys filled."""
    out = copy.deepcopy(dict(values))
    filled = []
    for key, value in BEFORE_KEY_EXISTED.items():
        *path, leaf = key.split(".")
        cur = out
        for k in path:
            cur = cur.setdefault(k, {})
        if leaf not in cur:
            cur[leaf] = value
            filled.append(key)
    return out, filled


def from_mapping(values: Mapping[str, Any], where: str = NODE) -> ControllerParams:
    """ControllerParams from a node's nested parameters (robot.yaml sections are skipped)."""
    return build(ControllerParams, {k: v for k, v in values.items() if k not in _ROBOT_SECTIONS}, where)


def load(
    extra_files: Iterable[str] = (), cfg_dir: Optional[Path] = None
) -> Tuple[ControllerParams, RobotConfig]:
    """robot.yaml + control.yaml + ``extra_files`` (later win), typed; errors name the file."""
    extra = [str(f) for f in extra_files]
    d = Path(cfg_dir) if cfg_dir else config_dir()
    files = [str(d / "robot.yaml"), str(d / contract.NODE_CONFIG[NODE]), *extra]
    merged = load_node_params(NODE, extra, d)
    try:
        return from_mapping(merged), RobotConfig.from_params(merged)
    except ConfigError as exc:
        m = re.search(r"parameter(?:\(s\))? '?([A-Za-z_][\w.]*)", str(exc))
        found = source_of(m.group(1), files, NODE) if m else []
        raise ConfigError(f"{found[-1] if found else ', '.join(files)}: {exc}") from None


def override(p: ControllerParams, changes: Mapping[str, Any]) -> ControllerParams:
    """A copy of ``p`` with dotted keys replaced (``{"hadrc.wo": [30.0] * 5}``), re-validated."""
    d = to_dict(p)
    for key, value in changes.items():
        *path, leaf = key.split(".")
        cur = d
        for k in path:
            cur = cur[k]
        if leaf not in cur:
            raise ConfigError(f"override: unknown parameter '{key}'")
        cur[leaf] = value
    return from_mapping(d, "override")
