"""``wbrd_tune``: the command of the gain tuner (the study, objective and search space:
``wbrd_lab.tune``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict

from wbrd_common import config as cfg

from . import tune


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="wbrd_tune",
        description="controller gain tuning with Optuna over a scenario set (in-process runner)",
    )
    ap.add_argument("--controller", choices=tune.SPACES, default="hadrc")
    ap.add_argument("--study", default=None, help="study name (default: tune_<controller>)")
    ap.add_argument(
        "--storage",
        default=None,
        help="journal:PATH (default tuning/<study>.journal), sqlite:///PATH or a PostgreSQL URL",
    )
    ap.add_argument("--trials", type=int, default=20, help="trials this worker runs (0: only --write-best)")
    ap.add_argument(
        "--scenarios",
        default="nominal,random:2000-2003",
        help="tuning set (the Monte-Carlo benchmark's plants are seeds 1000.., held out)",
    )
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--measurement", choices=("image", "joint_states"), default="image")
    ap.add_argument("--energy-weight", type=float, default=0.1, help="rad per 1e6 counts^2 s of energy")
    ap.add_argument("--params-file", action="append", default=[], help="base controller params file")
    ap.add_argument("--sampler-seed", type=int, default=None)
    ap.add_argument("--write-best", type=Path, default=None, help="params file for the best feasible trial")
    a = ap.parse_args(argv)
    study = a.study or f"tune_{a.controller}"
    storage = a.storage or f"journal:tuning/{study}.journal"
    try:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        scenarios = tune.scenario_set(a.scenarios)
        st = tune.open_study(study, storage, a.controller, a.sampler_seed)

        def objective(trial):
            ch = tune.suggest(trial, a.controller)
            res = tune.evaluate(
                a.controller, ch, scenarios, a.cycles, a.measurement, a.energy_weight, a.params_file
            )
            for k in ("rms", "energy", "failures"):
                trial.set_user_attr(k, res[k])
            trial.set_constraint("failures", float(res["failures"]))  # feasible when <= 0
            if "error" in res:
                trial.set_user_attr("error", res["error"])
            print(
                f"[wbrd_tune] {study} trial {trial.number}: objective {res['objective']:.5f} rms "
                f"{res['rms']:.5f} energy {res['energy']:.4g} failures {res['failures']} {trial.params}",
                file=sys.stderr,
            )
            return res["objective"]

        if a.trials > 0:
            st.optimize(objective, n_trials=a.trials)
        out: Dict[str, Any] = {"study": study, "storage": storage, "trials": len(st.trials)}
        best = tune.best_feasible(st)
        if best is not None:
            out.update(best_value=best.value, best_params=best.params, best_trial=best.number)
        if a.write_best:
            out["written"] = tune.write_best(st, a.controller, a.write_best, a.params_file)
    except cfg.ConfigError as exc:
        print(f"wbrd_tune: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
