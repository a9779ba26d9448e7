"""The camera node's parameters: the schema (config/vision.yaml, section ``wbrd_camera``,
typed) and :class:`VisionConfig`, the one validated object the pipeline's cores take (robot
facts + the typed sections). Pure.

No rclpy: the node passes the nested dict it got from ``wbrd_common.ros.declare_params``;
tests and the CLI pass ``wbrd_common.config.load_node_params("wbrd_camera")``.

``VisionMethod`` names the marker pipeline in use (parameter ``method``): ``hsv`` is this
package's pipeline (Algorithm 1 done right), ``literal`` the paper's Algorithm 1 as printed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from wbrd_common.config import ConfigError, RobotConfig, load_node_params, merge
from wbrd_common.robot_params import RobotParams
from wbrd_common.typed_config import build, key_tree, param, section, to_dict

NODE_NAME = "wbrd_camera"
SOURCES = ("topic", "v4l2", "video", "folder", "bag")
_RULE = re.compile(r"^\s*P([123])\s*([<>]=?)\s*(\d+(?:\.\d+)?)\s*$")


class VisionMethod(str, Enum):
    HSV = "hsv"
    LITERAL = "literal"


def _hue(doc: str):
    return param(f"{doc} hue window [lo, hi]", "OpenCV hue 0..179", ge=0, le=179, length=2)


@dataclass(frozen=True)
class HsvParams:
    s_min: int = param("minimum saturation of a marker pixel", "0..255", ge=0, le=255)
    v_min: int = param("minimum value (brightness) of a marker pixel", "0..255", ge=0, le=255)
    auto_white_balance: bool = param(
        "grey-world white balance per frame (floor median -> grey), after calibration.white_balance"
    )
    wb_deadband: float = param(
        "automatic gains all within 1 +- this are not applied (a near-grey floor "
        "keeps the calibrated balance)",
        "",
        ge=0.0,
        lt=1.0,
    )
    wb_max_gain: float = param("clip of each automatic white-balance gain to [1/x, x]", "", ge=1.0, le=4.0)
    orange: Tuple[int, ...] = _hue("orange")
    green: Tuple[int, ...] = _hue("green")
    magenta: Tuple[int, ...] = _hue("magenta")
    blue: Tuple[int, ...] = _hue("blue")


@dataclass(frozen=True)
class BlobParams:
    expected_diameter_frac: float = param(
        "expected marker diameter / image width (prior)", "", gt=0.0, lt=0.5
    )
    area_min_factor: float = param("smaller blobs (x the expected disc area) are noise", "", gt=0.0)
    area_max_factor: float = param("larger blobs are clutter", "", gt=0.0)
    merged_factor: float = param("area above this x the frame's marker area: two markers merged", "", gt=1.0)
    partial_factor: float = param("area below this x the marker area: partly hidden", "", gt=0.0, le=1.0)
    fill_min: float = param("area / bounding-box area", "", gt=0.0, le=1.0)
    aspect_max: float = param("bounding-box aspect ratio", "", ge=1.0)
    ambiguous_frac: float = param("pixels of another marker colour beside the blob / its area", "", ge=0.0)
    morph_kernel: int = param("opening then closing kernel at detection scale (0 = off)", "px", ge=0, le=31)
    detect_min_diameter_px: float = param(
        "detect on an image downscaled until markers are this big", "px", gt=0.0
    )
    max_per_colour_extra: int = param("candidates kept per colour beyond the chain's count", "", ge=0, le=20)
    arc_max_area: float = param(
        "blobs below this x the marker area get a rim circle fit (kept as they are "
        "if it fails and they are above partial_factor)",
        "",
        gt=0.0,
        le=1.0,
    )
    arc_min_area: float = param(
        "partly hidden blobs down to this x the marker area get a rim circle fit", "", gt=0.0, le=1.0
    )
    arc_min_span_deg: float = param(
        "visible rim needed for the circle fit of a partly hidden marker", "deg", gt=0.0, le=360.0
    )
    arc_min_radius_px: float = param("markers smaller than this (radius) get no rim fit", "px", gt=0.0)


@dataclass(frozen=True)
class ChainParams:
    length_tol: float = param("|link length / (scale x L) - 1| above this: wrong pairing", "", gt=0.0, lt=1.0)
    length_sigma: float = param("expected relative length noise (assignment cost)", "", gt=0.0)
    scale_prior_sigma: float = param("log-scale prior from marker size / previous frame", "", gt=0.0)
    missing_penalty: float = param("cost of leaving a chain position empty", "", ge=0.0)
    ambiguity_margin: float = param("another assignment within this cost of the best: ambiguous", "", ge=0.0)
    rebuild: bool = param("rebuild a single hidden interior marker from its neighbours")
    rebuild_max_err_deg: float = param(
        "rebuilt joints whose predicted error exceeds this are NaN", "deg", gt=0.0
    )
    rebuild_neighbour_area: float = param(
        "both neighbours must show >= this x the marker area", "", gt=0.0, le=1.0
    )
    rebuild_max_age: int = param(
        "frames a joint's filter runs unmeasured before it is forgotten", "frames", ge=0
    )
    rebuild_accel_deg: float = param(
        "joint filter: white acceleration (sigma per frame^2; the gait's changes of joint rate)",
        "deg",
        gt=0.0,
    )
    rebuild_rate_deg: float = param("joint filter: sigma of a new joint's rate", "deg/frame", gt=0.0)
    rebuild_zero_sigma: float = param(
        "straight zone of a hidden joint: its neighbours' distance within this many sigma of "
        "the straight pose's (the chord cannot tell the joint's sign: NaN until it is seen, "
        "unless a hint is given)",
        "",
        gt=0.0,
    )
    hint_sigma_deg: float = param(
        "sigma of the hint (the controller's reference extrapolated to the frame) as a prior "
        "of a rebuilt joint: the reference's tracking error plus its extrapolation",
        "deg",
        gt=0.0,
    )
    centroid_sigma_px: float = param(
        "floor of the centroid noise used to predict a rebuilt joint's error", "px", gt=0.0
    )


@dataclass(frozen=True)
class TrackingParams:
    enabled: bool = param("search around the predicted marker positions")
    window_factor: float = param("ROI half-size = this x marker diameter", "", gt=0.0)
    reacquire_every: int = param("while a marker is missing, search the full frame every N frames", "", ge=1)


@dataclass(frozen=True)
class LiteralParams:
    orange: str = param("Algorithm 1 RGB rule, e.g. 'P3<10 and P1>180'")
    green: str = param("Algorithm 1 RGB rule")
    magenta: str = param("Algorithm 1 RGB rule")
    blue: str = param("Algorithm 1 RGB rule")
    close_colours: Tuple[str, ...] = param(
        "colours that get imclose (the others imopen)", choices=("orange", "green", "magenta", "blue")
    )
    kernel: int = param("morphology kernel", "px", ge=1, le=31)


@dataclass(frozen=True)
class CalibrationParams:
    camera_matrix: Tuple[float, ...] = param(
        "row-major 3x3 intrinsics (zeros = not calibrated)", "px", length=9
    )
    dist_coeffs: Tuple[float, ...] = param("OpenCV distortion coefficients", "", min_length=4)
    homography: Tuple[float, ...] = param(
        "undistorted px -> plane (x fwd, z up), row-major 3x3 (zeros = none)", "m/px", length=9
    )
    zero_offsets_deg: Tuple[float, ...] = param("subtracted from the joints", "deg", length=5)
    white_balance: Tuple[float, ...] = param(
        "per-channel gains (R, G, B) applied before the colour tests (wbrd_calibrate white)",
        "",
        length=3,
        gt=0.0,
    )
    image_size: Tuple[int, ...] = param(
        "width, height of the frames this calibration was made from ([0, 0] = not recorded); "
        "the node refuses frames of another size",
        "px",
        length=2,
        ge=0,
    )
    camera_name: str = param(
        "the camera this calibration was made with (V4L2 card name, '' = not recorded); "
        "the node refuses a V4L2 camera of another name"
    )


@dataclass(frozen=True)
class VisionParams:
    """config/vision.yaml ``/**/wbrd_camera``."""

    source: str = param(
        "topic (twin image), v4l2, video (file), folder (images) or bag (a recorded image topic)",
        choices=SOURCES,
    )
    device: str = param("v4l2: device path or index")
    path: str = param("video: file; folder: directory of images (sorted by name); bag: bag folder")
    bag_topic: str = param(
        "bag: the image topic played (sensor_msgs/CompressedImage or Image), at its own stamps"
    )
    fps: float = param("v4l2/video/folder: frame rate asked / played at", "Hz", gt=0.0, le=1000.0)
    loop: bool = param("video/folder: start again at the end")
    frame_width: int = param("v4l2: requested width", "px", ge=16, le=8192)
    frame_height: int = param("v4l2: requested height", "px", ge=16, le=8192)
    exposure: float = param("v4l2: fixed exposure (auto off)", "driver units", ge=0.0)
    white_balance: float = param(
        "v4l2: fixed white balance temperature (auto off)", "K", ge=1000.0, le=15000.0
    )
    gain: float = param("v4l2: fixed gain (< 0: the camera's own is left)", "driver units", ge=-1.0)
    overlay: bool = param("publish camera/overlay")
    method: str = param("marker pipeline", choices=tuple(m.value for m in VisionMethod))
    diagnostics_period: float = param("period of /diagnostics", "s", gt=0.0, le=60.0)
    reference_hint: bool = param(
        "take the controller's reference (extrapolated to the frame) as the prior of a rebuilt "
        "hidden marker's joint"
    )
    reference_max_age: float = param(
        "an older reference than this (frame stamp - reference stamp) is not used", "s", gt=0.0, le=10.0
    )
    calibration_file: str = param(
        "params file written by wbrd_calibrate (overrides calibration.*); empty = none"
    )
    frames_every: int = param(
        "publish every Nth measured frame on camera/compressed (0 = none); 1 lets a re-vision "
        "of the bag reproduce every joint angle",
        "frames",
        ge=0,
        le=1000,
    )
    hw_frames_every: int = param(
        "hw and hil graphs: the frames_every they give the camera node (frames in their bags)",
        "frames",
        ge=0,
        le=1000,
    )
    frames_format: str = param("camera/compressed encoding (png: lossless)", choices=("png", "jpeg"))
    frames_jpeg_quality: int = param("jpeg quality of camera/compressed", "", ge=1, le=100)
    rig_calibration: str = param(
        "hw graph: this file in config/ is passed as calibration_file when it exists "
        "(wbrd_calibrate's default output)"
    )
    hsv: HsvParams = section("colour thresholds")
    blobs: BlobParams = section("blob filter")
    chain: ChainParams = section("chain assignment")
    tracking: TrackingParams = section("tracking")
    literal: LiteralParams = section("the paper's Algorithm 1 as printed")
    calibration: CalibrationParams = section("intrinsics, plane homography, zero offsets")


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

    camera_matrix: Optional[np.ndarray] = None  # 3x3
    dist_coeffs: Optional[np.ndarray] = None  # (k,)
    homography: Optional[np.ndarray] = None  # 3x3, undistorted px -> plane (x fwd, z up) m
    zero_offsets: np.ndarray = field(default_factory=lambda: np.zeros(5))  # rad
    white_balance: np.ndarray = field(default_factory=lambda: np.ones(3))  # R, G, B gains
    image_size: Optional[Tuple[int, int]] = None  # (w, h) of the frames it was made from
    camera_name: str = ""  # V4L2 card name of the camera it was made with

    def check(self, size: Optional[Tuple[int, int]] = None, camera: str = "", where: str = "") -> None:
        """Refuse frames of another size, or a camera of another name, than the ones this
        calibration was made from (ConfigError naming both)."""
        what = f"calibration {where}".strip()
        if size is not None and self.image_size is not None and tuple(size) != self.image_size:
            raise ConfigError(
                f"{what} was made for {self.image_size[0]}x{self.image_size[1]} frames, "
                f"the camera gives {size[0]}x{size[1]}: recalibrate (wbrd_calibrate) or set "
                "frame_width/frame_height"
            )
        if camera and self.camera_name and camera != self.camera_name:
            raise ConfigError(
                f"{what} was made with camera {self.camera_name!r}, this one is {camera!r}: "
                "recalibrate (wbrd_calibrate ... --camera DEV)"
            )

    @classmethod
    def from_params(cls, c: Mapping[str, Any]) -> Calibration:
        def mat(key, n):
            v = np.asarray(c[key], dtype=float).ravel()
            if v.size != n or not np.all(np.isfinite(v)):
                raise ConfigError(f"calibration.{key} must have {n} finite numbers")
            return None if not np.any(v) else v.reshape(3, 3)

        k = mat("camera_matrix", 9)
        d = np.asarray(c["dist_coeffs"], dtype=float).ravel()
        h = mat("homography", 9)
        z = np.deg2rad(np.asarray(c["zero_offsets_deg"], dtype=float).ravel())
        if z.shape != (5,) or not np.all(np.isfinite(z)):
            raise ConfigError("calibration.zero_offsets_deg must have 5 finite numbers")
        if h is not None and abs(np.linalg.det(h)) < 1e-15:
            raise ConfigError("calibration.homography is singular")
        wb = np.asarray(c.get("white_balance", (1.0, 1.0, 1.0)), dtype=float).ravel()
        if wb.shape != (3,) or not np.all(np.isfinite(wb)) or np.any(wb <= 0):
            raise ConfigError("calibration.white_balance must have 3 positive numbers")
        size = tuple(int(x) for x in c.get("image_size", (0, 0)))
        if len(size) != 2:
            raise ConfigError("calibration.image_size must be [width, height]")
        return cls(
            camera_matrix=k,
            dist_coeffs=d if k is not None else None,
            homography=h,
            zero_offsets=z,
            white_balance=wb,
            image_size=(size[0], size[1]) if all(size) else None,
            camera_name=str(c.get("camera_name", "")),
        )


@dataclass(frozen=True)
class VisionConfig:
    """Everything the pipeline needs (robot facts + thresholds), validated once."""

    colours: Tuple[str, ...]  # chain order rear tip .. front tip
    link_lengths: np.ndarray  # m, between neighbouring markers
    marker_radius: float  # m
    lower: np.ndarray  # joint limits, rad (used only to pick rebuild solutions)
    upper: np.ndarray
    hsv_ranges: Dict[str, Tuple[int, int]]
    s_min: int
    v_min: int
    hsv_auto_wb: bool
    hsv_wb_max_gain: float
    hsv_wb_deadband: float
    blobs: BlobParams
    chain: ChainParams
    tracking: TrackingParams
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
    def from_params(cls, params: Mapping[str, Any], robot: Optional[RobotConfig] = None) -> VisionConfig:
        """From a node's nested parameters, validated by :class:`VisionParams`."""
        robot = robot or RobotConfig.from_params(params)
        v = vision_config(params)
        ranges = {
            c: (int(getattr(v.hsv, c)[0]), int(getattr(v.hsv, c)[1])) for c in set(robot.marker_colours)
        }
        for c, (lo, hi) in ranges.items():
            if lo > hi:
                raise ConfigError(f"wbrd_camera: hsv.{c} must be [lo, hi] with lo <= hi, got {[lo, hi]}")
        items = sorted(ranges.items(), key=lambda kv: kv[1][0])
        for (a, ra), (b, rb) in zip(items, items[1:]):
            if rb[0] <= ra[1]:
                raise ConfigError(f"wbrd_camera: hsv hue windows of {a} and {b} overlap")
        rules = {c: parse_rule(getattr(v.literal, c)) for c in set(robot.marker_colours)}
        return cls(
            colours=tuple(robot.marker_colours),
            link_lengths=np.asarray(robot.link_lengths, float),
            marker_radius=robot.marker_radius,
            lower=robot.lower,
            upper=robot.upper,
            hsv_ranges=ranges,
            s_min=v.hsv.s_min,
            v_min=v.hsv.v_min,
            hsv_auto_wb=bool(v.hsv.auto_white_balance),
            hsv_wb_max_gain=float(v.hsv.wb_max_gain),
            hsv_wb_deadband=float(v.hsv.wb_deadband),
            blobs=v.blobs,
            chain=v.chain,
            tracking=v.tracking,
            literal_rules=rules,
            literal_close=v.literal.close_colours,
            literal_kernel=v.literal.kernel,
            calibration=Calibration.from_params(to_dict(v.calibration)),
        )


_ROBOT_KEYS = set(key_tree(RobotParams))


def vision_config(params: Mapping[str, Any], where: str = "wbrd_camera (config/vision.yaml)") -> VisionParams:
    """The typed camera-node parameters from a node's nested parameters (robot sections aside)."""
    return build(VisionParams, {k: v for k, v in params.items() if k not in _ROBOT_KEYS}, where)


def load_vision_config(
    extra_files: Sequence[str] = (), overrides: Optional[Mapping[str, Any]] = None
) -> VisionConfig:
    """robot.yaml + vision.yaml (+ e.g. a calibration file), optionally with nested overrides."""
    params = load_node_params(NODE_NAME, extra_files)
    if overrides:
        params = merge(params, overrides)
    return VisionConfig.from_params(params)


def deg(x) -> np.ndarray:
    return np.rad2deg(np.asarray(x, dtype=float))


__all__ = ["VisionConfig", "Calibration", "load_vision_config", "parse_rule", "NODE_NAME"]
