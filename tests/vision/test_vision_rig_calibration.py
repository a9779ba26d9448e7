"""Calibration in the loop (issue 24 item 1): a homography from the markers of the robot held at
a known pose (no typed points), one calibration file per camera and frame size (recorded in the
file, mixing refused), the V4L2 source's read-back of every control, and the hw graph loading
the rig's calibration when it exists (dry-run and start-up log name it; a wrong-resolution one
is refused with a clear error)."""

import subprocess

import numpy as np
import pytest

from graph_util import CONFIG, ROOT, NodeProcess, next_domain, ros_env, wait_for
from wbrd_common.config import ConfigError
from wbrd_launch import graph_plan
from wbrd_sim.renderer import render_pose
from wbrd_vision import calibrate_cli, sources
from wbrd_vision import calibration as cal
from wbrd_vision.params import Calibration, load_vision_config
from wbrd_vision.pipeline import MarkerPipeline

ARCH = np.radians([-40.0, 0.0, 80.0, 0.0, -40.0])


def _png(path, rgb):
    import cv2

    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    return path


def test_pose_plane_points_follow_the_contract_sign(cfg):
    """Straight chain: markers along +x at the link lengths; a positive joint pitches the next
    link down (z decreases)."""
    flat = cal.pose_plane_points(cfg.link_lengths, np.zeros(5))
    assert np.allclose(flat[:, 1], 0.0)
    assert np.allclose(np.diff(flat[:, 0]), cfg.link_lengths)
    q = np.zeros(5)
    q[2] = np.radians(30.0)
    p = cal.pose_plane_points(cfg.link_lengths, q)
    assert p[4, 1] == pytest.approx(-cfg.link_lengths[3] * np.sin(np.radians(30.0)))


def test_homography_from_the_markers_at_a_known_pose(cfg):
    """The twin at the arch, rear tip at x = 0.1 m: H from its 7 markers (worst residual 0.45 mm
    at 640x480) maps every marker of two other poses onto the plane within 1 mm (measured
    0.59 mm), and angles measured through it stay within 1 deg of the truth (measured 0.18 deg
    max). Measured with: pytest -s tests/vision/test_vision_rig_calibration.py"""
    img, px = render_pose(ARCH, 640, 480, base_xyz=(0.1, 0.0, None))
    pts = calibrate_cli._marker_points(img)
    assert np.abs(pts - px).max() < 0.5
    origin = (0.1, 0.0)
    h, resid = cal.marker_homography(pts, cfg.link_lengths, ARCH, origin)
    print(f"marker homography: worst residual {resid * 1e3:.3f} mm")
    assert resid < 1e-3
    c = Calibration(homography=h, image_size=(640, 480))
    pipe_cfg = load_vision_config(overrides={"calibration": {"homography": h.ravel().tolist()}})
    pipe = MarkerPipeline(pipe_cfg, tracking=False)
    worst_mm, worst_deg = 0.0, 0.0
    for q in (np.radians([-20.0, 10.0, 30.0, -10.0, -10.0]), np.radians([10.0, 20.0, 0.0, -30.0, 5.0])):
        im, mpx = render_pose(q, 640, 480, base_xyz=(0.1, 0.0, None))
        truth = cal.pose_plane_points(cfg.link_lengths, q, origin)
        worst_mm = max(worst_mm, 1e3 * float(np.abs(cal.apply_homography(c.homography, mpx) - truth).max()))
        m = pipe.process(im)
        worst_deg = max(worst_deg, float(np.degrees(np.abs(m.angles - q)).max()))
    print(f"other poses: worst plane error {worst_mm:.3f} mm, worst angle error {worst_deg:.3f} deg")
    assert worst_mm < 1.0 and worst_deg < 1.0


def test_straight_pose_gives_no_homography(cfg):
    img, px = render_pose(np.zeros(5), 640, 480)
    with pytest.raises(ValueError, match="one line"):
        cal.marker_homography(px, cfg.link_lengths, np.zeros(5))


def test_calibration_refuses_another_size_or_camera():
    c = Calibration(image_size=(640, 480), camera_name="UVC Camera (046d:0825)")
    c.check((640, 480), "UVC Camera (046d:0825)")
    c.check((640, 480), "")  # camera name unknown (a video file): the size decides
    with pytest.raises(ConfigError, match="made for 640x480 frames, the camera gives 320x240"):
        c.check((320, 240))
    with pytest.raises(ConfigError, match="made with camera 'UVC Camera"):
        c.check((640, 480), "Another cam")
    Calibration().check((123, 45), "x")  # an old file without a record: accepted


