"""Calibration (issue 5, Deliver 3) and the command-line tools (Deliver 5): intrinsics from
checkerboards, undistortion of marker points, plane homography from four reference points,
zero offsets; wbrd_angles / wbrd_calibrate on folders of images."""

import json

import cv2
import numpy as np
import pytest
import yaml

import synth
from synth import Effects, err_deg, render
from wbrd_vision import calibration as cal
from wbrd_vision.angles_cli import main as angles_main
from wbrd_vision.calibrate_cli import main as calibrate_main
from wbrd_vision.params import Calibration, load_vision_config
from wbrd_vision.pipeline import MarkerPipeline

W, H = 640, 480
K = np.array([[600.0, 0.0, 322.0], [0.0, 600.0, 238.0], [0.0, 0.0, 1.0]])


def _board_views(n=8, pattern=(7, 5), square=0.03, seed=0):
    """Checkerboard images seen from several poses through K (no distortion)."""
    rng = np.random.default_rng(seed)
    cols, rows = pattern
    px = 40  # texture px per square
    tex = np.full(((rows + 3) * px, (cols + 3) * px), 255, np.uint8)
    for r in range(rows + 1):
        for c in range(cols + 1):
            if (r + c) % 2 == 0:
                tex[(r + 1) * px : (r + 2) * px, (c + 1) * px : (c + 2) * px] = 0
    # texture px -> board metres (inner corner (0,0) at texture (2px, 2px))
    t2b = np.array([[square / px, 0, -2 * square], [0, square / px, -2 * square], [0, 0, 1]])
    out = []
    for _ in range(n):
        rvec = rng.uniform(-0.35, 0.35, 3)
        rvec[2] = rng.uniform(-0.2, 0.2)
        R, _ = cv2.Rodrigues(rvec)
        t = np.array(
            [-0.1 + rng.uniform(-0.03, 0.03), -0.07 + rng.uniform(-0.03, 0.03), rng.uniform(0.45, 0.6)]
        )
        hb = K @ np.c_[R[:, 0], R[:, 1], t]  # board plane -> image
        img = cv2.warpPerspective(tex, hb @ t2b, (W, H), flags=cv2.INTER_LINEAR, borderValue=180)
        out.append(cv2.cvtColor(img, cv2.COLOR_GRAY2RGB))
    return out


def test_intrinsics_from_checkerboards():
    r = cal.calibrate_intrinsics(_board_views(), (7, 5), 0.03)
    assert r["views"] >= 6 and r["rms"] < 0.5
    assert r["camera_matrix"][0, 0] == pytest.approx(600.0, rel=0.02)
    assert r["camera_matrix"][1, 1] == pytest.approx(600.0, rel=0.02)
    assert r["camera_matrix"][0, 2] == pytest.approx(322.0, abs=8.0)
    with pytest.raises(ValueError, match="found in 0 of 2"):
        cal.calibrate_intrinsics([np.zeros((H, W, 3), np.uint8)] * 2, (7, 5), 0.03)


def test_undistort_marker_points_only():
    d = np.array([-0.25, 0.08, 0.001, -0.001, 0.0])
    ideal = np.array([[50.0, 40.0], [320.0, 240.0], [600.0, 450.0], [np.nan, np.nan]])
    norm = cv2.undistortPoints(ideal[:3].reshape(-1, 1, 2), K, None).reshape(-1, 2)
    distorted, _ = cv2.projectPoints(np.c_[norm, np.ones(3)], np.zeros(3), np.zeros(3), K, d)
    back = cal.undistort_points(np.vstack([distorted.reshape(-1, 2), [[np.nan, np.nan]]]), K, d)
    assert back[:3] == pytest.approx(ideal[:3], abs=0.05)
    assert np.all(np.isnan(back[3]))


def _oblique_frame(th, hp, rng):
    """Markers placed through a plane->image homography hp (camera not square to the robot)."""
    p_m = synth.chain_points(th, (0.0, 0.0), 0.0, 1.0)  # metres, v down
    plane = np.c_[p_m[:, 0], -p_m[:, 1]]  # (x forward, z up)
    img_pts = cal.apply_homography(hp, plane)
    return render(img_pts, th, 1, W, H, 700.0 * 0.8, rng, Effects()), plane


def test_homography_from_four_points_removes_perspective(cfg):
    rng = np.random.default_rng(4)
    # a camera looking at the robot's plane obliquely: plane (x, z) m -> image px
    src = np.array([[0.0, 0.0], [0.7, 0.0], [0.7, 0.3], [0.0, 0.3]])
    dst = np.array([[60.0, 400.0], [600.0, 360.0], [560.0, 90.0], [90.0, 130.0]])
    hp = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))
    th = np.radians([-30.0, 20.0, 45.0, -20.0, -15.0])
    f, _ = _oblique_frame(th, hp, rng)
    plain = MarkerPipeline(cfg, tracking=False).process(f.image)
    assert err_deg(plain.angles, th).max() > 2.0  # perspective bends image angles
    # four reference points (e.g. floor tape marks) measured in the image and on the plane
    h = cal.plane_homography(dst, src)
    c2 = load_vision_config(overrides={"calibration": {"homography": h.ravel().tolist()}})
    m = MarkerPipeline(c2, tracking=False).process(f.image)
    assert err_deg(m.angles, th).max() < 0.6
    assert m.scale == pytest.approx(1.0, rel=0.02)  # work units are metres now
    with pytest.raises(ValueError, match="four"):
        cal.plane_homography(dst[:3], src[:3])


