"""The schema of ``config/robot.yaml`` (the ``/**`` section every node loads), pure.

Units as in the file: SI, angles in degrees where the key ends in ``_deg``;
:class:`wbrd_common.config.RobotConfig` converts once (radians, numpy arrays).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

from . import contract
from .typed_config import param, section

COLOUR_NAMES = ("orange", "green", "magenta", "blue")


@dataclass(frozen=True)
class ChainParams:
    joint_names: Tuple[str, ...] = param("joint names, rear to front (the contract's)", length=5)
    link_lengths: Tuple[float, ...] = param(
        "distance between neighbouring markers, rear tip .. front tip", "m", gt=0.0, length=6
    )
    link_masses: Tuple[float, ...] = param("link masses, rear .. front", "kg", gt=0.0, length=6)
    link_width: float = param("link body width along the joint axis", "m", gt=0.0)
    link_height: float = param("link body height", "m", gt=0.0)
    cup_height: float = param("suction cup height below each end link", "m", gt=0.0)
    cup_radius: float = param("suction cup radius", "m", gt=0.0)
    joint_lower_deg: Tuple[float, ...] = param(
        "Table 1 lower joint limits, body numbering", "deg", ge=-180.0, le=180.0, length=5
    )
    joint_upper_deg: Tuple[float, ...] = param(
        "Table 1 upper joint limits, body numbering", "deg", ge=-180.0, le=180.0, length=5
    )
    joint_margin_deg: float = param("sampling margin kept inside the limits", "deg", ge=0.0, lt=45.0)


@dataclass(frozen=True)
class MotorSection:
    """DC gear motor + driver, SI (``motor``): the one motor section every package uses (the
    controller's duty map, the nominal motor model, the twin's motors)."""

    supply_voltage: float = param("H-bridge supply at full duty", "V", gt=0.0)
    resistance: float = param("armature resistance", "ohm", gt=0.0)
    torque_constant: float = param("motor torque constant", "N m/A", gt=0.0)
    back_emf_constant: float = param("motor back-EMF constant", "V s/rad", gt=0.0)
    gear_ratio: float = param("gear ratio N", "", gt=0.0)
    gear_efficiency: float = param("gearbox efficiency", "", gt=0.0, le=1.0)
    rotor_inertia: float = param("rotor inertia, motor side", "kg m^2", gt=0.0)
    current_limit: float = param("driver current limit", "A", gt=0.0)
    coulomb_friction: float = param("Coulomb friction at the output (nominal)", "N m", ge=0.0)
    viscous_friction: float = param("viscous friction at the output (nominal)", "N m s/rad", ge=0.0)

    @property
    def duty_max(self) -> int:
        """8-bit PWM (paper Algorithm 2, Remark 5): the contract's DUTY_MAX, not a config value."""
        return contract.DUTY_MAX

    @property
    def stall_torque(self) -> float:
        """Output torque at zero speed and full duty, with the driver's current limit."""
        i = min(self.supply_voltage / self.resistance, self.current_limit)
        return self.gear_efficiency * self.gear_ratio * self.torque_constant * i

    @property
    def reflected_inertia(self) -> float:
        return self.rotor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class RatesSection:
    control_period: float = param("control update period (paper section 8)", "s", gt=0.0, le=1.0)
    physics_rate: float = param("twin physics rate", "Hz", ge=100.0, le=100000.0)


@dataclass(frozen=True)
class MarkersSection:
    colours: Tuple[str, ...] = param(
        "marker colours rear tip, joint 1..5, front tip", length=7, choices=COLOUR_NAMES
    )
    radius: float = param("marker disc radius", "m", gt=0.0)
    rgb_orange: Tuple[float, ...] = param("twin render colour", "RGB 0..1", ge=0.0, le=1.0, length=3)
    rgb_green: Tuple[float, ...] = param("twin render colour", "RGB 0..1", ge=0.0, le=1.0, length=3)
    rgb_magenta: Tuple[float, ...] = param("twin render colour", "RGB 0..1", ge=0.0, le=1.0, length=3)
    rgb_blue: Tuple[float, ...] = param("twin render colour", "RGB 0..1", ge=0.0, le=1.0, length=3)


@dataclass(frozen=True)
class RobotParams:
    """config/robot.yaml, section ``/**``."""

    robot: ChainParams = section("geometry, masses, Table 1 limits")
    motor: MotorSection = section("DC gear motor + driver, one per joint")
    rates: RatesSection = section("control and physics rates")
    markers: MarkersSection = section("marker layout for the camera")
