"""``auvid evaluate``: one-step and free-running accuracy of every trained method on the three
validation manoeuvres (Table 6), zigzag overshoots (Table 7), figures like Figures 12-19."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from auvid import artifacts, tracking

REFERENCES = ("denoised", "truth")
CEILING = "truth-ceiling"


def run(cfg, *subcommands) -> None:
    import pandas as pd

    from auvid.data.schema import read_dataset
    from auvid.evaluation import accuracy
    from auvid.models.ensemble import DTCN_METHODS, load_predictor, read_manifest

    if subcommands:
        raise ValueError(f"auvid evaluate takes no sub-command, got {list(subcommands)}")
    t0 = time.perf_counter()
    ev = cfg.evaluate
    models_dir = Path(cfg.paths.models)
    meta = read_manifest(models_dir)
    references = list(ev.references)
    bad = [r for r in references if r not in REFERENCES]
    if bad or not references:
        raise ValueError(f"evaluate.references={references}: each must be one of {REFERENCES}")
    # The models see the kind of data they were trained on (the denoised set); their predictions
    # are scored against that and, where it exists (simulated data), against the clean truth.
    data_dir = Path(meta["source"])
    manifest, tables = read_dataset(data_dir, split="validation")
    if not tables:
        raise ValueError(f"{data_dir}/manifest.json lists no validation test")
    truth = None
    if (Path(cfg.paths.truth) / "manifest.json").is_file():
        truth = read_dataset(Path(cfg.paths.truth), split="validation")[1]
        if set(truth) != set(tables):
            truth = None  # the truth of another dataset (e.g. imported logs have none)
    ref_tables = {"denoised": tables, "truth": truth}
    skipped = [r for r in references if ref_tables[r] is None]
    references = [r for r in references if ref_tables[r] is not None]
    if not references:
        raise ValueError(f"evaluate.references={list(ev.references)}: no truth dataset in "
                         f"{cfg.paths.truth} for the validation tests of {data_dir}")
    reference = references[0]  # figures, Table 7 and the headline metrics use the first
    wanted = list(ev.methods)
    missing = [m for m in wanted if m not in meta["methods"]]
    if any(m in DTCN_METHODS for m in wanted):
        import torch

        # one-row-batch inference: a second thread only thrashes on the shared cores
        torch.set_num_threads(int(ev.num_threads))
    predictors = {m: load_predictor(models_dir, m)[0] for m in wanted if m in meta["methods"]}
    modes = list(ev.modes)
    preds = accuracy.predict_all(predictors, meta, tables, modes)
    scored = dict(preds)
    if truth is not None:
        # The simulator's clean states as if they were a model's free run: the best any model can
        # score against the noisy reference (its ceiling); against the truth it would be perfect.
        from auvid.evaluation.freerun import test_arrays

        scored[CEILING] = {n: accuracy.Prediction(CEILING, n, free=test_arrays(truth[n])[0])
                           for n in tables}
    acc = pd.concat([accuracy.accuracy_table(scored, ref_tables[r], meta["dofs"], meta["window"], r)
                     for r in references], ignore_index=True)
    acc = acc[~((acc.method == CEILING) & (acc.reference == "truth"))].reset_index(drop=True)
    summary = accuracy.summary_table(acc)
    notes = []
    for m in missing:
        why = ("not trained: no tuned hyperparameters (data/tuned/hyperparameters.json); "
               "run `auvid tune` then `auvid train`") if m == "dbo-dtcn" else "not trained"
        notes.append({"method": m, "mode": "-", "dof": "-", "rmse": np.nan, "r2": np.nan,
                      "smape": np.nan, "note": why})
    summary["note"] = ""
    if notes:
        summary = pd.concat([summary, pd.DataFrame(notes)], ignore_index=True)
    primary = acc[acc.reference == reference]
    improvement = accuracy.improvement_table(primary, [tuple(p) for p in ev.improvement_pairs])
    osa = accuracy.overshoot_table(preds, tables, manifest, reference, truth)
    tdir, fdir = Path(cfg.paths.tables), artifacts.figure_dir(cfg, "identification")
    outputs = {
        "table6_accuracy.csv": acc, "table6_summary.csv": summary,
        "table6_improvement.csv": improvement, "table7_overshoot.csv": osa,
    }
    kinds = {t.name: t.kind for t in manifest.tests}
    metrics = must_show(primary, osa, meta["dofs"], missing, kinds)
    metrics["reference"] = reference
    for r in references[1:]:
        metrics[f"against_{r}"] = must_show(acc[acc.reference == r], osa, meta["dofs"], missing,
                                            kinds)
    metrics["wall_s"] = time.perf_counter() - t0
    figures = []
    if ev.figures:
        from auvid.evaluation import figures as fg

        for n in tables:
            figures.append(fg.state_panels(tables[n], preds, n, fdir))
        figures.append(fg.trajectories(tables, preds, fdir))
        for mode in modes:
            shown = summary[(summary["mode"] != "-") & (summary["reference"] == reference)]
            figures.append(fg.r2_radar(shown, mode, meta["dofs"], fdir))
            figures.append(fg.smape_bars(shown, mode, meta["dofs"], fdir))
        if "one-step" in modes:
            figures.append(fg.error_violins(tables, preds, "u", meta["dofs"], fdir))
        if "free-running" in modes:
            figures.append(fg.roll_rate_errors(tables, preds, fdir))
    with tracking.stage_run(cfg, "evaluate", tags={"data_hash": meta["data_hash"],
                                                    "reference": ",".join(references)}):
        import mlflow

        tracking.log_config(cfg, ["evaluate"])
        for name, frame in outputs.items():
            artifacts.write_csv(tdir / name, frame)
            tracking.log_table(frame, name)
        artifacts.write_json(Path(cfg.paths.metrics) / "evaluate.json", metrics)
        mlflow.log_metrics({k.replace("-", "_"): float(v) for k, v in _flat(metrics).items()
                            if isinstance(v, int | float) and np.isfinite(v)})
        tracking.log_files(figures, artifact_path="figures")
    print(f"[evaluate] tables -> {tdir}/ ({', '.join(outputs)}); metrics -> "
          f"{Path(cfg.paths.metrics) / 'evaluate.json'}; {len(figures)} figures -> {fdir}/; "
          f"{time.perf_counter() - t0:.1f} s")
    if skipped:
        print(f"[evaluate] references {skipped} skipped: no truth dataset for these tests")
    if missing:
        print(f"[evaluate] not in the tables (not trained): {missing}")


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= _flat(v, f"{prefix}{k}.")
        elif isinstance(v, bool):
            out[f"{prefix}{k}"] = int(v)
        else:
            out[f"{prefix}{k}"] = v
    return out


def must_show(acc, osa, dofs, missing, kinds: dict) -> dict:
    """The issue's acceptance figures, computed from the tables (DTCN = the tuned one if present)."""
    methods = set(acc.method)
    main = "dbo-dtcn" if "dbo-dtcn" in methods else "dtcn"
    out: dict = {"main_method": main, "not_trained": list(missing)}
    if main not in methods:
        return out
    one = acc[acc["mode"] == "one-step"]
    if "persistence" in methods and not one.empty:
        beats = {}
        for d in dofs:
            a = one[(one.method == main) & (one.dof == d) & one.moves]
            b = one[(one.method == "persistence") & (one.dof == d) & one.moves]
            if not a.empty:
                beats[d] = {"rmse": float(a.rmse.mean()), "persistence_rmse": float(b.rmse.mean()),
                            "beats": bool(a.rmse.mean() < b.rmse.mean())}
        out["one_step_vs_persistence"] = beats
    free = acc[(acc["mode"] == "free-running") & (acc.method == main)]
    want = {"hzz": ("u", "v", "r"), "turning": ("u", "v", "r"), "vzz": ("w", "q")}
    r2s = {}
    for _, row in free.iterrows():
        kind = kinds.get(row["test"], "custom")
        if kind in want and row["dof"] in want[kind]:
            r2s[f"{row['test']}.{row['dof']}"] = float(row["r2"])
    out["free_running_r2"] = r2s
    out["free_running_r2_min"] = float(np.nanmin(list(r2s.values()))) if r2s else float("nan")
    osa_main = osa[osa.method == main]
    out["first_osa_error_pct"] = {r["test"]: float(r["first_osa_error_pct"])
                                  for _, r in osa_main.iterrows()}
    for m in sorted(methods):
        sub = acc[(acc.method == m) & acc.moves]
        for mode in sub["mode"].unique():
            s = sub[sub["mode"] == mode]
            out.setdefault("mean", {}).setdefault(m, {})[mode] = {
                "rmse": float(s.rmse.mean()), "r2": float(s.r2.mean()),
                "smape": float(s.smape.mean())}
    return out