def test_zero_offsets_are_measured_and_subtracted(cfg, tmp_path):
    rng = np.random.default_rng(6)
    bias = np.radians([1.5, -2.0, 0.7, 2.5, -1.2])  # markers glued slightly off
    frames = []
    for k in range(6):
        p = synth.chain_points(bias, (60.0, 240.0 + k), 0.0, 700.0)
        frames.append(render(p, bias, 1, W, H, 700.0, rng, Effects()).image)
    off = cal.zero_offsets([MarkerPipeline(cfg).process(im).angles for im in frames])
    assert np.degrees(off) == pytest.approx(np.degrees(bias), abs=0.3)
    out = tmp_path / "calib.yaml"
    cal.write_calibration(out, {"zero_offsets_deg": np.degrees(off)})
    c2 = load_vision_config(extra_files=[str(out)])
    th = np.radians([-20.0, 10.0, 30.0, -10.0, 5.0])
    p = synth.chain_points(th + bias, (60.0, 300.0), 0.0, 700.0)
    m = MarkerPipeline(c2).process(render(p, th, 1, W, H, 700.0, rng, Effects()).image)
    assert err_deg(m.angles, th).max() < 0.5
    with pytest.raises(ValueError, match="too few"):
        cal.zero_offsets([np.full(5, np.nan)] * 10)


def _write_frames(folder, frames):
    folder.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(folder / f"f{i:03d}.png"), cv2.cvtColor(f.image, cv2.COLOR_RGB2BGR))


def test_cli_angles_and_calibrate(tmp_path, capsys):
    rng = np.random.default_rng(8)
    frames = []
    for k in range(4):
        th, p = synth.random_pose(rng, W, H, 600.0, 1 if k % 2 == 0 else -1)
        frames.append(render(p, th, 1 if k % 2 == 0 else -1, W, H, 600.0, rng, Effects()))
    _write_frames(tmp_path / "imgs", frames)
    assert angles_main([str(tmp_path / "imgs"), "--json", "--no-tracking"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines() if x.startswith("{")]
    assert len(lines) == 4
    for rec, f in zip(lines, frames):
        assert err_deg(np.radians(rec["angles_deg"]), f.theta).max() < 0.5
    video = tmp_path / "clip.avi"  # the same frames as an MJPG video
    vw = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (W, H))
    for f in frames:
        vw.write(cv2.cvtColor(f.image, cv2.COLOR_RGB2BGR))
    vw.release()
    assert angles_main([str(video), "--json", "--no-tracking"]) == 0
    vid = [json.loads(x) for x in capsys.readouterr().out.splitlines() if x.startswith("{")]
    assert len(vid) == 4
    for rec, f in zip(vid, frames):
        assert err_deg(np.radians(rec["angles_deg"]), f.theta).max() < 1.0
    assert angles_main([str(tmp_path / "imgs" / "f000.png"), "--literal"]) == 0
    assert "literal" in capsys.readouterr().out
    assert angles_main([str(tmp_path / "missing")]) == 2

    out = tmp_path / "vision_calibration.yaml"
    views = tmp_path / "board"
    views.mkdir()
    for i, im in enumerate(_board_views(6)):
        cv2.imwrite(str(views / f"b{i}.png"), im)
    assert (
        calibrate_main(
            ["intrinsics", "--images", str(views), "--pattern", "7x5", "--square", "0.03", "--out", str(out)]
        )
        == 0
    )
    assert (
        calibrate_main(
            [
                "homography",
                "--image-points",
                "0,0;640,0;640,480;0,480",
                "--plane-points",
                "0,0.4;0.8,0.4;0.8,0;0,0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    zero = [
        render(
            synth.chain_points(np.zeros(5), (60.0, 240.0), 0.0, 700.0),
            np.zeros(5),
            1,
            W,
            H,
            700.0,
            rng,
            Effects(),
        )
        for _ in range(6)
    ]
    _write_frames(tmp_path / "zero", zero)
    assert calibrate_main(["zero", "--source", str(tmp_path / "zero"), "--out", str(out)]) == 0
    doc = yaml.safe_load(out.read_text())["wbrd_camera"]["ros__parameters"]["calibration"]
    assert len(doc["camera_matrix"]) == 9 and doc["camera_matrix"][0] == pytest.approx(600.0, rel=0.03)
    assert len(doc["homography"]) == 9 and len(doc["zero_offsets_deg"]) == 5
    assert np.abs(doc["zero_offsets_deg"]).max() < 1.0
    c = cal.read_calibration(out)
    assert isinstance(c, Calibration) and c.homography is not None
    assert (
        calibrate_main(
            ["homography", "--image-points", "0,0;1,1", "--plane-points", "0,0;1,1", "--out", str(out)]
        )
        == 2
    )


def test_to_work_and_back_round_trip():
    d = np.array([-0.2, 0.05, 0.0, 0.0, 0.0])
    h = cal.plane_homography(
        [[0, 0], [640, 0], [640, 480], [0, 480]], [[0, 0.4], [0.8, 0.4], [0.8, 0], [0, 0]]
    )
    c = Calibration(camera_matrix=K, dist_coeffs=d, homography=h)
    pts = np.array([[100.0, 80.0], [320.0, 240.0], [500.0, 400.0]])
    assert cal.from_work(cal.to_work(pts, c), c) == pytest.approx(pts, abs=0.05)
