"""Vision parameters (config/vision.yaml + robot.yaml) as one plain, validated object.

No rclpy: the node passes the nested dict it got from ``wbrd_common.ros.declare_params``;
tests and the CLI pass ``wbrd_common.config.load_node_params("wbrd_camera")``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from wbrd_common.config import ConfigError, RobotConfig, load_node_params

NODE_NAME = "wbrd_camera"
_RULE = re.compile(r"^\s*P([123])\s*([<>]=?)\s*(\d+(?:\.\d+)?)\s*$")


def parse_rule(text: str) -> Tuple[Tuple[int, str, float], ...]:
    """'P3<10 and P1>180' -> ((2, '<', 10.0), (0, '>', 180.0)) (0-based RGB channel)."""
    terms = []
    for part in str(text).split(" and "):
        m = _RULE.match(part)
        if not m:
            raise ConfigError(f"literal rule {text!r}: expected terms like 'P3<10 and P1>180'")
        terms.append((int(m.group(1)) - 1, m.group(2), float(m.group(3))))
    return tuple(terms)


@dataclass(frozen=True)
class Calibration:
    """Intrinsics, plane homography and zero offsets (all optional)."""

    camera_matrix: Optional[np.ndarray] = None     # 3x3
    dist_coeffs: Optional[np.ndarray] = None       # (k,)
    homography: Optional[np.ndarray] = None        # 3x3, undistorted px -> plane (x fwd, z up) m
    zero_offsets: np.ndarray = field(default_factory=lambda: np.zeros(5))   # rad

    @classmethod
    def from_params(cls, c: Mapping[str, Any]) -> "Calibration":
        def mat(key, n):
            v = np.asarray(c.get(key, [0.0] * n), dtype=float).ravel()
            if v.size != n or not np.all(np.isfinite(v)):
                raise ConfigError(f"calibration.{key} must have {n} finite numbers")
            return None if not np.any(v) else v.reshape(3, 3)

        k = mat("camera_matrix", 9)
        d = np.asarray(c.get("dist_coeffs", [0.0] * 5), dtype=float).ravel()
        h = mat("homography", 9)
        z = np.deg2rad(np.asarray(c.get("zero_offsets_deg", [0.0] * 5), dtype=float).ravel())
        if z.shape != (5,) or not np.all(np.isfinite(z)):
            raise ConfigError("calibration.zero_offsets_deg must have 5 finite numbers")
        if h is not None and abs(np.linalg.det(h)) < 1e-15:
            raise ConfigError("calibration.homography is singular")
        return cls(camera_matrix=k, dist_coeffs=d if k is not None else None, homography=h,
                   zero_offsets=z)


@dataclass(frozen=True)
class VisionConfig:
    """Everything the pipeline needs (robot facts + thresholds), validated once."""

    colours: Tuple[str, ...]              # chain order rear tip .. front tip
    link_lengths: np.ndarray              # m, between neighbouring markers
    marker_radius: float                  # m
    lower: np.ndarray                     # joint limits, rad (used only to pick rebuild solutions)
    upper: np.ndarray
    hsv_ranges: Dict[str, Tuple[int, int]]
    s_min: int
    v_min: int
    blobs: Dict[str, float]
    chain: Dict[str, float]
    tracking: Dict[str, float]
    literal_rules: Dict[str, Tuple[Tuple[int, str, float], ...]]
    literal_close: Tuple[str, ...]
    literal_kernel: int
    calibration: Calibration

    @property
    def palette(self) -> Tuple[str, ...]:
        """Distinct marker colours, in first-seen chain order (index = colour id)."""
        out = []
        for c in self.colours:
            if c not in out:
                out.append(c)
        return tuple(out)

    @classmethod
    def from_params(cls, params: Mapping[str, Any], robot: Optional[RobotConfig] = None) -> "VisionConfig":
        robot = robot or RobotConfig.from_params(params)
        hsv = params.get("hsv", {})
        ranges = {}
        for c in set(robot.marker_colours):
            if c not in hsv:
                raise ConfigError(f"hsv.{c} (hue window) missing in vision.yaml")
            win = [int(x) for x in hsv[c]] if isinstance(hsv[c], (list, tuple)) else []
            if len(win) != 2 or not (0 <= win[0] <= win[1] <= 179):
                raise ConfigError(f"hsv.{c} must be [lo, hi] within 0..179, got {hsv[c]!r}")
            ranges[c] = (win[0], win[1])
        items = sorted(ranges.items(), key=lambda kv: kv[1][0])
        for (a, ra), (b, rb) in zip(items, items[1:]):
            if rb[0] <= ra[1]:
                raise ConfigError(f"hsv hue windows of {a} and {b} overlap")
        blobs = {k: float(v) for k, v in params.get("blobs", {}).items()}
        chain = {k: float(v) for k, v in params.get("chain", {}).items()}
        tracking = {k: float(v) for k, v in params.get("tracking", {}).items()}
        for name, d, keys in (("blobs", blobs, ("expected_diameter_frac", "area_min_factor", "area_max_factor",
                                                "merged_factor", "partial_factor", "fill_min", "aspect_max",
                                                "ambiguous_frac", "morph_kernel", "detect_min_diameter_px",
                                                "max_per_colour_extra")),
                              ("chain", chain, ("length_tol", "length_sigma", "scale_prior_sigma",
                                                "missing_penalty", "ambiguity_margin", "rebuild", "rebuild_max_err_deg",
                                                "rebuild_max_age", "rebuild_neighbour_area", "rebuild_min_prev_deg", "centroid_sigma_px")),
                              ("tracking", tracking, ("enabled", "window_factor", "reacquire_every"))):
            for k in keys:
                if k not in d:
                    raise ConfigError(f"{name}.{k} missing in vision.yaml")
        if not 0 < blobs["expected_diameter_frac"] < 0.5:
            raise ConfigError("blobs.expected_diameter_frac must be in (0, 0.5)")
        lit = params.get("literal", {})
        rules = {c: parse_rule(lit[c]) for c in set(robot.marker_colours) if c in lit}
        return cls(
            colours=tuple(robot.marker_colours), link_lengths=np.asarray(robot.link_lengths, float),
            marker_radius=robot.marker_radius, lower=robot.lower, upper=robot.upper,
            hsv_ranges=ranges, s_min=int(hsv.get("s_min", 90)), v_min=int(hsv.get("v_min", 55)),
            blobs=blobs, chain=chain, tracking=tracking, literal_rules=rules,
            literal_close=tuple(lit.get("close_colours", ("orange",))),
            literal_kernel=int(lit.get("kernel", 3)),
            calibration=Calibration.from_params(params.get("calibration", {})),
        )


def load_vision_config(extra_files: Sequence[str] = (), overrides: Optional[Mapping[str, Any]] = None) -> VisionConfig:
    """robot.yaml + vision.yaml (+ e.g. a calibration file), optionally with nested overrides."""
    params = load_node_params(NODE_NAME, extra_files)
    if overrides:
        from wbrd_common.config import merge  # same merge rule as the files

        params = merge(params, overrides)
    return VisionConfig.from_params(params)


def deg(x) -> np.ndarray:
    return np.rad2deg(np.asarray(x, dtype=float))


__all__ = ["VisionConfig", "Calibration", "load_vision_config", "parse_rule", "NODE_NAME"]
