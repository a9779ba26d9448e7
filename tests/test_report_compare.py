"""wbrd_report of three bags: the paper's figures as PNGs, one self-contained HTML page, JSON,
labelled from each bag's metadata."""

import json
import subprocess

from PIL import Image
from wbrd_lab.redrive import controller_params, redrive

from graph_util import ROOT, executable, ros_env

FIXTURE = ROOT / "bags" / "gait_hadrc_1cycle"


def test_report_of_three_bags(tmp_path):
    pd = redrive(FIXTURE, tmp_path / "pd", controller_params(FIXTURE, controller="pd"))
    pid = redrive(FIXTURE, tmp_path / "pid", controller_params(FIXTURE, controller="pid"))
    assert pd.ticks == pid.ticks > 150
    out = subprocess.run(
        [
            str(executable("wbrd_bag", "wbrd_report")),
            str(FIXTURE),
            str(tmp_path / "pd"),
            str(tmp_path / "pid"),
            "--out",
            str(tmp_path / "rep"),
        ],
        capture_output=True,
        text=True,
        env=ros_env(0),
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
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
    out = subprocess.run(
        [str(executable("wbrd_bag", "wbrd_report")), str(bag)],
        capture_output=True,
        text=True,
        env=ros_env(0),
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert (bag / "run.png").is_file() and (bag / "report.html").is_file()
    assert res["ticks"] > 150 and res["plot"] == str(bag / "run.png")
