"""wbrd_tune: controller gain tuning with Optuna over a scenario set, with the in-process
runner (wbrd_lab.inprocess) as the evaluator. The command: ``wbrd_lab.tune_cli``.

* Objective (minimised): mean over the scenario set of RMS ||Delta|| (rad) plus
  ``energy_weight`` x mean energy (integral of u^2 dt, counts^2 s) / 1e6. Constraint: no
  failure (time-out, safe stop, limit violation) on any scenario; a trial that fails one,
  or whose gains the certificate rejects, is kept as infeasible (``trial.set_constraint``:
  the sampler learns to avoid it) with the objective penalised by 1 rad per failure.
* Search space per controller (``SPACES``): H-ADRC bandwidths wc, wo (one value for all
  joints), disturbance order p and adaptation rate; PD / PID the scales of the paper's gains
  (kp, kd, and ki for PID). PD and PID go through the same tool with the same budget.
* Scaling: the study lives in an Optuna storage. One machine: a journal file
  (``--storage journal:PATH``, default ``tuning/<study>.journal``; safe for several worker
  processes on one file system) or SQLite (``sqlite:///PATH``). Many machines: every worker
  gets the same PostgreSQL URL (``postgresql+psycopg2://user:pw@host/db``, needs a driver
  installed) and the same ``--study``; each worker runs ``--trials`` trials, the study holds
  them all. Parallel runs are processes (one pybullet client per process).
* ``--write-best FILE``: the best feasible trial's parameters as a ROS params file of
  ``wbrd_controller`` (the graph takes it with ``--params-file``); the controller is built
  with its certificate first and nothing is written when the certificate rejects it.

Scenario set entries (``--scenarios``, comma-separated): ``nominal`` (config as is),
``random:SEED`` (a randomised twin, sim.yaml ``random``), ``random:A-B`` (seeds A..B), or a
scenario name/path of config/scenarios.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import yaml

from wbrd_common import config as cfg
from wbrd_control.controller import WbrdController

from .inprocess import controller_params, run

# optuna is imported inside the functions that use it: an optional dependency (the tuner's
# only), so the scenario set and the evaluator import and run without it

SPACES = ("hadrc", "pd", "pid")
PENALTY = 1.0  # rad added per failed scenario


def scenario_set(spec: str) -> List[Tuple[str, Optional[str], Dict[str, Any]]]:
    """``--scenarios`` -> [(label, scenario name or None, sim overrides)]."""
    out: List[Tuple[str, Optional[str], Dict[str, Any]]] = []
    for item in (s.strip() for s in spec.split(",")):
        if not item:
            continue
        if item == "nominal":
            out.append((item, None, {}))
        elif item.startswith("random:"):
            rng = item.split(":", 1)[1]
            lo, _, hi = rng.partition("-")
            try:
                seeds = range(int(lo), int(hi or lo) + 1)
            except ValueError:
                raise cfg.ConfigError(
                    f"--scenarios: bad entry {item!r} (random:SEED or random:A-B)"
                ) from None
            out += [(f"random:{s}", None, {"seed": s, "random": {"enabled": True, "seed": s}}) for s in seeds]
        else:
            out.append((item, item, {}))
    if not out:
        raise cfg.ConfigError("--scenarios: empty scenario set")
    return out


def suggest(trial, controller: str) -> Dict[str, Any]:
    """The trial's ControllerParams changes (dotted keys)."""
    if controller == "hadrc":
        wc = trial.suggest_float("wc", 5.0, 10.0)
        wo = trial.suggest_float("wo", 10.0, 30.0)
        return {
            "hadrc.wc": [wc] * 5,
            "hadrc.wo": [wo] * 5,
            "hadrc.p": trial.suggest_int("p", 0, 1),
            "hadrc.adapt_gamma": trial.suggest_float("adapt_gamma", 50.0, 1000.0, log=True),
            "hadrc.adapt_min_scale": trial.suggest_float("adapt_min_scale", 0.3, 1.0),
            "hadrc.barrier_gain": trial.suggest_float("barrier_gain", 0.0, 4.0),
        }
    pre = "pd" if controller == "pd" else "pid"
    ch = {
        f"baseline.{pre}_kp_scale": trial.suggest_float("kp_scale", 0.1, 1.5),
        f"baseline.{pre}_kd_scale": trial.suggest_float("kd_scale", 0.0, 0.1),
    }
    if controller == "pid":
        ch["baseline.pid_ki_scale"] = trial.suggest_float("ki_scale", 0.5, 15.0)
    return ch


