"""The twin's parameters (no rclpy): the schema (config/sim.yaml, section ``wbrd_sim``,
typed: :class:`SimParams`, built by :func:`sim_config`) and the loader.

``load_sim_params(scenario)`` = config/robot.yaml + config/sim.yaml + an optional scenario
file (``config/scenarios/*.yaml``, ROS params YAML keyed ``/**/wbrd_sim:``; later files win, so
a scenario overrides any parameter, including the ``motor``/``robot`` facts of the plant).
The node receives the same nested dict from its declared ROS parameters. A scenario is
merged over sim.yaml before the parameters are built, so a scenario key is checked exactly
like a sim.yaml key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Tuple

from wbrd_common import config as cfg
from wbrd_common.config import merge  # noqa: F401  (re-exported for the node and tests)
from wbrd_common.robot_params import RobotParams
from wbrd_common.scenarios import resolve_scenario  # noqa: F401  (the one lookup, re-exported)
from wbrd_common.typed_config import build, key_tree, param, section

NODE = "wbrd_sim"
MEASUREMENTS = ("image", "joint_states")
CAMERA_FOLLOW = ("fixed", "dolly")
COULOMB_MODELS = ("smooth", "constraint")


@dataclass(frozen=True)
class CameraParams:
    width: int = param("image width", "px", ge=16, le=4096)
    height: int = param("image height", "px", ge=16, le=4096)
    fov_deg: float = param("vertical field of view (pybullet convention)", "deg", gt=1.0, lt=170.0)
    eye: Tuple[float, ...] = param("camera position, world", "m", length=3)
    target: Tuple[float, ...] = param("point looked at, world", "m", length=3)
    near: float = param("near clip plane", "m", gt=0.0)
    far: float = param("far clip plane", "m", gt=0.0)
    light_direction: Tuple[float, ...] = param("towards the light, world", "", length=3)
    noise_std: float = param("Gaussian image noise, seeded", "counts (0..255)", ge=0.0, le=100.0)
    follow: str = param(
        "fixed: eye/target as given; dolly: eye and target move along world x with the "
        "chain's middle (keeps the first frame's framing)",
        choices=CAMERA_FOLLOW,
    )
    roi: bool = param(
        "render only the robot's box (its links' bounds + roi_margin, projected) over a "
        "background of the static scene rendered once; pixel-identical to a full render"
    )
    roi_margin: float = param(
        "added to the robot's bounds for the ROI (markers overhang)", "m", ge=0.0, le=1.0
    )
    supersample: int = param(
        "render at this many times the width and height and average each SxS block "
        "(anti-aliasing: a real camera integrates the light over each pixel); 1 = off",
        "",
        ge=1,
        le=4,
    )


@dataclass(frozen=True)
class PumpParams:
    contact_threshold: float = param(
        "floor normal force before a commanded pump seals; also the on-floor flag", "N", gt=0.0
    )
    max_force: float = param("strength of the pump's fixed constraint", "N", gt=0.0)
    pull_off_limit: float = param("seal lost when pulled up harder (0 = never)", "N", ge=0.0)
    peel_moment_limit: float = param(
        "seal lost when the pitch moment at the cup exceeds it (0 = never)", "N m", ge=0.0
    )
    vacuum_level_kpa: float = param(
        "vacuum a pumped cup resting on the floor reaches", "kPa", gt=0.0, le=101.0
    )
    vacuum_tau: float = param(
        "time constant of the vacuum rising (pump on, cup resting), leaking "
        "(open cup) and venting (pump off)",
        "s",
        gt=0.0,
        le=10.0,
    )
    seal_on_kpa: float = param(
        "the cup seals (constraint, sensor: sealed) at this vacuum", "kPa", gt=0.0, le=101.0
    )
    seal_off_kpa: float = param(
        "the sensor reports unsealed at or below this vacuum (hysteresis)", "kPa", ge=0.0, le=101.0
    )
    seal_tilt_deg: float = param(
        "a cup rests (can build vacuum) only with its face within this tilt of the floor",
        "deg",
        gt=0.0,
        le=45.0,
    )


@dataclass(frozen=True)
class PlantParams:
    gravity: float = param("gravity", "m/s^2", ge=0.0, le=30.0)
    solver_iterations: int = param("pybullet solver iterations", "", ge=1, le=1000)
    floor_friction: float = param("lateral friction floor / cups / links", "", ge=0.0, le=5.0)
    settle_steps: int = param("physics steps with locked joints at reset before t = 0", "", ge=0, le=100000)
    coulomb_model: str = param(
        "smooth: F_c tanh(w/w_s); constraint: zero-velocity motor limited to F_c", choices=COULOMB_MODELS
    )
    pump: PumpParams = section("vacuum pumps")


@dataclass(frozen=True)
class ErrorParams:
    mass_scale: Tuple[float, ...] = param(
        "plant link masses = robot.link_masses x this", "", gt=0.0, length=6
    )
    length_scale: Tuple[float, ...] = param(
        "plant link lengths = robot.link_lengths x this", "", gt=0.0, length=6
    )
    friction_scale: float = param("multiplies the motors' Coulomb and viscous friction", "", ge=0.0)
    backlash_deg: float = param("total lost motion per gearbox, at the output", "deg", ge=0.0, le=20.0)
    dead_zone: float = param("duty below which a motor gets no voltage", "counts", ge=0.0, le=255.0)
    pulse_rate: float = param("random external torque pulses (Poisson, seeded)", "1/s", ge=0.0)
    pulse_torque: float = param("magnitude of a random pulse (random sign and joint)", "N m", ge=0.0)
    pulse_duration: float = param("duration of every pulse", "s", gt=0.0)
    pulse_time: float = param("one scheduled pulse at this sim time (< 0 = none)", "s")
    pulse_joint: int = param("body joint of the scheduled pulse", "", ge=1, le=5)
    pulse_value: float = param("signed torque of the scheduled pulse", "N m")
    pulses: str = param(
        "scheduled torque pulses, '; '-separated, each 'JOINT TORQUE START DURATION CLOCK' "
        "(body joint 1..5, N m signed, s, s, CLOCK = absolute (sim time) or phase (from the "
        "start of EVERY phase: a cup released)); empty = none"
    )
    coulomb_scale: float = param(
        "multiplies the motors' Coulomb friction only (x friction_scale)", "", ge=0.0
    )
    viscous_scale: float = param(
        "multiplies the motors' viscous friction only (x friction_scale)", "", ge=0.0
    )
    joint_backlash_deg: Tuple[float, ...] = param(
        "per-joint lost motion added to backlash_deg", "deg", ge=0.0, le=20.0, length=5
    )
    joint_dead_zone: Tuple[float, ...] = param(
        "per-joint dead zone added to dead_zone", "counts", ge=0.0, le=255.0, length=5
    )
    jam_joint: int = param(
        "a jammed gearbox: this body joint (1..5) is held where it is from jam_time on; 0 = none",
        "",
        ge=0,
        le=5,
    )
    jam_time: float = param("sim time the jam_joint jams at", "s", ge=0.0)
    camera_noise_deg: float = param(
        "image measurement: the chain is drawn with N(0, this) on every joint "
        "(marker jitter in degrees-equivalent; the plant is put back exactly)",
        "deg",
        ge=0.0,
        le=10.0,
    )


@dataclass(frozen=True)
class RandomParams:
    """Randomised plants (Monte Carlo): with ``enabled`` the twin draws its errors from these
    ranges ([lo, hi], uniform) with ``seed`` at construction, REPLACING the errors section's
    values of the same meaning (wbrd_sim.randomise)."""

    enabled: bool = param("draw the plant's errors from the ranges below at construction")
    seed: int = param("seeds the draw (same seed = same plant)", "", ge=0)
    mass_scale: Tuple[float, ...] = param("per link mass scale range", "", gt=0.0, length=2)
    coulomb_scale: Tuple[float, ...] = param("Coulomb friction scale range", "", ge=0.0, length=2)
    viscous_scale: Tuple[float, ...] = param("viscous friction scale range", "", ge=0.0, length=2)
    backlash_deg: Tuple[float, ...] = param("per-joint backlash range", "deg", ge=0.0, le=20.0, length=2)
    dead_zone: Tuple[float, ...] = param("per-joint dead-zone range", "counts", ge=0.0, le=255.0, length=2)
    camera_noise_deg: Tuple[float, ...] = param(
        "camera noise range (degrees-equivalent)", "deg", ge=0.0, le=10.0, length=2
    )
    pulses_per_phase: Tuple[int, ...] = param(
        "number of phase-relative torque pulses range", "", ge=0, le=20, length=2
    )
    pulse_torque: Tuple[float, ...] = param(
        "pulse magnitude range (random sign and joint)", "N m", ge=0.0, length=2
    )
    pulse_start: Tuple[float, ...] = param("pulse start range, from the phase's start", "s", ge=0.0, length=2)
    pulse_duration: Tuple[float, ...] = param("pulse duration range", "s", gt=0.0, length=2)


@dataclass(frozen=True)
class HilParams:
    link: str = param(
        "empty: the twin takes `actuation` (sim mode); a path: the twin serves the board "
        "protocol on a pty linked there and takes only serial frames (HIL mode)"
    )
    watchdog: float = param("the twin's board watchdog (as the TIVA firmware's)", "s", gt=0.0, le=5.0)
    telemetry_rate: float = param("the twin's board: unsolicited telemetry rate", "Hz", gt=0.0, le=1000.0)
    board: str = param(
        "empty: the twin is the board (the Python board core); qemu | tm4c-emu | a serial "
        "device: the firmware is the board, the twin a transparent tap between the link and it "
        "(wbrd_sim.board_tap)"
    )
    firmware: str = param("hil.board qemu / tm4c-emu: the ELF it runs (empty: firmware/build/<target>/)")


@dataclass(frozen=True)
class SimParams:
    """config/sim.yaml ``/**/wbrd_sim``."""

    measurement: str = param(
        "image: camera images through the vision node; joint_states: noisy "
        "ground truth straight to the controller",
        choices=MEASUREMENTS,
    )
    camera: CameraParams = section("the twin's side camera")
    seed: int = param("seeds noise and random torque pulses", "", ge=0)
    scenario: str = param(
        "scenario file (path or name in config/scenarios/), loaded at start and by "
        "~/load_scenario; empty = none",
        dynamic=True,
    )
    real_time_factor: float = param(
        "0 = lock-step as fast as possible, 1 = paced to the wall clock", "", ge=0.0, le=100.0
    )
    command_timeout: float = param(
        "wall-clock wait for the actuation stamped t_k (then a missed tick)", "s", gt=0.0, le=60.0
    )
    start_timeout: float = param(
        "wall-clock wait for the first tick's actuation when a controller is awaited "
        "(wait_for_controller): endpoints may still be matching; then a missed tick",
        "s",
        gt=0.0,
        le=600.0,
    )
    resend_after: float = param(
        "no actuation for this long (wall clock): the same measurement is sent again (same stamp)",
        "s",
        gt=0.0,
        le=60.0,
    )
    latency: float = param(
        "sim time between an actuation's arrival and its duties' application", "s", ge=0.0, le=1.0
    )
    wait_for_controller: bool = param("do not tick until an actuation publisher is matched")
    diagnostics_every: int = param("ticks between /diagnostics messages", "", ge=1)
    max_ticks: int = param("> 0: exit after this many ticks; 0 = run until stopped", "", ge=0)
    noise_std_deg: float = param(
        "measurement joint_states: Gaussian noise on the angles", "deg", ge=0.0, le=10.0
    )
    plant: PlantParams = section("pybullet plant")
    hil: HilParams = section("hardware-in-the-loop: the twin behind the serial link as robot + board")
    errors: ErrorParams = section("unmodelled dynamics (the plant differs from robot.yaml)")
    random: RandomParams = section("randomised plants for Monte Carlo (replace the errors drawn)")


PULSE_CLOCKS = ("absolute", "phase")


def parse_pulses(text: str) -> Tuple[Tuple[int, float, float, float, str], ...]:
    """``errors.pulses`` -> ((joint 1..5, torque N m, start s, duration s, clock), ...).
    ValueError naming the bad entry."""
    out = []
    for raw in (text or "").split(";"):
        entry = raw.strip()
        if not entry:
            continue
        parts = entry.split()
        try:
            if len(parts) != 5:
                raise ValueError("needs 5 fields")
            j, tau, start, dur, clock = (
                int(parts[0]),
                float(parts[1]),
                float(parts[2]),
                float(parts[3]),
                parts[4],
            )
            if not 1 <= j <= 5 or start < 0 or dur <= 0 or clock not in PULSE_CLOCKS:
                raise ValueError("joint 1..5, start >= 0, duration > 0, clock absolute|phase")
        except ValueError as exc:
            raise ValueError(
                f"errors.pulses: bad entry {entry!r} ({exc}); expected "
                f"'JOINT TORQUE START DURATION absolute|phase'"
            ) from None
        out.append((j, tau, start, dur, clock))
    return tuple(out)


_ROBOT_KEYS = set(key_tree(RobotParams))


def sim_config(params: Mapping[str, Any], where: str = "wbrd_sim (config/sim.yaml + scenario)") -> SimParams:
    """The typed twin parameters from a node's nested parameters (robot.yaml sections aside)."""
    return build(SimParams, {k: v for k, v in params.items() if k not in _ROBOT_KEYS}, where)


def load_sim_params(
    scenario: Optional[str] = None, overrides: Optional[Mapping[str, Any]] = None
) -> Dict[str, Any]:
    extra = []
    if scenario:
        extra.append(resolve_scenario(scenario))
    params = cfg.load_node_params(NODE, extra_files=extra)
    if overrides:
        params = merge(params, overrides)
    return params
