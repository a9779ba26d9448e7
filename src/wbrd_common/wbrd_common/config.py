"""Reading the ROS parameter files in ``config/`` without rclpy, and the robot facts.

The files are ordinary ROS 2 ``--params-file`` YAML: a ``/**`` section for facts every
node shares (``robot.yaml``) and one section per node name. Pure modules and tests read
them here (the file reading itself is ``param_files``, re-exported); nodes receive the same
values as declared ROS parameters (``wbrd_common.ros``). :class:`RobotConfig` is
``robot.yaml`` in SI units (schema: ``robot_params.RobotParams``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence

import numpy as np

from . import contract
from .errors import ConfigError  # noqa: F401  (re-exported: wbrd_common.config.ConfigError)
from .param_files import (  # noqa: F401  (re-exported: the file reading every package uses)
    config_dir,
    flatten,
    load_node_params,
    load_param_file,
    merge,
    unflatten,
)
from .robot_params import MotorSection, RobotParams
from .typed_config import build_subset


@dataclass(frozen=True)
class RobotConfig:
    """Robot facts from config/robot.yaml in SI units (angles in rad)."""

    joint_names: tuple
    link_lengths: np.ndarray
    link_masses: np.ndarray
    link_width: float
    link_height: float
    cup_height: float
    cup_radius: float
    lower: np.ndarray
    upper: np.ndarray
    margin: float
    motor: MotorSection
    control_period: float
    physics_rate: float
    marker_colours: tuple
    marker_radius: float
    marker_rgb: Dict[str, tuple]

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> RobotConfig:
        """From a node's nested parameters: the robot.yaml sections (robot, motor, rates,
        markers) are validated by ``robot_params.RobotParams``; other keys are ignored."""
        p = build_subset(RobotParams, params, "config/robot.yaml")
        r, m = p.robot, p.markers
        if r.joint_names != contract.JOINT_NAMES:
            raise ConfigError(f"config/robot.yaml: robot.joint_names must be {list(contract.JOINT_NAMES)}")
        lower = np.deg2rad(np.asarray(r.joint_lower_deg, float))
        upper = np.deg2rad(np.asarray(r.joint_upper_deg, float))
        if np.any(lower >= upper):
            raise ConfigError("config/robot.yaml: robot.joint_lower_deg must be below joint_upper_deg")
        if m.colours == m.colours[::-1]:
            raise ConfigError("config/robot.yaml: markers.colours must not read the same from both ends")
        rgb = {c: tuple(getattr(m, f"rgb_{c}")) for c in set(m.colours)}
        return cls(
            joint_names=r.joint_names,
            link_lengths=np.asarray(r.link_lengths, float),
            link_masses=np.asarray(r.link_masses, float),
            link_width=r.link_width,
            link_height=r.link_height,
            cup_height=r.cup_height,
            cup_radius=r.cup_radius,
            lower=lower,
            upper=upper,
            margin=math.radians(r.joint_margin_deg),
            motor=p.motor,
            control_period=p.rates.control_period,
            physics_rate=p.rates.physics_rate,
            marker_colours=m.colours,
            marker_radius=m.radius,
            marker_rgb=rgb,
        )

    @property
    def total_length(self) -> float:
        return float(self.link_lengths.sum())

    @property
    def total_mass(self) -> float:
        return float(self.link_masses.sum())


def load_robot(cfg_dir: Optional[Path] = None) -> RobotConfig:
    """The robot facts every package shares."""
    cfg_dir = Path(cfg_dir) if cfg_dir else config_dir()
    return RobotConfig.from_params(load_param_file(cfg_dir / "robot.yaml", "any"))


def as_array(values: Sequence[float], n: int = contract.N_JOINTS, name: str = "value") -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (n,):
        raise ConfigError(f"{name} must have {n} entries, got {len(v)}")
    return v
