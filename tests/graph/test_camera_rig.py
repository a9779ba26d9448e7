"""The hw camera path end to end on a recording (issue 24, Must show 2): a walk rendered by the
twin's camera (side view from a fixed camera, as the real rig; 640x480) is written as a
lossless video into tmp_path (no fixture in git), calibrated from its first frame (the robot at
the arch, a known pose: ``wbrd_calibrate homography --markers``), and the hw graph's own
``wbrd_camera`` command line (``graph_plan.plan("hw")``, with that calibration found in its
config dir) is run on it with ``-p source:=video``. Its ``joint_states`` are compared with the
rendered joint angles and its ``camera/advance`` with the markers' true advance.

Measured (pytest -s tests/graph/test_camera_rig.py, 2 cycles, 61 frames): homography residual
0.16 mm; angles 0.132 deg RMS (max 0.61) against the 0.5 deg bound; advance 24.18 cm vs
24.14 cm true (0.13 %, bound 5 %); frame stamps 50.00 ms apart (the file's 50 ms: one clock
offset per run; bound +-0.1 ms)."""

import shutil
import subprocess

import numpy as np
import pytest

from graph_util import CONFIG, NodeProcess, RosHarness, next_domain, ros_env, wait_for
from wbrd_launch import graph_plan
from wbrd_sim import renderer
from wbrd_vision import calibration as cal

ARCH = np.radians([-40.0, 0.0, 80.0, 0.0, -40.0])
LINKS = np.array([0.100, 0.129, 0.129, 0.129, 0.129, 0.100])
FPS = 20.0


def walk(cycles: int = 2, steps: int = 15, rear0: float = -0.15):
    """Poses (joints, rear tip x) of an inchworm walk toward +x from the arch: flatten with the
    rear tip held (the front reaches forward), arch again with the front tip held (the rear
    is pulled in); the first pose is the calibration pose."""
    out = [(ARCH, rear0)]
    rear = rear0
    for _ in range(cycles):
        for i in range(1, steps + 1):
            out.append((ARCH * (1.0 - i / steps), rear))
        front = rear + cal.pose_plane_points(LINKS, np.zeros(5))[-1, 0]
        for i in range(1, steps + 1):
            q = ARCH * i / steps
            out.append((q, front - cal.pose_plane_points(LINKS, q)[-1, 0]))
        rear = out[-1][1]
    return out


def render_video(path, poses, width=640, height=480):
    """Render the poses (fixed camera), write them as FFV1 (lossless); returns the true joint
    angles and the markers' true advance (mid-point of the end markers along x, m)."""
    import cv2

    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), FPS, (width, height))
    assert w.isOpened()
    mids = []
    for q, rear in poses:
        img, _ = renderer.render_pose(q, width, height, base_xyz=(rear, 0.0, None))
        pts = renderer._POSE_PLANT.marker_points()
        mids.append(0.5 * (pts[0][0] + pts[-1][0]))
        w.write(cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    w.release()
    return np.array([q for q, _ in poses]), np.array(mids) - mids[0]


@pytest.mark.graph
def test_hw_camera_node_on_a_twin_recording(tmp_path):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from wbrd_common import contract
    from wbrd_common import ros as wros

    poses = walk()
    video = tmp_path / "walk.avi"
    truth_q, truth_adv = render_video(video, poses)
    config = tmp_path / "config"
    shutil.copytree(CONFIG, config)
    calib = config / "vision_calibration.yaml"
    calib.unlink(missing_ok=True)
    cli = graph_plan.executable_path("wbrd_vision", "wbrd_calibrate", graph_plan.prefix())
    r = subprocess.run(
        [
            str(cli),
            "homography",
            "--markers",
            str(video),
            f"--origin={poses[0][1]:.4f},0",
            "--out",
            str(calib),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=ros_env(0),
    )
    assert r.returncode == 0, r.stderr
    print(r.stdout.strip())
    (cam,) = [n for n in graph_plan.plan("hw", config=config) if n.name == "wbrd_camera"]
    argv = list(cam.argv)
    assert f"calibration_file:={calib.resolve()}" in argv
    domain = next_domain()
    node = NodeProcess(
        "wbrd_vision",
        "wbrd_camera",
        argv[argv.index("--ros-args") :] + ["-p", "source:=video", "-p", f"path:={video}"],
        domain,
        tmp_path,
        env=ros_env(domain, {"WBRD_CONFIG_DIR": str(config)}),
    )
    ros = RosHarness(domain)
    try:
        got, adv = [], []
        # the writers keep 200 samples (contract SENSOR) for a reader that asks for them
        late = wros.qos_profile(contract.QoSSpec("reliable", "transient_local", 200))
        ros.node.create_subscription(JointState, f"{contract.NAMESPACE}/joint_states", got.append, late)
        ros.node.create_subscription(Float64, f"{contract.NAMESPACE}/camera/advance", adv.append, late)
        wait_for(
            lambda: (len(got) >= len(poses) and len(adv) >= len(poses)) or node.proc.poll() is not None,
            120,
            ros.spin,
            f"{len(poses)} joint_states and camera/advance",
        )
        log = node.log()
    finally:
        ros.close()
        node.stop()
    assert len(got) == len(poses), log
    assert f"calibration={calib.resolve()} (640x480: homography)" in log
    meas = np.array([m.position for m in got])
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got])
    err = np.degrees(meas - truth_q)
    rms = float(np.sqrt(np.mean(err**2)))
    a = np.array([m.data for m in adv])
    rel = abs(a[-1] - truth_adv[-1]) / truth_adv[-1]
    print(
        f"camera on the twin recording: {len(got)} frames, angles rms {rms:.3f} deg "
        f"(max {np.abs(err).max():.3f}), advance {a[-1] * 100:.2f} cm vs truth "
        f"{truth_adv[-1] * 100:.2f} cm ({rel * 100:.2f} %), frame spacing "
        f"{np.diff(stamps).min() * 1e3:.2f}-{np.diff(stamps).max() * 1e3:.2f} ms"
    )
    assert np.all(np.isfinite(meas))
    assert rms <= 0.5
    assert rel <= 0.05
    # played at its own stamps: the file's 50 ms spacing
    assert np.allclose(np.diff(stamps), 1.0 / FPS, atol=1e-4)