def test_one_file_per_camera_and_size(tmp_path):
    out = tmp_path / "cal.yaml"
    cal.write_calibration(out, {"image_size": [640, 480], "camera_name": "A", "white_balance": [1, 1, 1]})
    cal.write_calibration(out, {"image_size": [640, 480], "camera_name": "", "zero_offsets_deg": [1] * 5})
    c = cal.read_calibration(out)
    assert c.image_size == (640, 480) and c.camera_name == "A"
    assert np.degrees(c.zero_offsets) == pytest.approx([1.0] * 5)
    with pytest.raises(ValueError, match="image_size"):
        cal.write_calibration(out, {"image_size": [320, 240], "homography": np.eye(3)})
    with pytest.raises(ValueError, match="camera_name"):
        cal.write_calibration(out, {"camera_name": "B", "homography": np.eye(3)})


class _Driver:
    """A V4L2 driver's answers as OpenCV gives them (no camera on the CI box): it keeps the
    values it supports, clamps exposure to its range, and has no gain control."""

    def __init__(self):
        self.v = {}

    def set(self, prop, value):
        import cv2

        if prop == cv2.CAP_PROP_GAIN:
            return False
        if prop == cv2.CAP_PROP_EXPOSURE:
            value = min(value, 50.0)
        if prop == cv2.CAP_PROP_FRAME_WIDTH:
            value = 1280.0 if value > 1280 else value
        self.v[prop] = value
        return True

    def get(self, prop):
        return self.v.get(prop, 0.0)


def test_v4l2_controls_are_read_back():
    rep = sources.set_controls(
        _Driver(),
        {"width": 640, "height": 480, "fps": 20.0, "exposure": 100.0, "gain": 4.0, "white_balance": None},
    )
    assert rep["width"] == (640.0, 640.0, True)
    assert rep["exposure"] == (100.0, 50.0, False)
    assert rep["gain"][2] is False
    assert "white_balance" not in rep
    text = sources.controls_text(rep)
    assert "width 640 ok" in text and "exposure 100 -> 50 REFUSED" in text and "gain 4 -> 0 REFUSED" in text


def test_calibrate_cli_homography_from_markers_and_points(tmp_path, capsys, cfg):
    img, px = render_pose(ARCH, 640, 480)
    png = _png(tmp_path / "arch.png", img)
    out = tmp_path / "vision_calibration.yaml"
    assert calibrate_cli.main(["points", str(png)]) == 0
    printed = capsys.readouterr().out.strip()
    got = np.array([[float(v) for v in p.split(",")] for p in printed.split(";")])
    assert np.abs(got - px).max() < 0.5
    assert calibrate_cli.main(["homography", "--markers", str(png), "--out", str(out)]) == 0
    assert "worst residual" in capsys.readouterr().out
    c = cal.read_calibration(out)
    assert c.image_size == (640, 480) and c.homography is not None
    # a white balance of another frame size into it is refused (one file per camera and size)
    small = np.full((240, 320, 3), 120, np.uint8)
    assert (
        calibrate_cli.main(["white", "--source", str(_png(tmp_path / "s.png", small)), "--out", str(out)])
        == 2
    )
    assert "image_size [640, 480]" in capsys.readouterr().err


def _config_with(tmp_path, calibration=None):
    """A copy of config/ (what the hw graph reads), with a rig calibration if given."""
    import shutil

    d = tmp_path / "config"
    shutil.copytree(CONFIG, d)
    (d / "vision_calibration.yaml").unlink(missing_ok=True)
    if calibration is not None:
        cal.write_calibration(d / "vision_calibration.yaml", calibration)
    return d


def _camera_argv(config):
    (cam,) = [n for n in graph_plan.plan("hw", config=config) if n.name == "wbrd_camera"]
    return list(cam.argv)


