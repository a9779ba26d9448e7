"""The camera node's parameters (config/vision.yaml, section ``wbrd_camera``), typed. Pure.

``VisionMethod`` names the marker pipeline in use (parameter ``method``): ``hsv`` is this
package's pipeline (Algorithm 1 done right), ``literal`` the paper's Algorithm 1 as printed.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Tuple

from wbrd_common.typed_config import param, section

SOURCES = ("topic", "v4l2", "video", "folder")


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


@dataclass(frozen=True)
class VisionParams:
    """config/vision.yaml ``/**/wbrd_camera``."""

    source: str = param("topic (twin image), v4l2, video (file) or folder (images)", choices=SOURCES)
    device: str = param("v4l2: device path or index")
    path: str = param("video: file; folder: directory of images (sorted by name)")
    fps: float = param("v4l2/video/folder: frame rate asked / played at", "Hz", gt=0.0, le=1000.0)
    loop: bool = param("video/folder: start again at the end")
    frame_width: int = param("v4l2: requested width", "px", ge=16, le=8192)
    frame_height: int = param("v4l2: requested height", "px", ge=16, le=8192)
    exposure: float = param("v4l2: fixed exposure (auto off)", "driver units", ge=0.0)
    white_balance: float = param(
        "v4l2: fixed white balance temperature (auto off)", "K", ge=1000.0, le=15000.0
    )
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
    hsv: HsvParams = section("colour thresholds")
    blobs: BlobParams = section("blob filter")
    chain: ChainParams = section("chain assignment")
    tracking: TrackingParams = section("tracking")
    literal: LiteralParams = section("the paper's Algorithm 1 as printed")
    calibration: CalibrationParams = section("intrinsics, plane homography, zero offsets")
