"""What would a successive-halving tuning cost, and would it pick a better model?

Usage: python experiments/halving_replay.py [--scores reports/tables/tuning_variance_scores.csv]
        [--rungs e1 e5 e20] [--reduction 4] [--trials 40] [--orders 200]
        [--out reports/tables/halving_replay.csv]

The variance experiment (``tuning_variance.py``) trained every configuration at every rung's
budget and scored it on the held-out training tests (the objective) and on the validation
manoeuvres. This script replays those measured outcomes through the pruner ``tune.rungs`` uses
(Optuna's ``SuccessiveHalvingPruner``, ``min_resource=1``, ``tune.reduction``, bootstrap 0,
rung k reported at step ``reduction ** k``, trials decided in order) instead of training again:
per DOF, ``--orders`` studies of ``--trials`` trials, each trial one measured (configuration,
seed) outcome drawn with replacement in random order. Per DOF it writes the mean number of
trials reaching each rung, the budget in final trainings (epochs summed over rungs, divided by
the last rung's epochs), how often the schedule's pick is the draw's best at the last rung, and
the validation score of its pick against that of the last-rung best and of the untuned
configuration (median over the orders; lower is better).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import optuna
import pandas as pd

from auvid.tuning.objective import rung_step


def replay(outcomes: pd.DataFrame, rungs: list[str], reduction: int, trials: int,
           rng: np.random.Generator) -> dict:
    """One study: ``trials`` outcomes (rows of ``outcomes``: one column per rung, ``validation``)
    drawn in random order and decided by the pruner; what reached each rung and what it picks."""
    pick = rng.integers(0, len(outcomes), size=trials)
    rows = outcomes.iloc[pick].reset_index(drop=True)
    pruner = optuna.pruners.SuccessiveHalvingPruner(
        min_resource=1, reduction_factor=reduction, min_early_stopping_rate=0, bootstrap_count=0)
    study = optuna.create_study(pruner=pruner)
    reached = np.zeros(len(rungs), dtype=int)
    finished = []
    for t in range(trials):
        trial = study.ask()
        for k, rung in enumerate(rungs):
            reached[k] += 1
            value = float(rows.loc[t, rung])
            if k == len(rungs) - 1:
                study.tell(trial, value)
                finished.append(t)
                break
            trial.report(value, step=rung_step(k, reduction))
            if trial.should_prune():
                study.tell(trial, state=optuna.trial.TrialState.PRUNED)
                break
    last = rungs[-1]
    chosen = min(finished, key=lambda t: rows.loc[t, last])
    best_full = rows[last].idxmin()  # what the last rung alone over all trials would choose
    return {"reached": reached, "chosen_is_best": bool(rows.loc[chosen, last]
                                                       == rows.loc[best_full, last]),
            "val_chosen": float(rows.loc[chosen, "validation"]),
            "val_full": float(rows.loc[best_full, "validation"])}


def main(argv=None) -> pd.DataFrame:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scores", default="reports/tables/tuning_variance_scores.csv")
    ap.add_argument("--rungs", nargs="+", default=["e1", "e5", "e20"],
                    help="rungs of the variance experiment's scores, cheapest first")
    ap.add_argument("--reduction", type=int, default=4)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--orders", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="reports/tables/halving_replay.csv")
    args = ap.parse_args(argv)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    scores = pd.read_csv(args.scores)
    epochs = [int(r.lstrip("e")) for r in args.rungs]
    rng = np.random.default_rng(args.seed)
    out = []
    for dof, d in scores.groupby("dof", sort=False):
        wide = d.pivot_table(index=["config", "seed"], columns="rung", values="objective")
        val = d.groupby(["config", "seed"])["validation"].first()
        missing = [r for r in args.rungs if r not in wide.columns]
        if missing:
            raise SystemExit(f"{args.scores}: no rung(s) {missing} (has {sorted(wide.columns)})")
        outcomes = wide[args.rungs].join(val).dropna().reset_index()
        runs = [replay(outcomes, args.rungs, args.reduction, args.trials, rng)
                for _ in range(args.orders)]
        reached = np.mean([r["reached"] for r in runs], axis=0)
        untuned = outcomes.loc[outcomes.config == "untuned", "validation"].median()
        row = {"dof": dof, "outcomes": len(outcomes), "trials": args.trials,
               **{f"reached_{r}": float(n) for r, n in zip(args.rungs, reached, strict=True)},
               "budget": float(np.dot(reached, epochs) / epochs[-1]),
               "budget_last_rung_only": float(args.trials),
               "pick_is_best": float(np.mean([r["chosen_is_best"] for r in runs])),
               "val_pick": float(np.median([r["val_chosen"] for r in runs])),
               "val_last_rung_best": float(np.median([r["val_full"] for r in runs])),
               "val_untuned": float(untuned)}
        out.append(row)
    table = pd.DataFrame(out)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out, index=False)
    print(table.round(3).to_string(index=False))
    print(f"wrote {args.out}")
    return table


if __name__ == "__main__":
    main()