def test_hw_dry_run_names_the_rig_calibration(tmp_path):
    """wbrd_graph.sh hw --dry-run (as typed, with the config dir it reads) passes the rig's
    calibration file to the camera node when it exists, and nothing when it does not."""
    config = _config_with(tmp_path, {"image_size": [640, 480], "white_balance": [1.1, 1.0, 0.9]})
    env = ros_env(0, {"WBRD_CONFIG_DIR": str(config)})
    r = subprocess.run(
        ["bash", str(ROOT / "ros2_ws" / "wbrd_graph.sh"), "hw", "--dry-run"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    (line,) = [ln for ln in r.stdout.splitlines() if "wbrd_camera" in ln and "--ros-args" in ln]
    assert f"calibration_file:={(config / 'vision_calibration.yaml').resolve()}" in line
    bare = _config_with(tmp_path / "bare")
    assert not any("calibration_file" in a for a in _camera_argv(bare))


def _run_camera(tmp_path, config, frames):
    """The hw graph's camera node command line on a folder of frames (source:=folder wins)."""
    argv = _camera_argv(config)
    i = argv.index("--ros-args")
    return NodeProcess(
        "wbrd_vision",
        "wbrd_camera",
        argv[i:] + ["-p", "source:=folder", "-p", f"path:={frames}"],
        next_domain(),
        tmp_path,
    )


def _wait_exit(proc, timeout=60.0):
    try:
        proc.proc.wait(timeout)
    except subprocess.TimeoutExpired:
        pass
    return proc.proc.poll()


def test_camera_node_logs_the_calibration_and_refuses_a_wrong_resolution(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    img, _ = render_pose(ARCH, 640, 480)
    _png(frames / "0000.png", img)
    good = _config_with(tmp_path / "good", {"image_size": [640, 480], "white_balance": [1.1, 1.0, 0.9]})
    node = _run_camera(tmp_path / "good", good, frames)
    try:
        want = f"calibration={(good / 'vision_calibration.yaml').resolve()} (640x480: white balance)"
        wait_for(lambda: want in node.log() or node.proc.poll() is not None, 60, None, want)
        assert want in node.log(), node.log()
    finally:
        node.stop()
    wrong = _config_with(tmp_path / "wrong", {"image_size": [320, 240], "white_balance": [1.1, 1.0, 0.9]})
    node = _run_camera(tmp_path / "wrong", wrong, frames)
    try:
        rc = _wait_exit(node)
        log = node.log()
    finally:
        node.stop()
    assert rc == 2, log
    assert "was made for 320x240 frames, the camera gives 640x480" in log, log


def test_advance_meter_needs_a_homography_and_both_tips():
    from wbrd_vision.floor import AdvanceMeter

    assert not AdvanceMeter(Calibration()).enabled
    h = np.diag([0.01, -0.01, 1.0])  # 1 px = 1 cm, image v down = plane z down
    meter = AdvanceMeter(Calibration(homography=h))
    pts = np.c_[np.linspace(100.0, 160.0, 7), np.full(7, 50.0)]
    assert np.isnan(meter.update(np.where(np.arange(7)[:, None] == 0, np.nan, pts)))  # rear tip unseen
    assert meter.update(pts) == 0.0  # the first frame with both tips: the start
    assert meter.update(pts + [12.0, 3.0]) == pytest.approx(0.12)


def test_lighting_out_of_range_is_reported(cfg):
    """Issue 24 item 6 (part): a frame whose floor needs more white balance than
    hsv.wb_max_gain, or is clipped, is flagged (Segmenter.lighting, in the Measurement's reason
    when joints are NaN, and the node's diagnostics), not silently half-valid; normal frames
    are not flagged."""
    import synth

    rng = np.random.default_rng(5)
    th, pts = synth.random_pose(rng, 640, 480, 700.0, 1)
    ok = synth.render(pts, th, 1, 640, 480, 700.0, rng, synth.Effects())
    pipe = MarkerPipeline(cfg, tracking=False)
    pipe.process(ok.image)
    assert pipe.seg.lighting == ""
    far = synth.render(pts, th, 1, 640, 480, 700.0, rng, synth.Effects(gain=0.6, wb=(2.0, 1.0, 0.4)))
    m = pipe.process(far.image)
    assert "white balance beyond x1.6" in pipe.seg.lighting
    assert np.all(np.isfinite(m.angles)) or "lighting out of range" in m.reason
    dark = synth.render(pts, th, 1, 640, 480, 700.0, rng, synth.Effects(gain=0.04))
    m = pipe.process(dark.image)
    assert "too dark or saturated" in pipe.seg.lighting and "lighting out of range" in m.reason


def test_one_frame_at_the_zero_pose_makes_a_calibration(tmp_path, capsys):
    """wbrd_calibrate zero on a single image of the twin at its zero pose (640x480) writes
    offsets within 0.3 deg of 0 (measured 0.175 deg max, joint 1) and the frame size."""
    img, _ = render_pose(np.zeros(5), 640, 480)
    out = tmp_path / "cal.yaml"
    assert (
        calibrate_cli.main(["zero", "--source", str(_png(tmp_path / "zero.png", img)), "--out", str(out)])
        == 0
    )
    c = cal.read_calibration(out)
    print(f"zero offsets from one frame: {np.degrees(c.zero_offsets).round(3)} deg")
    assert c.image_size == (640, 480)
    assert np.abs(np.degrees(c.zero_offsets)).max() < 0.3
