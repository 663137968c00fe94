"""Evaluate every trained (method, seed) on the validation manoeuvres: Tables 6 and 7.

``evaluate(models_dir, truth_dir, settings)`` loads the models of ``models_dir`` (no MLflow),
predicts each validation test one step ahead and free-running, and scores them against the
denoised data they were trained on and, where the simulator's clean truth exists, against it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from auvid.evaluation import accuracy
from auvid.evaluation.settings import EvaluateSettings

CEILING = "truth-ceiling"


@dataclass
class Evaluation:
    tables: dict[str, pd.DataFrame]
    metrics: dict
    predictions: dict  # {(method, seed): {test: Prediction}}
    validation: dict  # test -> frame (the reference the figures use)
    references: list[str]
    skipped_references: list[str]
    missing_methods: list[str]
    dofs: list[str]
    champions: dict[str, tuple[str, int]] = field(default_factory=dict)


def validation_truth(truth_dir: Path, tables: dict) -> dict | None:
    """The simulator's clean validation tests in ``truth_dir`` where they are those of
    ``tables`` (test -> frame); None where there is no truth, or it is another dataset's (imported
    logs have none)."""
    from auvid.data.schema import read_dataset

    if not (Path(truth_dir) / "manifest.json").is_file():
        return None
    truth = read_dataset(Path(truth_dir), split="validation")[1]
    return truth if set(truth) == set(tables) else None


def evaluate(models_dir: Path, truth_dir: Path, s: EvaluateSettings) -> Evaluation:
    from auvid.data.schema import read_dataset
    from auvid.models.ensemble import (
        DTCN_METHODS,
        load_predictor,
        method_seeds,
        read_manifest,
        scaling_of,
    )

    meta = read_manifest(Path(models_dir))
    data_dir = Path(meta["source"])
    manifest, tables = read_dataset(data_dir, split="validation")
    if not tables:
        raise ValueError(f"{data_dir}/manifest.json lists no validation test")
    truth = validation_truth(Path(truth_dir), tables)
    ref_tables = {"denoised": tables, "truth": truth}
    skipped = [r for r in s.references if ref_tables[r] is None]
    references = [r for r in s.references if ref_tables[r] is not None]
    if not references:
        raise ValueError(f"evaluate.references={list(s.references)}: no truth dataset in "
                         f"{truth_dir} for the validation tests of {data_dir}")
    reference = references[0]  # figures, Table 7 and the headline metrics use the first
    missing = [m for m in s.methods if m not in meta["methods"]]
    if any(m.removesuffix("+mirror") in DTCN_METHODS for m in s.methods):
        import torch

        torch.set_num_threads(s.num_threads)  # small batches: a second thread only thrashes
    predictors = {}
    for m in s.methods:
        if m in missing:
            continue
        for seed in method_seeds(meta, m):
            predictors[(m, seed)] = (load_predictor(Path(models_dir), m, seed)[0],
                                     scaling_of(meta, m)[1])
    preds = accuracy.predict_all(predictors, meta, tables, list(s.modes), s.saturate_rudders)
    scored = dict(preds)
    if truth is not None:
        # The simulator's clean states as if they were a model's free run: the best any model can
        # score against the noisy reference (its ceiling); against the truth it would be perfect.
        from auvid.evaluation.freerun import test_arrays

        scored[(CEILING, None)] = {n: accuracy.Prediction(CEILING, n, free=test_arrays(truth[n])[0])
                                   for n in tables}
    dofs = meta["dofs"]
    acc = pd.concat([accuracy.accuracy_table(scored, ref_tables[r], dofs, meta["window"], r)
                     for r in references], ignore_index=True)
    acc = acc[~((acc.method == CEILING) & (acc.reference == "truth"))].reset_index(drop=True)
    summary = accuracy.summary_table(acc)
    if missing:
        notes = pd.DataFrame([{"method": m, "mode": "-", "dof": "-",
                               "note": _why_missing(m)} for m in missing])
        summary = pd.concat([summary.assign(note=""), notes], ignore_index=True)
    primary = acc[acc.reference == reference]
    improvement = accuracy.improvement_table(primary, [tuple(p) for p in s.improvement_pairs])
    osa = accuracy.overshoot_table(preds, tables, manifest, reference, truth)
    turning = accuracy.turning_table(preds, tables, manifest, reference)
    kinds = {t.name: t.kind for t in manifest.tests}
    metrics = must_show(primary, osa, dofs, missing, kinds)
    metrics["reference"] = reference
    for r in references[1:]:
        metrics[f"against_{r}"] = must_show(acc[acc.reference == r], osa, dofs, missing, kinds)
    score = accuracy.free_running_score(acc, reference)
    champions = choose_champions(score, DTCN_METHODS)
    tables_out = {"table6_accuracy.csv": acc, "table6_summary.csv": summary,
                  "table6_improvement.csv": improvement, "table7_overshoot.csv": osa,
                  "turning_circle.csv": turning,
                  "free_running_score.csv": score}
    return Evaluation(tables_out, metrics, preds, tables, references, skipped, missing, dofs,
                      champions)


def _why_missing(method: str) -> str:
    if method.startswith("dbo-dtcn"):
        return ("not trained: no tuned hyperparameters (paths.tuned/hyperparameters.json); run "
                "`auvid tune` then `auvid train`")
    if method.endswith("+mirror"):
        return "not trained: not in train.mirror"
    return "not trained (not in train.baselines)"


def choose_champions(score: pd.DataFrame, dtcn_methods) -> dict[str, tuple[str, int]]:
    """Per DOF, the DTCN (method, seed) with the best free-running score."""
    out = {}
    s = score[score["method"].str.removesuffix("+mirror").isin(list(dtcn_methods))]
    for dof, g in s.groupby("dof"):
        g = g.sort_values(["score", "method", "seed"])
        if len(g) and np.isfinite(g["score"].iloc[0]):
            out[str(dof)] = (str(g["method"].iloc[0]), int(g["seed"].iloc[0]))
    return out


def must_show(acc, osa, dofs, missing, kinds: dict) -> dict:
    """The identification acceptance figures (issue 13), medians over seeds: free-running R2 of
    the main method (DBO-DTCN if trained) per manoeuvre and DOF, first-overshoot errors, and the
    mean scores of every method."""
    methods = set(acc.method)
    main = "dbo-dtcn" if "dbo-dtcn" in methods else "dtcn"
    out: dict = {"main_method": main, "not_trained": list(missing)}
    if main not in methods:
        return out
    one = acc[(acc["mode"] == "one-step") & acc.moves]
    if "persistence" in methods and not one.empty:
        beats = {}
        for d in dofs:
            a = one[(one.method == main) & (one.dof == d)]
            b = one[(one.method == "persistence") & (one.dof == d)]
            if not a.empty:
                ra = float(a.groupby("seed").rmse.mean().median())
                beats[d] = {"rmse": ra, "persistence_rmse": float(b.rmse.mean()),
                            "beats": bool(ra < b.rmse.mean())}
        out["one_step_vs_persistence"] = beats
    free = acc[(acc["mode"] == "free-running") & (acc.method == main)]
    want = {"hzz": ("u", "v", "r"), "turning": ("u", "v", "r"), "vzz": ("w", "q")}
    r2s, stopped = {}, {}
    for (test, dof), g in free.groupby(["test", "dof"]):
        kind = kinds.get(test, "custom")
        if kind in want and dof in want[kind]:
            r2s[f"{test}.{dof}"] = float(np.median(np.where(g["complete"], g["r2"], -np.inf)))
            stopped[f"{test}.{dof}"] = int((~g["complete"]).sum())
    out["free_running_r2"] = r2s
    out["free_running_r2_min"] = float(min(r2s.values())) if r2s else float("nan")
    out["free_running_stopped_runs"] = stopped
    osa_main = osa[osa.method == main]
    out["first_osa_error_pct"] = {t: float(g["first_osa_error_pct"].median())
                                  for t, g in osa_main.groupby("test")}
    for m in sorted(methods):
        sub = acc[(acc.method == m) & acc.moves & acc["complete"]]
        for mode in sub["mode"].unique():
            g = sub[sub["mode"] == mode].groupby("seed", dropna=False)
            out.setdefault("median_over_seeds", {}).setdefault(m, {})[mode] = {
                k: float(g[k].mean().median()) for k in ("rmse", "r2", "smape")}
    return out
