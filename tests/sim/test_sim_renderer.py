"""The twin's rendered side view: every marker appears with its colour at the projected
position of its joint (within 2 px), at the loop (320x240) and the check (640x480) sizes."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from wbrd_common.config import load_robot
from wbrd_sim.params import load_sim_params
from wbrd_sim.renderer import Renderer, render_pose

POSES_DEG = [
    [0, 0, 0, 0, 0],
    [-40, 0, 80, 0, -40],
    [-20, -15, 60, 10, -35],
    [-30, 20, 25, -30, 15],
]


def colour_mask(img, rgb):
    """Pixels whose colour direction matches ``rgb`` (shading only scales brightness)."""
    f = img.astype(float)
    n = np.linalg.norm(f, axis=2) + 1e-9
    ref = np.asarray(rgb, float)
    cos = (f @ ref) / (n * np.linalg.norm(ref))
    return (cos > 0.97) & (n > 60)


def blob_centroids(mask):
    num, _, stats, cents = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    return [cents[i] for i in range(1, num) if stats[i, cv2.CC_STAT_AREA] >= 4]


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
@pytest.mark.parametrize("pose", POSES_DEG)
def test_markers_at_projected_positions(size, pose):
    robot = load_robot()
    img, px = render_pose(np.deg2rad(pose), *size)
    assert img.shape == (size[1], size[0], 3) and img.dtype == np.uint8
    errs = []
    for k, colour in enumerate(robot.marker_colours):
        blobs = blob_centroids(colour_mask(img, robot.marker_rgb[colour]))
        assert blobs, f"no {colour} blob in the image"
        d = min(np.linalg.norm(np.asarray(b) - px[k]) for b in blobs)
        assert d < 2.0, f"marker {k} ({colour}) is {d:.2f} px from its projection"
        assert 0 <= px[k][0] < size[0] and 0 <= px[k][1] < size[1]
        errs.append(d)
    assert np.mean(errs) < 0.5  # no systematic pixel-convention offset


@pytest.mark.parametrize("supersample", [2, 3])
def test_supersampled_frame_keeps_the_projection(supersample):
    """camera.supersample S: the S x S block means sit where project() puts the markers (the
    raster window is moved by (S - 1) / 2 raster pixels; unmoved, every marker would be off by
    (S - 1) / (2 S) px, 0.25 at S = 2, along both axes)."""
    from wbrd_sim.params import merge

    robot = load_robot()
    params = merge(load_sim_params(), {"camera": {"supersample": supersample}})
    errs = []
    for pose in POSES_DEG:
        img, px = render_pose(np.deg2rad(pose), 320, 240, params=params)
        assert img.shape == (240, 320, 3) and img.dtype == np.uint8
        for k, colour in enumerate(robot.marker_colours):
            blobs = blob_centroids(colour_mask(img, robot.marker_rgb[colour]))
            errs.append(min((np.asarray(b) - px[k] for b in blobs), key=np.linalg.norm))
    e = np.array(errs)
    assert np.abs(e.mean(axis=0)).max() < 0.1, e.mean(axis=0)
    assert np.linalg.norm(e, axis=1).max() < 0.5


def test_supersampling_cuts_the_twins_angle_error():
    """The reason for camera.supersample: one-point-per-pixel rendering puts ~0.5 deg (std) of
    angle error into the nominal twin's measurement; 2 x 2 supersampling cuts it below 60 %
    (measured 0.40-0.49 -> 0.16-0.23 deg per joint over one gait cycle), through the whole
    vision pipeline of a lock-stepped walk."""
    from wbrd_lab.inprocess import run

    std = {}
    for s in (1, 2):
        r = run("hadrc", 1, sim_overrides={"measurement": "image", "camera": {"supersample": s}})
        assert r.outcome == "done"
        std[s] = np.degrees(np.nanstd(r.y - r.q, axis=0))
    assert np.all(std[1] > 0.3), std[1]
    assert np.all(std[2] < 0.6 * std[1]), (std[1], std[2])


def test_projection_geometry_matches_the_contract():
    """Image x = world +x, image y down = world -z, square pixels, side view from -y."""
    cam = Renderer.from_params(load_sim_params(), 640, 480)
    p = cam.project([[0.0, -0.022, 0.05], [0.1, -0.022, 0.05], [0.0, -0.022, 0.15]])
    dx = p[1] - p[0]
    dz = p[2] - p[0]
    assert dx[0] > 0 and abs(dx[1]) < 1e-6
    assert dz[1] < 0 and abs(dz[0]) < 1e-6
    assert abs(dx[0]) == pytest.approx(abs(dz[1]), rel=1e-6)  # square pixels


def test_image_noise_is_seeded():
    params = load_sim_params("disturbances")
    from wbrd_sim.plant import Plant

    p = Plant.from_params(params)
    try:
        cam = Renderer.from_params(params)
        a = cam.render(p.cid, np.random.default_rng(1))
        b = cam.render(p.cid, np.random.default_rng(1))
        c = cam.render(p.cid, None)
        np.testing.assert_array_equal(a, b)
        assert np.mean(np.abs(a.astype(int) - c.astype(int))) > 1.0
    finally:
        p.close()


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
@pytest.mark.parametrize("supersample", [1, 2])
def test_roi_render_is_the_full_render(size, supersample):
    """camera.roi renders only the robot's box through the sub-window's frustum over a cached
    background: the same pixels as a full render (at most 1 count on a handful of pixels from
    rasteriser rounding), at every pose and dolly offset; where the background cannot be
    re-used (the floor's end would be in view) it falls back to full renders."""
    from wbrd_sim.params import merge
    from wbrd_sim.plant import Plant

    params = merge(load_sim_params(), {"camera": {"supersample": supersample}})
    p = Plant.from_params(params)
    try:
        roi = Renderer.from_params(params, *size)
        full = Renderer.from_params(merge(params, {"camera": {"roi": False}}), *size)
        assert roi.roi and not full.roi
        boxes = []
        for pose in POSES_DEG + [[-70, 30, 85, -40, -60]]:
            p.set_pose(np.deg2rad(pose))
            for dx in (0.0, 0.3, 1.0, 3.0):  # 3 m: the floor's end is in view
                for c in (roi, full):
                    c.eye = [c._eye0[0] + dx] + c._eye0[1:]
                    c.target = [c._target0[0] + dx] + c._target0[1:]
                    c._look()
                a, b = roi.render(p.cid), full.render(p.cid)
                d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
                assert d.max() <= 1 and np.count_nonzero(d) <= 5, (pose, dx, d.max(), np.count_nonzero(d))
                assert roi._background_valid() == (dx < 2.0)
                if dx == 0.0:
                    c0, c1, r0, r1 = roi.roi_box(p.cid)
                    boxes.append((c1 - c0) * (r1 - r0) / (size[0] * size[1]))
        assert max(boxes) < 0.25, boxes  # what makes it fast: a small part of the frame
    finally:
        p.close()


@pytest.mark.parametrize("supersample", [1, 2])
def test_robot_only_roi_is_the_full_scene_roi(supersample):
    """Given the plant, the ROI is rendered robot-only in a mirror client and composited over
    the background by depth: exactly the full-scene ROI render's pixels, at every pose, dolly
    offset and pitch (bit for bit), and the mirror is actually used; supersampled too (the
    composite is made on the raster, then averaged)."""
    from wbrd_sim.params import merge
    from wbrd_sim.plant import Plant

    params = merge(load_sim_params(), {"camera": {"supersample": supersample}})
    p = Plant.from_params(params)
    try:
        fast, ref = Renderer.from_params(params), Renderer.from_params(params)
        used = []  # per frame: composited robot-only (True) or fell back to the full scene
        robot_only = fast._robot_only
        fast._robot_only = lambda *a: used.append(robot_only(*a)) or used[-1]  # type: ignore[method-assign]
        for pose in POSES_DEG + [[-70, 30, 85, -40, -60]]:
            for pitch in (0.0, 0.2):
                p.set_pose(np.deg2rad(pose), pitch=pitch)
                for dx in (0.0, 0.3, 1.0):
                    for c in (fast, ref):
                        c.eye = [c._eye0[0] + dx] + c._eye0[1:]
                        c.target = [c._target0[0] + dx] + c._target0[1:]
                        c._look()
                    a = fast.render(p.cid, None, p)
                    np.testing.assert_array_equal(a, ref.render(p.cid), err_msg=f"{pose} {pitch} {dx}")
        # of 30 frames (a depth tie falls back; some need a full render); the raster of S = 2
        # has 4x the pixels near the floor contact, so more ties
        assert sum(used) >= (20 if supersample == 1 else 12), used
        assert ref._mirror_cid is None  # no source: no private client kept
        fast.close()
        assert fast._mirror_cid is None
    finally:
        p.close()
