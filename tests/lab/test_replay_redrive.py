"""Re-drive: the recorded fixture run fed into the controller core again. With the recorded
parameters it reproduces the recorded commands; with PD it gives a bag the report compares."""

import json
import subprocess

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from wbrd_lab.redrive import controller_params, redrive

from graph_util import ROOT, executable, ros_env
from wbrd_bag.bag_reader import custom_data, node_parameters

FIXTURE = ROOT / "bags" / "gait_hadrc_1cycle"


def test_fixture_carries_the_controller_parameters():
    p = node_parameters(FIXTURE, "wbrd_controller")
    assert p is not None
    params = p["/**/wbrd_controller"]["ros__parameters"]
    assert params["controller"] == "hadrc" and params["auto_start"] is True
    assert custom_data(FIXTURE)["controller"] == "hadrc"


def test_redrive_with_the_recorded_parameters_reproduces_the_commands(tmp_path):
    res = redrive(FIXTURE, tmp_path / "same", controller_params(FIXTURE))
    assert (
        res.ticks > 150 and res.compared == res.ticks and res.skipped <= 5
    )  # re-sent and unanswered last ones
    print(res.summary())
    assert res.max_abs_difference <= 1.0  # within 1 duty count on every joint and tick
    # the new bag holds both command streams and their difference
    topics = {}
    for m in read_ros2_messages(str(next((tmp_path / "same").glob("*.mcap")))):
        topics.setdefault(m.channel.topic, []).append(m.ros_msg)
    for t in (
        "/wbrd/actuation",
        "/wbrd/recorded/actuation",
        "/wbrd/redrive/duty_difference",
        "/wbrd/joint_states",
        "/wbrd/reference",
        "/wbrd/recorded/reference",
    ):
        assert t in topics, t
    diffs = np.array([m.effort for m in topics["/wbrd/redrive/duty_difference"]])
    assert diffs.shape == (res.compared, 5) and np.abs(diffs).max() <= 1.0


def test_redrive_cli_with_pd_gives_a_bag_the_report_compares(tmp_path):
    pd = tmp_path / "pd.yaml"
    pd.write_text("/**/wbrd_controller:\n  ros__parameters:\n    controller: pd\n")
    out = subprocess.run(
        [
            str(executable("wbrd_lab", "wbrd_redrive")),
            str(FIXTURE),
            "--params",
            str(pd),
            "--out",
            str(tmp_path / "pd_bag"),
        ],
        capture_output=True,
        text=True,
        env=ros_env(0),
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout.strip().splitlines()[-1])
    assert s["controller"] == "pd" and s["ticks"] > 150
    assert s["max_abs_duty_difference"] > 1.0  # another law commands something else
    assert custom_data(tmp_path / "pd_bag")["controller"] == "pd"
    rep = subprocess.run(
        [
            str(executable("wbrd_bag", "wbrd_report")),
            str(FIXTURE),
            str(tmp_path / "pd_bag"),
            "--out",
            str(tmp_path / "rep"),
        ],
        capture_output=True,
        text=True,
        env=ros_env(0),
        timeout=300,
    )
    assert rep.returncode == 0, rep.stderr
    runs = json.loads(rep.stdout.strip().splitlines()[-1])["runs"]
    assert [r["custom_data"]["controller"] for r in runs] == ["hadrc", "pd"]
    assert runs[0]["energy_u2_s"] != pytest.approx(runs[1]["energy_u2_s"], rel=1e-3)


def test_redrive_refuses_a_missing_params_file(tmp_path):
    out = subprocess.run(
        [str(executable("wbrd_lab", "wbrd_redrive")), str(FIXTURE), "--params", str(tmp_path / "nope.yaml")],
        capture_output=True,
        text=True,
        env=ros_env(0),
        timeout=60,
    )
    assert out.returncode == 2 and "no such params file" in out.stderr
