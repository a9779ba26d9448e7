"""Paired Monte-Carlo comparison (wbrd_lab.paired) and ``control_montecarlo.py --baseline``:
the per-twin log change, its standard error, and the refusals; the benchmark end to end on
real twins (its own runs as the baseline: deterministic, so the change is exactly 0)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from wbrd_lab.paired import by_seed, paired_log_change

ROOT = Path(__file__).resolve().parents[2]


def test_log_change_is_the_geometric_mean_ratio_with_its_standard_error():
    base = {1: 0.02, 2: 0.04, 3: 0.01, 4: 0.03}
    new = {1: 0.01, 2: 0.04, 3: 0.02, 4: 0.015, 9: 5.0}  # seed 9 is not in base: ignored
    p = paired_log_change(base, new)
    d = np.log([0.5, 1.0, 2.0, 0.5])
    assert p["n"] == 4 and p["wins"] == 2
    assert p["change"] == pytest.approx(d.mean(), abs=1e-12)
    assert p["se"] == pytest.approx(d.std(ddof=1) / 2.0, abs=1e-12)
    # x2 and /2 cancel: a log change is symmetric
    assert paired_log_change({1: 1.0, 2: 1.0}, {1: 2.0, 2: 0.5})["change"] == pytest.approx(0.0, abs=1e-15)


def test_by_seed_keeps_one_controllers_random_twins():
    runs = [
        {"controller": "hadrc", "plant": "nominal", "rms": 0.01},
        {"controller": "hadrc", "plant": 1000, "rms": 0.02, "energy_integral": 3.0},
        {"controller": "pd", "plant": 1000, "rms": 0.05},
        {"controller": "hadrc", "plant": 1001, "rms": 0.03, "energy_integral": 4.0},
    ]
    assert by_seed(runs, "hadrc") == {1000: 0.02, 1001: 0.03}
    assert by_seed(runs, "hadrc", "energy_integral") == {1000: 3.0, 1001: 4.0}
    assert by_seed(runs, "pid") == {}


@pytest.mark.parametrize(
    "base,new,words",
    [
        ({1: 0.02}, {1: 0.03}, "1 shared"),
        ({1: 0.02, 2: 0.01}, {3: 0.02, 4: 0.01}, "0 shared"),
        ({1: 0.02, 2: 0.0}, {1: 0.02, 2: 0.01}, "seeds [2]"),
        ({1: 0.02, 2: 0.01}, {1: math.nan, 2: 0.01}, "seeds [1]"),
    ],
)
def test_too_few_shared_twins_or_a_bad_value_is_refused(base, new, words):
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        paired_log_change(base, new)


def _montecarlo(tmp_path, *args):
    return subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "control_montecarlo.py"), "--controllers", "hadrc", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_montecarlo_against_its_own_runs_changes_nothing_and_refuses_other_twins(tmp_path):
    first = _montecarlo(tmp_path, "--plants", "2", "--jobs", "2", "--out", str(tmp_path / "a"))
    assert first.returncode == 0, first.stderr[-2000:]
    again = _montecarlo(tmp_path, "--plants", "2", "--jobs", "2", "--baseline", str(tmp_path / "a"))
    assert again.returncode == 0, again.stderr[-2000:]
    out = json.loads(again.stdout.strip().splitlines()[-1])
    # the runner is deterministic for a seed: the same twins give the same runs
    assert out["paired_n_hadrc"] == 2
    assert out["paired_rms_change_hadrc"] == 0.0 and out["paired_rms_se_hadrc"] == 0.0
    assert out["paired_energy_change_hadrc"] == 0.0
    assert out["paired_wins_hadrc"] == 0
    assert "lower on 0/2 twins" in again.stderr
    # other twins: refused before anything runs (exit 2, argparse), naming the way out
    other = _montecarlo(tmp_path, "--plants", "2", "--first-seed", "7000", "--baseline", str(tmp_path / "a"))
    assert other.returncode == 2
    assert "0 of its twins are in this run" in other.stderr and "--first-seed" in other.stderr
    assert "[montecarlo]" not in other.stderr
    # not a runs.json
    (tmp_path / "bad.json").write_text('{"rms": 1}')
    bad = _montecarlo(tmp_path, "--plants", "2", "--baseline", str(tmp_path / "bad.json"))
    assert bad.returncode == 2 and "not a runs.json" in bad.stderr


def test_ratio_frontier_reports_every_setting_with_its_paired_change(tmp_path):
    """benchmarks/ratio_frontier.py end to end on two twins, the defaults and two scales (one
    the certificate rejects): the JSON keys, the defaults' paired change exactly 0, the ratio
    its two RMS figures, a rejected setting as failures with nulls, the plot."""
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "ratio_frontier.py"),
            "--plants",
            "2",
            "--scales",
            "0.8,1.2",
            "--no-joints",
            "--out",
            str(tmp_path),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    rows = {r["name"]: r for r in out["settings"]}
    assert list(rows) == ["defaults", "bandwidth x0.8", "bandwidth x1.2"]
    assert rows["defaults"]["paired_change"] == 0.0 and rows["defaults"]["paired_se"] == 0.0
    # x1.2 is beyond what the certificate accepts: 3 failures (2 twins + nominal), no figures
    rejected = rows.pop("bandwidth x1.2")
    assert rejected["failures"] == 3 and rejected["ratio"] is None and rejected["rms_random"] is None
    assert any("certificate" in reason for reason in rejected["failure_reasons"])
    for r in rows.values():
        assert r["ratio"] == pytest.approx(r["rms_random"] / r["rms_nominal"])
        assert 0.0 < r["rms_nominal"] < 0.1 and 0.0 < r["rms_random"] < 0.1 and r["failures"] == 0
    assert rows["bandwidth x0.8"]["paired_change"] != 0.0  # a different controller, other runs
    assert set(out["meeting_ratio"]) <= set(rows)
    assert (tmp_path / "ratio_frontier.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "frontier.json").read_text()) == out
    bad = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "ratio_frontier.py"), "--scales", "0.8,x"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2 and "--scales" in bad.stderr
