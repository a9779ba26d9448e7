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
    diff = _angles(bag, "--params", str(other))
    print(f"re-vision, joint 3 offset 1 deg: {diff}")
    assert not diff["identical"]
    assert diff["max_diff_deg"][2] == pytest.approx(1.0, abs=1e-9)
    assert diff["rms_diff_deg"][2] == pytest.approx(1.0, abs=1e-9)
    assert np.allclose([diff["max_diff_deg"][j] for j in (0, 1, 3, 4)], 0.0)
