"""wbrd_tune at scale: two worker processes pointed at ONE Optuna storage (a journal file,
as on one machine; a PostgreSQL URL does the same across machines) complete one study with
no duplicated and no lost trial; the best feasible trial is written as a params file the
controller accepts, with the certificate checked first. Real Optuna, real in-process runs
(pybullet twin, ground-truth measurement to keep the trials short)."""

import os
import subprocess
import sys

import optuna
import yaml

from graph_util import ROOT, json_report
from wbrd_control.controller import WbrdController
from wbrd_control.params import load

PER_WORKER = 3
ARGS = [
    "--controller",
    "hadrc",
    "--study",
    "two_workers",
    "--scenarios",
    "nominal",
    "--measurement",
    "joint_states",
]


def _worker(storage, *extra):
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return subprocess.Popen(
        [sys.executable, "-m", "wbrd_lab.tune_cli", *ARGS, "--storage", storage, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def test_two_workers_share_one_study_without_duplicated_or_lost_trials(tmp_path):
    journal = tmp_path / "study.journal"
    storage = f"journal:{journal}"
    workers = [_worker(storage, "--trials", str(PER_WORKER), "--sampler-seed", str(s)) for s in (1, 2)]
    outs = [w.communicate(timeout=600) for w in workers]
    for w, (out, err) in zip(workers, outs):
        assert w.returncode == 0, err[-3000:]
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    study = optuna.load_study(
        study_name="two_workers", storage=JournalStorage(JournalFileBackend(str(journal)))
    )
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 2 * PER_WORKER  # none lost, none extra
    assert sorted(t.number for t in trials) == list(range(2 * PER_WORKER))  # no duplicate numbers
    assert all(t.state is optuna.trial.TrialState.COMPLETE for t in trials)
    keys = {tuple(sorted(t.params.items())) for t in trials}
    assert len(keys) == 2 * PER_WORKER  # every trial its own point
    # each worker's log names its own trials; together they are the study's
    logged = [
        int(line.split("trial ")[1].split(":")[0])
        for _, err in outs
        for line in err.splitlines()
        if line.startswith("[wbrd_tune]")
    ]
    assert sorted(logged) == list(range(2 * PER_WORKER))

    best = tmp_path / "best.yaml"
    w = _worker(storage, "--trials", "0", "--write-best", str(best))
    out, err = w.communicate(timeout=300)
    assert w.returncode == 0, err[-3000:]
    summary = json_report(out)
    assert summary["trials"] == 2 * PER_WORKER
    assert "certificate ACCEPTED" in best.read_text().splitlines()[0]
    section = yaml.safe_load(best.read_text())["/**/wbrd_controller"]["ros__parameters"]
    assert section["hadrc"]["wo"] == [summary["best_params"]["wo"]] * 5
    p, robot = load([str(best)])  # the graph's loader takes it
    assert list(p.hadrc.wc) == [summary["best_params"]["wc"]] * 5
    assert WbrdController(p, robot).certificate.ok


def test_a_study_refuses_another_controller(tmp_path):
    storage = f"journal:{tmp_path / 's.journal'}"
    w = _worker(storage, "--trials", "0")
    assert w.communicate(timeout=120) and w.returncode == 0
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "wbrd_lab.tune_cli",
            "--controller",
            "pd",
            "--study",
            "two_workers",
            "--storage",
            storage,
            "--trials",
            "0",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert r.returncode == 2 and "tunes hadrc, not pd" in r.stderr
