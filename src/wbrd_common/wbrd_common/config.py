"""Reading the ROS parameter files in ``config/`` without rclpy.

The files are ordinary ROS 2 ``--params-file`` YAML: a ``/**`` section for facts every
node shares (``robot.yaml``) and one section per node name. Pure modules and tests read
them here; nodes receive the same values as declared ROS parameters (``wbrd_common.ros``).
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence

import numpy as np
import yaml

from . import contract
from .errors import ConfigError  # noqa: E402  (re-exported: wbrd_common.config.ConfigError)


def config_dir() -> Path:
    """Where the parameter files live.

    ``$WBRD_CONFIG_DIR`` if set; else the repository's ``config/`` (source checkout, editable
    or symlink install); else ``share/wbrd_common/config`` of an installed workspace.
    """
    env = os.environ.get("WBRD_CONFIG_DIR")
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "robot.yaml").is_file() and (parent / "src").is_dir():
            return parent / "config"
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("wbrd_common")) / "config"
    except Exception as exc:  # pragma: no cover - depends on the install
        raise ConfigError("cannot find config/: set WBRD_CONFIG_DIR") from exc


def _merge(dst: Dict[str, Any], src: Mapping[str, Any]) -> Dict[str, Any]:
    """Merge ``src`` into ``dst`` in place (nested mappings merged, later values win)."""
    for key, val in src.items():
        if isinstance(val, Mapping) and isinstance(dst.get(key), dict):
            _merge(dst[key], val)
        else:
            dst[key] = copy.deepcopy(dict(val) if isinstance(val, Mapping) else val)
    return dst


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> Dict[str, Any]:
    """A nested copy of ``base`` with ``over`` merged in (over wins): the rule by which
    later parameter files override earlier ones."""
    return _merge(copy.deepcopy(dict(base)), over)


def _section_matches(key: str, node_name: str) -> bool:
    key = key.strip("/")
    return key in ("**", node_name) or key.endswith("/" + node_name) or key == "**/" + node_name


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml: ~10x faster to parse
_YAML_CACHE: Dict[tuple, Any] = {}


def _read_yaml(path: Path) -> Any:
    """A YAML file's document (a fresh copy), parsed once per content: a process reads
    robot.yaml once for every node configuration it builds."""
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    doc = _YAML_CACHE.get(key)
    if doc is None:
        with open(path) as fh:
            doc = yaml.load(fh, Loader=_LOADER) or {}
        if len(_YAML_CACHE) > 64:
            _YAML_CACHE.clear()
        _YAML_CACHE[key] = doc
    return copy.deepcopy(doc)


def load_param_file(path: os.PathLike | str, node_name: str) -> Dict[str, Any]:
    """Nested parameters of ``node_name`` in one file (``/**`` first, then the node's)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"parameter file not found: {path}")
    doc = _read_yaml(path)
    if not isinstance(doc, Mapping):
        raise ConfigError(f"{path}: top level must be a mapping of node names")
    out: Dict[str, Any] = {}
    keys = sorted(doc, key=lambda k: 0 if str(k).strip("/") == "**" else 1)
    for key in keys:
        if _section_matches(str(key), node_name):
            sec = doc[key]
            if not isinstance(sec, Mapping) or "ros__parameters" not in sec:
                raise ConfigError(f"{path}: section {key!r} has no ros__parameters")
            _merge(out, sec["ros__parameters"] or {})
    return out


def load_node_params(
    node_name: str, extra_files: Iterable[os.PathLike | str] = (), cfg_dir: Optional[Path] = None
) -> Dict[str, Any]:
    """robot.yaml + the node's own file + extra files (later files win)."""
    cfg_dir = Path(cfg_dir) if cfg_dir else config_dir()
    files = [cfg_dir / "robot.yaml"]
    own = contract.NODE_CONFIG.get(node_name)
    if own:
        files.append(cfg_dir / own)
    files.extend(Path(f) for f in extra_files)
    out: Dict[str, Any] = {}
    for f in files:
        _merge(out, load_param_file(f, node_name))
    return out


def flatten(params: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    """{'robot': {'link_lengths': [...]}} -> {'robot.link_lengths': [...]} (ROS names)."""
    out: Dict[str, Any] = {}
    for key, val in params.items():
        name = f"{prefix}{key}"
        if isinstance(val, Mapping):
            out.update(flatten(val, name + "."))
        else:
            out[name] = val
    return out


def unflatten(flat: Mapping[str, Any]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for name, val in flat.items():
        cur = out
        parts = name.split(".")
        for p in parts[:-1]:
            cur = cur.setdefault(p, {})
        cur[parts[-1]] = val
    return out


@dataclass(frozen=True)
class MotorParams:
    """DC gear motor + driver, SI (config/robot.yaml ``motor``; schema
    ``robot_params.MotorSection``). The PWM resolution is the contract's ``DUTY_MAX``."""

    supply_voltage: float
    resistance: float
    torque_constant: float
    back_emf_constant: float
    gear_ratio: float
    gear_efficiency: float
    rotor_inertia: float
    current_limit: float
    coulomb_friction: float
    viscous_friction: float

    @classmethod
    def from_params(cls, p: Mapping[str, Any]) -> MotorParams:
        """From the nested ``motor`` section, validated by its schema."""
        from .robot_params import MotorSection
        from .typed_config import build

        sec = build(MotorSection, p, "config/robot.yaml", prefix="motor.")
        return cls(**{f: getattr(sec, f) for f in cls.__dataclass_fields__})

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
    motor: MotorParams
    control_period: float
    physics_rate: float
    marker_colours: tuple
    marker_radius: float
    marker_rgb: Dict[str, tuple]

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> RobotConfig:
        """From a node's nested parameters: the robot.yaml sections (robot, motor, rates,
        markers) are validated by ``robot_params.RobotParams``; other keys are ignored."""
        from .robot_params import RobotParams
        from .typed_config import build_subset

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
            motor=MotorParams(**{f: getattr(p.motor, f) for f in MotorParams.__dataclass_fields__}),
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
