"""wbrd_report of three bags: the paper's figures as PNGs, one self-contained HTML page, JSON,
labelled from each bag's metadata."""

import json

import numpy as np
import pytest
from PIL import Image
from wbrd_lab.redrive import controller_params, redrive

from graph_util import ROOT, executable, run_json

FIXTURE = ROOT / "bags" / "gait_hadrc_1cycle"


def test_report_of_three_bags(tmp_path):
    pd = redrive(FIXTURE, tmp_path / "pd", controller_params(FIXTURE, controller="pd"))
    pid = redrive(FIXTURE, tmp_path / "pid", controller_params(FIXTURE, controller="pid"))
    assert pd.ticks == pid.ticks > 150
    res, out = run_json(
        [
            executable("wbrd_bag", "wbrd_report"),
            FIXTURE,
            tmp_path / "pd",
            tmp_path / "pid",
            "--out",
            tmp_path / "rep",
        ],
        timeout=300,
    )
    assert json.loads((tmp_path / "rep" / "report.json").read_text()) == res
    names = sorted(p.name for p in (tmp_path / "rep").iterdir())
    assert names == [
        "fig7_joints.png",
        "fig8_energy.png",
        "fig9_delta.png",
        "report.html",
        "report.json",
        "summary.png",
    ]
    for f in res["figures"]:
        w, h = Image.open(f).size
        assert w > 300 and h > 150
    page = (tmp_path / "rep" / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 4 and "src='http" not in page  # self-contained
    runs = res["runs"]
    assert [r["custom_data"]["controller"] for r in runs] == ["hadrc", "pd", "pid"]
    assert "re-drive" in runs[1]["label"] and "re-drive" not in runs[0]["label"]
    rec = runs[0]
    assert rec["phases"] == 2 and rec["cycles"] == 1 and rec["failures"] == 0
    assert 5.0 < rec["cm_per_cycle"] < 20.0  # the twin's ~11 cm per cycle
    assert 0.0 < rec["rms_error_rad"] < 0.05
    assert all(r["energy_u2_s"] > 0 for r in runs)
    for lab in (r["label"] for r in runs):
        assert lab.split(":")[0] in page


def test_one_bag_writes_run_png_into_the_bag_folder(tmp_path):
    import shutil

    bag = tmp_path / "bag"
    shutil.copytree(FIXTURE, bag)
    res, out = run_json([executable("wbrd_bag", "wbrd_report"), bag], timeout=300)
    assert (bag / "run.png").is_file() and (bag / "report.html").is_file()
    assert res["ticks"] > 150 and res["plot"] == str(bag / "run.png")


def test_the_reports_tracking_rms_matches_an_independent_reading_of_the_bag():
    """The figure the walk tests bound (rms_error_rad) recomputed by a peer: rosbags (not our
    reader) decodes the fixture's reference and the twin's ground truth, paired on equal
    header stamps, RMS over ticks of the error's 2-norm."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from wbrd_bag import report

    series = {"/wbrd/reference": {}, "/wbrd/sim/joint_states": {}}
    with AnyReader([FIXTURE], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in series]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            series[conn.topic][(msg.header.stamp.sec, msg.header.stamp.nanosec)] = np.array(msg.position)
    ref, truth = series.values()
    errs = [truth[k] - ref[k] for k in ref if k in truth and np.all(np.isfinite(truth[k]))]
    peer = float(np.sqrt(np.mean([np.sum(e**2) for e in errs])))
    ours = report.summarise(report.load_run(FIXTURE))["rms_error_rad"]
    assert len(errs) > 150
    assert ours == pytest.approx(peer, rel=1e-9, abs=0)