def changes_of(params: Dict[str, Any], controller: str):
    """Replay a trial's params (``trial.params``) as ControllerParams changes."""
    import optuna

    return suggest(optuna.trial.FixedTrial(params), controller)


def evaluate(
    controller: str,
    changes: Dict[str, Any],
    scenarios,
    cycles: int,
    measurement: str,
    energy_weight: float,
    control_files: Sequence[str] = (),
) -> Dict[str, Any]:
    """Run the set; {objective, rms, energy, failures, runs}. A certificate rejection is
    one failure per scenario (nothing is run)."""
    runs, fails = [], 0
    try:
        for label, scen, over in scenarios:
            r = run(
                controller,
                cycles,
                scenario=scen,
                sim_overrides={"measurement": measurement, **over},
                control_files=control_files,
                control_changes=changes,
            )
            runs.append({"scenario": label, **r.summary()})
            fails += int(r.failed)
    except cfg.ConfigError as exc:
        return {
            "objective": PENALTY * (1 + len(scenarios)),
            "rms": float("nan"),
            "energy": float("nan"),
            "failures": len(scenarios),
            "runs": [],
            "error": str(exc).splitlines()[0],
        }
    rms = sum(r["rms"] for r in runs) / len(runs)
    energy = sum(r["energy_integral"] for r in runs) / len(runs)
    return {
        "objective": rms + energy_weight * energy * 1e-6 + PENALTY * fails,
        "rms": rms,
        "energy": energy,
        "failures": fails,
        "runs": runs,
    }


def open_study(study: str, storage: str, controller: str, seed: Optional[int] = None):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    if storage.startswith("journal:"):
        path = Path(storage.split(":", 1)[1])
        path.parent.mkdir(parents=True, exist_ok=True)
        store: Any = JournalStorage(JournalFileBackend(str(path)))
    else:
        store = storage  # sqlite:///..., postgresql://... (RDB storage)
    sampler = optuna.samplers.TPESampler(seed=seed)
    st = optuna.create_study(
        study_name=study, storage=store, load_if_exists=True, sampler=sampler, direction="minimize"
    )
    have = st.user_attrs.get("controller")
    if have is None:
        st.set_user_attr("controller", controller)
    elif have != controller:
        raise cfg.ConfigError(f"study {study!r} tunes {have}, not {controller}")
    return st


def best_feasible(st):
    import optuna

    ok = [
        t
        for t in st.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
        if t.user_attrs.get("failures", 1) == 0
    ]
    return min(ok, key=lambda t: t.value) if ok else None


def write_best(st, controller: str, path: Path, control_files: Sequence[str] = ()) -> Dict[str, Any]:
    """The best feasible trial as a wbrd_controller params file, certificate checked first."""
    t = best_feasible(st)
    if t is None:
        raise cfg.ConfigError("no feasible trial in the study: nothing written")
    ch = changes_of(t.params, controller)
    p, robot = controller_params(controller, 1, control_files, ch)
    cert = WbrdController(p, robot).certificate  # raises ConfigError when rejected
    nested: Dict[str, Any] = {}  # the controller is chosen at launch (--controller), not here
    for key, value in ch.items():
        cur = nested
        *head, leaf = key.split(".")
        for h in head:
            cur = cur.setdefault(h, {})
        cur[leaf] = [float(v) for v in value] if isinstance(value, list) else value
    text = (
        f"# wbrd_tune: best feasible trial {t.number} of study {st.study_name!r}: objective "
        f"{t.value:.5f}, RMS {t.user_attrs.get('rms', float('nan')):.5f} rad, energy "
        f"{t.user_attrs.get('energy', float('nan')):.4g} counts^2 s; certificate "
        f"{'ACCEPTED' if cert is not None and cert.ok else 'REJECTED'}\n"
    )
    text += yaml.safe_dump(
        {"/**/wbrd_controller": {"ros__parameters": nested}}, sort_keys=False, default_flow_style=None
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return {"trial": t.number, "value": t.value, "params": t.params, "file": str(path)}
