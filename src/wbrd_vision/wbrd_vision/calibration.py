"""Camera calibration (pure): intrinsics from checkerboards, undistortion of marker points,
a homography to the robot's plane, and zero offsets (paper Fig. 14: the robot held at its
zero position).

Only the seven marker centroids are undistorted (cv2.undistortPoints), never the whole image:
that costs microseconds instead of milliseconds per frame.

Work coordinates. Without a homography the chain is measured in undistorted pixels (u right,
v down). With one, points go to the robot's plane in metres (x forward, z up) and are used as
(x, -z), so the same atan2 formula and sign hold in both cases (see wbrd_vision.chain).

Results are written as a ROS params file keyed by the node name (default
``config/vision_calibration.yaml``), which the node reads through its ``calibration_file``
parameter; existing entries in that file are kept unless replaced.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple

import cv2
import numpy as np
import yaml

from .params import NODE_NAME, Calibration, load_vision_config


# ---------------------------------------------------------------------- points
def undistort_points(pts: np.ndarray, camera_matrix: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Undistorted pixel coordinates of (N, 2) points (NaN rows stay NaN)."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    out = np.full_like(pts, np.nan)
    ok = np.all(np.isfinite(pts), axis=1)
    if np.any(ok):
        u = cv2.undistortPoints(pts[ok].reshape(-1, 1, 2), camera_matrix, dist, P=camera_matrix)
        out[ok] = u.reshape(-1, 2)
    return out


def apply_homography(h: np.ndarray, pts: np.ndarray) -> np.ndarray:
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    q = np.c_[pts, np.ones(len(pts))] @ np.asarray(h, float).T
    return q[:, :2] / q[:, 2:3]


def to_work(pts_img: np.ndarray, calib: Calibration) -> np.ndarray:
    """Image px -> work coordinates (see module docstring)."""
    p = np.asarray(pts_img, dtype=float).reshape(-1, 2)
    if calib.camera_matrix is not None:
        p = undistort_points(p, calib.camera_matrix, calib.dist_coeffs)
    if calib.homography is not None:
        q = apply_homography(calib.homography, p)
        p = np.c_[q[:, 0], -q[:, 1]]
    return p


def from_work(pts_work: np.ndarray, calib: Calibration) -> np.ndarray:
    """Inverse of to_work: work coordinates -> image px (rebuilt markers, tracking windows)."""
    p = np.asarray(pts_work, dtype=float).reshape(-1, 2)
    if calib.homography is not None:
        p = apply_homography(np.linalg.inv(calib.homography), np.c_[p[:, 0], -p[:, 1]])
    if calib.camera_matrix is not None and len(p):
        k = calib.camera_matrix
        n = np.c_[p, np.ones(len(p))] @ np.linalg.inv(k).T
        q, _ = cv2.projectPoints(n.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), k, calib.dist_coeffs)
        p = q.reshape(-1, 2)
    return p


def work_units_per_px(calib: Calibration, near: np.ndarray) -> float:
    """Local size of one image pixel in work units around a point (1 without homography)."""
    if calib.homography is None:
        return 1.0
    c = np.asarray(near, float).reshape(1, 2)
    q = to_work(np.vstack([c, c + [1.0, 0.0], c + [0.0, 1.0]]), calib)
    return float(0.5 * (np.hypot(*(q[1] - q[0])) + np.hypot(*(q[2] - q[0]))))


# ---------------------------------------------------------------------- intrinsics
def board_points(pattern: Tuple[int, int], square: float) -> np.ndarray:
    """Inner-corner grid (cols x rows) of a checkerboard in its plane, metres."""
    cols, rows = pattern
    g = np.zeros((rows * cols, 3), np.float32)
    g[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    return g


def find_corners(gray: np.ndarray, pattern: Tuple[int, int]) -> Optional[np.ndarray]:
    ok, corners = cv2.findChessboardCorners(
        gray, pattern, cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    )
    if not ok:
        return None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    return cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), crit)


def calibrate_intrinsics(
    images: Iterable[np.ndarray], pattern: Tuple[int, int], square: float, min_views: int = 5
) -> Dict[str, Any]:
    """cv2.calibrateCamera over the views in which the whole board was found.

    Returns camera_matrix (3x3), dist_coeffs (5,), rms (px), views used, image size.
    Raises ValueError with a clear message if too few boards were found.
    """
    obj, img, size, seen = [], [], None, 0
    for im in images:
        seen += 1
        gray = im if im.ndim == 2 else cv2.cvtColor(im, cv2.COLOR_RGB2GRAY)
        if size is None:
            size = gray.shape[::-1]
        elif gray.shape[::-1] != size:
            raise ValueError(f"calibration images differ in size: {gray.shape[::-1]} vs {size}")
        c = find_corners(gray, pattern)
        if c is not None:
            obj.append(board_points(pattern, square))
            img.append(c)
    if len(obj) < min_views:
        raise ValueError(
            f"checkerboard {pattern[0]}x{pattern[1]} found in {len(obj)} of {seen} images; "
            f"need at least {min_views}"
        )
    rms, k, d, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return {
        "camera_matrix": k,
        "dist_coeffs": d.ravel()[:5],
        "rms": float(rms),
        "views": len(obj),
        "image_size": list(size),
    }


# ---------------------------------------------------------------------- plane
def plane_homography(
    image_pts: Sequence[Sequence[float]],
    plane_pts: Sequence[Sequence[float]],
    calib: Optional[Calibration] = None,
) -> np.ndarray:
    """Homography from (undistorted) image points to plane points (x forward, z up), >= 4 pairs."""
    a = np.asarray(image_pts, dtype=float).reshape(-1, 2)
    b = np.asarray(plane_pts, dtype=float).reshape(-1, 2)
    if len(a) < 4 or len(a) != len(b):
        raise ValueError("need at least four image/plane point pairs of equal count")
    if calib is not None and calib.camera_matrix is not None:
        a = undistort_points(a, calib.camera_matrix, calib.dist_coeffs)
    h, _ = cv2.findHomography(a, b, 0)
    if h is None or abs(np.linalg.det(h)) < 1e-15:
        raise ValueError("degenerate reference points (three on a line?)")
    return h / h[2, 2]


def pose_plane_points(
    link_lengths: Sequence[float],
    joints: Sequence[float],
    origin: Sequence[float] = (0.0, 0.0),
    pitch: float = 0.0,
) -> np.ndarray:
    """The 7 markers' plane positions (x forward, z up, m) of the chain at joint angles
    ``joints`` (rad, the contract's sign: positive = next link pitches down), rear tip at
    ``origin``, rear link pitched up by ``pitch``: link i+1 leaves at T_i - theta_i."""
    lengths = np.asarray(link_lengths, float).ravel()
    q = np.asarray(joints, float).ravel()
    if q.size != lengths.size - 1:
        raise ValueError(f"need {lengths.size - 1} joint angles, got {q.size}")
    t = pitch - np.r_[0.0, np.cumsum(q)]
    steps = lengths[:, None] * np.c_[np.cos(t), np.sin(t)]
    return np.asarray(origin, float).reshape(1, 2) + np.r_[np.zeros((1, 2)), np.cumsum(steps, axis=0)]


def marker_homography(
    image_pts: np.ndarray,
    link_lengths: Sequence[float],
    joints: Sequence[float],
    origin: Sequence[float] = (0.0, 0.0),
    calib: Optional[Calibration] = None,
) -> Tuple[np.ndarray, float]:
    """Homography from the markers of the robot held at a known pose (no hand-typed points).

    ``image_pts``: the 7 centroids (px, NaN = not seen) of one frame; the plane points come
    from :func:`pose_plane_points`. The pose must bend the chain (a straight chain puts every
    marker on one line: no homography). Returns (H, worst residual in m over the markers)."""
    img = np.asarray(image_pts, float).reshape(-1, 2)
    plane = pose_plane_points(link_lengths, joints, origin)
    ok = np.all(np.isfinite(img), axis=1)
    if img.shape[0] != plane.shape[0] or ok.sum() < 4:
        raise ValueError(f"markers seen: {int(ok.sum())} of {plane.shape[0]}; need at least 4")
    chord = plane[ok] - plane[ok].mean(axis=0)
    if np.linalg.svd(chord, compute_uv=False)[-1] < 1e-3 * np.abs(chord).max():
        raise ValueError("the pose puts the seen markers on one line: bend the chain (e.g. the arch)")
    h = plane_homography(img[ok], plane[ok], calib)
    pts = (
        undistort_points(img[ok], calib.camera_matrix, calib.dist_coeffs)
        if (calib is not None and calib.camera_matrix is not None)
        else img[ok]
    )
    resid = float(np.abs(apply_homography(h, pts) - plane[ok]).max())
    return h, resid


# ---------------------------------------------------------------------- zero offsets
def zero_offsets(samples: Sequence[np.ndarray], min_valid: int = 5) -> np.ndarray:
    """Per-joint offsets (rad) = median of the angles measured at the zero pose.

    ``samples``: angles measured WITHOUT offsets (N frames x 5). A joint seen valid in
    fewer than ``min_valid`` frames is an error (the offsets would be guesses).
    """
    a = np.asarray(samples, dtype=float).reshape(-1, 5)
    n = np.isfinite(a).sum(axis=0)
    if np.any(n < min_valid):
        raise ValueError(
            f"joints seen valid in too few frames for zero calibration: {n.tolist()} (need {min_valid} each)"
        )
    return np.nanmedian(a, axis=0)


# ---------------------------------------------------------------------- file
def white_balance_gains(frames) -> np.ndarray:
    """R, G, B gains that turn the reference frames' floor grey: per frame the per-channel
    median (the floor dominates), median over frames, gains = mean / median (mean 1 kept)."""
    meds = [np.median(np.asarray(f).reshape(-1, 3), axis=0) for f in frames]
    if not meds:
        raise ValueError("white balance: no frames")
    med = np.median(np.asarray(meds, float), axis=0)
    if np.any(med < 12.0) or np.any(med > 250.0):
        raise ValueError(f"white balance: reference too dark or saturated (channel medians {med.round(1)})")
    return np.mean(med) / med


_IDENTITY = ("image_size", "camera_name")  # what a file is for: one file per camera and size


def write_calibration(path: Path, updates: Mapping[str, Any]) -> Dict[str, Any]:
    """Merge ``updates`` (calibration.* keys) into a ROS params file keyed by node name.

    ``image_size`` ([w, h]) and ``camera_name`` say what the file is for; merging entries made
    for another size or camera into it is refused (ValueError): one file per camera."""
    path = Path(path)
    doc: Dict[str, Any] = {}
    if path.is_file():
        doc = yaml.safe_load(path.read_text()) or {}
    sec = doc.setdefault(NODE_NAME, {}).setdefault("ros__parameters", {}).setdefault("calibration", {})
    for k in _IDENTITY:
        old, new = sec.get(k), updates.get(k)
        if k == "image_size" and new is not None:
            new = [int(x) for x in np.asarray(new).ravel()]
        if old and new and old != new:
            raise ValueError(
                f"{path} is the calibration of {k} {old}, this one is {new}: write it to another file (--out)"
            )
    for k, v in updates.items():
        if k == "camera_name":
            sec[k] = str(v) or sec.get(k, "")
        elif k == "image_size":
            sec[k] = [int(x) for x in np.asarray(v).ravel()]
        else:
            sec[k] = [float(x) for x in np.asarray(v, float).ravel()]
    path.parent.mkdir(parents=True, exist_ok=True)
    header = "# Written by wbrd_calibrate; loaded by wbrd_camera via its calibration_file parameter.\n"
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return doc


def read_calibration(path: Path) -> Calibration:
    """The calibration of config/vision.yaml with the file's calibration.* keys merged over it."""
    return load_vision_config(extra_files=[str(path)]).calibration
