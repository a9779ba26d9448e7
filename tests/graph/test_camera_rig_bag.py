"""Frames in the hil bag and their re-vision (issue 24, Must show 3): the hil graph's camera node
publishes every measured frame (config/vision.yaml hw_frames_every: 1) as a PNG
CompressedImage, the recorder keeps them, and ``wbrd_angles --bag`` re-runs the pipeline on
them: with the run's parameters the joint angles are the recorded ones bit for bit; with
other parameters (a zero offset of 1 deg on joint 3) it reports the differences per joint.

Measured (pytest -s tests/graph/test_camera_rig_bag.py, 1-cycle hil walk): 205 frames and
208 joint_states in the bag (3 re-sent measurements); re-vision with the run's parameters:
205 of 205 compared, identical, max difference 0 on every joint; with the offset: joint 3
1.000 deg RMS and max, the others 0."""

import json
import subprocess

import numpy as np
import pytest
import yaml

from graph_util import json_report, run_walk
from wbrd_bag.bag_reader import read_messages
from wbrd_launch import graph_plan

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def hil_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("hil_frames")
    r = run_walk(
        "scripts/walk_twin.sh", "hil", "--cycles", "1", out=out, extra_env={"WBRD_BAGS": str(out / "bags")}
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    json_report(r.stdout)
    (bag,) = sorted((out / "bags").iterdir())
    return bag, out


def _angles(bag, *args):
    exe = graph_plan.executable_path("wbrd_vision", "wbrd_angles", graph_plan.prefix())
    r = subprocess.run(
        [str(exe), "--bag", str(bag), "--json", *args], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_hil_bag_holds_the_measured_frames(hil_bag):
    bag, _ = hil_bag
    n = {"frames": 0, "joint_states": 0}
    for m in read_messages(bag):
        if m.topic == "/wbrd/camera/compressed":
            n["frames"] += 1
            assert m.type == "sensor_msgs/msg/CompressedImage"
        elif m.topic == "/wbrd/joint_states":
            n["joint_states"] += 1
    print(f"hil bag: {n}")
    assert n["frames"] > 100
    # one frame per measurement (a re-sent measurement is recorded twice, its frame once)
    assert n["frames"] <= n["joint_states"] <= 1.05 * n["frames"]


def test_revision_reproduces_the_recorded_angles_and_reports_other_parameters(hil_bag, tmp_path):
    bag, _ = hil_bag
    same = _angles(bag)
    print(f"re-vision, run's parameters: {same}")
    assert same["identical"], same
    assert same["compared"] >= 0.98 * same["frames"] and same["frames"] > 100
    assert same["max_diff_deg"] == [0.0] * 5
    other = tmp_path / "other.yaml"
    other.write_text(
        yaml.safe_dump(
            {
                "wbrd_camera": {
                    "ros__parameters": {"calibration": {"zero_offsets_deg": [0.0, 0.0, 1.0, 0.0, 0.0]}}
                }
            }
        )
    )
    plot = tmp_path / "diff.png"
    diff = _angles(bag, "--params", str(other), "--plot", str(plot))
    assert plot.stat().st_size > 5000
    print(f"re-vision, joint 3 offset 1 deg: {diff}")
    assert not diff["identical"]
    assert diff["max_diff_deg"][2] == pytest.approx(1.0, abs=1e-9)
    assert diff["rms_diff_deg"][2] == pytest.approx(1.0, abs=1e-9)
    assert np.allclose([diff["max_diff_deg"][j] for j in (0, 1, 3, 4)], 0.0)


def test_report_scores_the_hil_run_on_camera_and_true_error(hil_bag):
    """One scoring (issue 24 item 5): a run with ground truth gets both errors; the camera's is
    the larger (it adds the vision's own error to the tracking error). Measured on the 1-cycle
    hil walk (pytest -s this file): camera 1.003 deg RMS, true 0.837 deg, 12.2 cm/cycle;
    bound: camera <= 1.5 x 1.003 deg."""
    from wbrd_bag import report

    s = report.summarise(report.load_run(bag := hil_bag[0]))
    print(
        f"hil run {bag.name}: camera RMS {np.degrees(s['camera_rms_error_rad']):.3f} deg, "
        f"true RMS {np.degrees(s['true_rms_error_rad']):.3f} deg, {s['cm_per_cycle']} cm/cycle"
    )
    assert s["true_rms_error_rad"] == s["rms_error_rad"] and s["measured_from"] == "sim/joint_states"
    assert 0.0 < s["true_rms_error_rad"] < s["camera_rms_error_rad"] <= 1.5 * np.radians(1.003)
    assert s["advance_from"] == "sim/advance" and s["camera_cm_per_cycle"] is None  # no homography in hil
    assert report.compared_on([s]).startswith("true error")


def test_report_of_a_hardware_run_uses_the_camera():
    """A hardware run (no ground truth): scored on the camera's error, cm/cycle from
    camera/advance; compared with a twin run, the comparison is on the camera's error."""
    from wbrd_bag import report

    ts = np.arange(40) * 0.05
    ref = [(t, np.full(5, 0.1)) for t in ts]
    meas = [(t, np.full(5, 0.1 + 0.01)) for t in ts]
    hw = {
        "series": {"reference": ref, "joint_states": meas, "sim/joint_states": [], "actuation": []},
        "modes": [(0.0, "b"), (1.0, "a"), (1.9, "idle")],
        "advance": [],
        "camera_advance": [(1.9, 0.105)],
    }
    s = report.summarise(hw)
    assert s["camera_rms_error_rad"] == pytest.approx(np.sqrt(5) * 0.01)
    assert s["true_rms_error_rad"] is None and s["measured_from"] == "joint_states"
    assert s["advance_from"] == "camera/advance" and s["cm_per_cycle"] == pytest.approx(10.5)
    twin = dict(hw, series=dict(hw["series"], **{"sim/joint_states": ref}), advance=[(1.9, 0.1)])
    t = report.summarise(twin)
    assert t["true_rms_error_rad"] == 0.0 and t["true_cm_per_cycle"] == pytest.approx(10.0)
    assert t["camera_cm_per_cycle"] == pytest.approx(10.5)
    assert report.compared_on([s, t]).startswith("camera error")


def test_camera_node_plays_the_bag_at_its_own_stamps(hil_bag, tmp_path):
    """source:=bag (issue 24 item 2): the hil graph's camera command line on the bag's
    camera/compressed gives the recorded joint angles again, frame for frame (measured: 207 of
    207 identical; 215 of 215 on another run), its stamps spaced as recorded (measured 0.000 ms
    off; bound 0.1 ms)."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from graph_util import NodeProcess, RosHarness, next_domain, wait_for
    from wbrd_common import contract
    from wbrd_common import ros as wros

    bag, _ = hil_bag
    rec = {}
    for m in read_messages(bag):
        if m.topic == "/wbrd/joint_states":
            js = deserialize_message(m.data, JointState)
            rec.setdefault((js.header.stamp.sec, js.header.stamp.nanosec), np.array(js.position))
    frames = []
    for m in read_messages(bag):
        if m.topic == "/wbrd/camera/compressed":
            from sensor_msgs.msg import CompressedImage

            c = deserialize_message(m.data, CompressedImage)
            frames.append((c.header.stamp.sec, c.header.stamp.nanosec))
    want = [rec[k] for k in sorted(set(frames))]
    (cam,) = [n for n in graph_plan.plan("hil") if n.name == "wbrd_camera"]
    argv = list(cam.argv)
    domain = next_domain()
    node = NodeProcess(
        "wbrd_vision",
        "wbrd_camera",
        argv[argv.index("--ros-args") :]
        + ["-p", "source:=bag", "-p", f"path:={bag}", "-p", "reference_hint:=false", "-p", "frames_every:=0"],
        domain,
        tmp_path,
    )
    ros = RosHarness(domain)
    got = []
    try:
        late = wros.qos_profile(contract.QoSSpec("reliable", "transient_local", 200))
        ros.node.create_subscription(JointState, f"{contract.NAMESPACE}/joint_states", got.append, late)
        wait_for(lambda: len(got) >= len(want) or node.proc.poll() is not None, 120, ros.spin, "joint_states")
        log = node.log()
    finally:
        ros.close()
        node.stop()
    assert len(got) == len(want), log
    again = np.array([m.position for m in got])
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got])
    print(f"bag source: {len(got)} frames, max |diff| {np.nanmax(np.abs(again - np.array(want))):.3g} rad")
    assert np.array_equal(again, np.array(want), equal_nan=True)
    keys = sorted(set(frames))
    spacing = np.diff([sec + 1e-9 * ns for sec, ns in keys])
    print(
        f"recorded spacing {spacing.min() * 1e3:.1f}-{spacing.max() * 1e3:.1f} ms, played max error "
        f"{np.abs(np.diff(stamps) - spacing).max() * 1e3:.3f} ms"
    )
    assert np.allclose(np.diff(stamps), spacing, atol=1e-4)
