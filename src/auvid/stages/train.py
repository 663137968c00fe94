"""``auvid train``: the six per-DOF DTCNs (untuned; DBO-tuned when tuned values exist) and the
baselines -> ``cfg.paths.models`` (atomically), each DTCN logged and registered in MLflow."""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path

import numpy as np

from auvid import artifacts, tracking
from auvid.config import ConfigError

TUNED_KEYS = ("lr", "weight_decay", "neurons", "keys")


def read_tuned(path: Path, dofs: list[str]) -> dict | None:
    """Tuned hyperparameters per DOF from the tuning stage, or None when it has not run."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        tuned = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}: malformed tuned hyperparameters: {exc}") from exc
    if not isinstance(tuned, dict):
        raise ConfigError(f"{path}: expected a mapping DOF -> hyperparameters, got "
                          f"{type(tuned).__name__}")
    for d, values in tuned.items():
        lacking = [k for k in TUNED_KEYS if not isinstance(values, dict) or k not in values]
        if lacking:
            raise ConfigError(f"{path}: tuned hyperparameters of DOF {d!r} lack {lacking} "
                              "(re-run `auvid tune`, or remove the file)")
    missing = [d for d in dofs if d not in tuned]
    if missing:
        # A profile may tune only some DOFs (smoke tunes u): those keep the untuned defaults and
        # the model metadata, train_summary.csv and MLflow say which DOFs were tuned.
        warnings.warn(f"{path}: no tuned hyperparameters for DOF(s) {missing}; the DBO-DTCN uses "
                      "the untuned defaults for them (column `tuned` of train_summary.csv)",
                      stacklevel=1)
    return tuned


def training_rows(cfg, data):
    """(states, next_states, rudders) of all consecutive row pairs of the training tests."""
    from auvid.data.schema import RUDDERS, STATE, column_array, read_dataset

    _, tables = read_dataset(Path(data.source), split="train")
    s, n, r = [], [], []
    for frame in tables.values():
        st = np.stack([column_array(frame, c) for c in STATE], axis=1)
        ru = np.stack([column_array(frame, c) for c in RUDDERS], axis=1)
        s.append(st[:-1])
        n.append(st[1:])
        r.append(ru[:-1])
    return np.concatenate(s), np.concatenate(n), np.concatenate(r)


def es_rmse(predictor, data) -> dict[str, float]:
    """One-step RMSE of a predictor on the early-stopping samples, per DOF (physical units)."""
    w = data.es_windows
    pred = predictor.predict(w.x, w.state, w.rudders)
    return {d: float(np.sqrt(np.mean((pred[:, j] - w.nu_next[:, j]) ** 2)))
            for j, d in enumerate(data.dofs)}


def run(cfg, *subcommands) -> None:
    import torch

    from auvid.models import baselines, store
    from auvid.models.training import default_hparams, fit_dof, prepare_dof_data

    if subcommands:
        raise ValueError(f"auvid train takes no sub-command, got {list(subcommands)}")
    torch.set_num_threads(int(cfg.train.num_threads))
    t0 = time.perf_counter()
    first = prepare_dof_data(cfg, str(cfg.train.dofs[0]))
    dofs = first.dofs
    datas = {d: (first if d == first.dof else prepare_dof_data(cfg, d)) for d in dofs}
    data_hash = artifacts.dir_hash(Path(first.source))
    tuned = read_tuned(Path(cfg.train.tuned), dofs)
    plans = {"dtcn": {d: default_hparams(cfg) for d in dofs}}
    if tuned is None:
        warnings.warn(f"{cfg.train.tuned} does not exist: no DBO-DTCN is trained (Table 6 will "
                      "say so); run `auvid tune` for the tuned models", stacklevel=1)
    else:
        plans["dbo-dtcn"] = {d: {k: tuned[d][k] for k in TUNED_KEYS}
                             if d in tuned else default_hparams(cfg) for d in dofs}
    summary, methods_meta = [], {}
    models_dir = Path(cfg.paths.models)
    with tracking.stage_run(cfg, "train", tags={"data_hash": data_hash}) as _run, \
            artifacts.atomic_dir(models_dir) as staging:
        import mlflow

        tracking.log_config(cfg, ["model", "train"])
        mlflow.log_params({"data_hash": data_hash, "data_source": first.source,
                           "tuned_available": tuned is not None})
        results: dict[str, dict] = {}
        for method, per_dof in plans.items():
            results[method], rows = {}, []
            for d in dofs:
                res = fit_dof(cfg, d, per_dof[d], datas[d])
                results[method][d] = res
                store.save_dtcn(staging / method / d, res, datas[d], method, data_hash)
                rows.append({"method": method, "dof": d,
                             "tuned": method == "dbo-dtcn" and d in (tuned or {}),
                             "es_rmse_target": res.val_rmse,
                             "epochs": res.epochs, "wall_s": res.wall_s,
                             "rollout_rmse": res.rollout_rmse,
                             "rollout_epochs": res.rollout_epochs,
                             "rollout_kept": res.rollout_kept, **res.hparams})
                multi = "" if res.rollout_rmse is None else (
                    f"; {res.rollout_epochs} rollout epochs, multi-step RMSE "
                    f"{res.rollout_rmse:.5g}{'' if res.rollout_kept else ' (not better: one-step weights kept)'}")
                print(f"[train] {method:9s} {d}: early-stopping RMSE {res.val_rmse:.5g} "
                      f"({res.epochs} epochs{multi}, {res.wall_s:.1f} s)")
            # the same one-step RMSE of the next state as the baselines' rows (the training
            # target may be a smoothed increment, whose RMSE is `es_rmse_target`)
            plain = es_rmse(baselines.DTCNPredictor(method, [results[method][d].model for d in dofs],
                                                    dofs, first.scaler, first.target), first)
            summary.extend(row | {"es_rmse": plain[row["dof"]]} for row in rows)
            methods_meta[method] = {"kind": "dtcn",
                                    "hparams": {d: per_dof[d] for d in dofs},
                                    "tuned_dofs": [d for d in dofs if method == "dbo-dtcn"
                                                   and d in (tuned or {})],
                                    "source": "conf/model/dtcn.yaml" if method == "dtcn"
                                    else str(cfg.train.tuned)}
        # baselines on the same samples
        fitw = first.fit_windows
        bl = list(cfg.train.baselines)
        history = int(min(cfg.train.svr.history, first.window))
        for kind in ("arx", "svr", "rf"):
            if kind not in bl:
                continue
            start = time.perf_counter()
            settings = dict(cfg.train[kind])
            reg = baselines.fit_window_regressor(kind, fitw, dofs, first.scaler, first.target,
                                                 settings, history, int(cfg.seed))
            for d in dofs:
                store.save_joblib(staging / kind / f"{d}.joblib", reg.regressors[d])
            methods_meta[kind] = {"kind": "window", "history": history, "settings": settings}
            _baseline_summary(summary, kind, reg, datas[dofs[0]], time.perf_counter() - start)
        if "mechanistic" in bl:
            mech = _fit_mechanistic(cfg, first, staging)
            if mech is not None:
                methods_meta["mechanistic"] = {"kind": "mechanistic"}
                _baseline_summary(summary, "mechanistic", mech, first, 0.0)
        if "persistence" in bl:
            methods_meta["persistence"] = {"kind": "persistence"}
            _baseline_summary(summary, "persistence", baselines.Persistence(dofs), first, 0.0)
        store.write_manifest(staging, first, methods_meta, data_hash)
        _log_models(cfg, results, datas, data_hash)
        import pandas as pd

        table = pd.DataFrame(summary)
        tables_dir = Path(cfg.paths.tables)
        artifacts.write_csv(tables_dir / "train_summary.csv", table)
        tracking.log_table(table, "train_summary.csv")
        metrics = {f"{r['method']}.{r['dof']}.es_rmse": r["es_rmse"] for r in summary}
        metrics["wall_s"] = time.perf_counter() - t0
        metrics["dbo_dtcn_trained"] = int(tuned is not None)
        artifacts.write_json(Path(cfg.paths.metrics) / "train.json", metrics)
        mlflow.log_metrics({k.replace("-", "_"): float(v) for k, v in metrics.items()})
    print(f"[train] models -> {models_dir}/ ({', '.join(methods_meta)}); summary -> "
          f"{tables_dir / 'train_summary.csv'}; {time.perf_counter() - t0:.1f} s")


def _baseline_summary(summary, method, predictor, data, wall) -> None:
    for d, v in es_rmse(predictor, data).items():
        summary.append({"method": method, "dof": d, "es_rmse": v, "epochs": None, "wall_s": wall})
    print(f"[train] {method:9s} fitted ({wall:.1f} s)")


def _fit_mechanistic(cfg, data, staging):
    from auvid.models.baselines import fit_mechanistic, save_mechanistic

    try:
        from auvid.vehicle.params import VehicleParams

        params = VehicleParams.from_config(cfg.vehicle)
    except (ImportError, ValueError, KeyError, TypeError) as exc:
        warnings.warn(f"mechanistic baseline skipped: vehicle parameters unavailable ({exc})",
                      stacklevel=1)
        return None
    s, n, r = training_rows(cfg, data)
    mech = fit_mechanistic(s, n, r, params, data.dt, data.dofs,
                           alpha=float(cfg.train.mechanistic.alpha))
    (staging / "mechanistic").mkdir(parents=True, exist_ok=True)
    save_mechanistic(mech, staging / "mechanistic" / "coefficients.json")
    return mech


def _log_models(cfg, results, datas, data_hash) -> None:
    """Every DTCN as an MLflow model (signature + input example) in a nested run; the six DOFs
    registered (one registered model per DOF), alias on the better of DTCN / DBO-DTCN."""
    import mlflow
    from mlflow import MlflowClient

    reg = cfg.train.registry
    versions: dict[str, list] = {}
    for method, per_dof in results.items():
        for d, res in per_dof.items():
            with tracking.stage_run(cfg, "train", run_name=f"{method}-{d}", nested=True,
                                    tags={"method": method, "dof": d, "data_hash": data_hash}):
                mlflow.log_params({**res.hparams, "method": method, "dof": d,
                                   "data_hash": data_hash, "epochs_run": res.epochs})
                mlflow.log_metrics({"es_rmse_target": res.val_rmse, "train_wall_s": res.wall_s,
                                    "windows_per_s": res.windows_per_s})
                for i, v in enumerate(res.history):
                    mlflow.log_metric("val_rmse", v, step=i)
                if res.rollout_rmse is not None:
                    mlflow.log_metrics({"rollout_rmse": res.rollout_rmse,
                                        "rollout_kept": int(res.rollout_kept)})
                    for i, v in enumerate(res.rollout_history):
                        mlflow.log_metric("rollout_val_rmse", v, step=i)
                name = f"{cfg.study_name}-dtcn-{d}" if reg.register else None
                info = tracking.log_torch_model(res.model, name=f"{method}-{d}",
                                                input_example=datas[d].x_es[:2],
                                                registered_model_name=name)
                if name is not None and getattr(info, "registered_model_version", None):
                    versions.setdefault(d, []).append(
                        (res.val_rmse, name, info.registered_model_version, method))
    client = MlflowClient()
    for cands in versions.values():
        _rmse, name, version, method = min(cands)
        client.set_registered_model_alias(name, str(reg.alias), str(version))
        for _, n2, v2, m2 in cands:
            client.set_model_version_tag(n2, str(v2), "method", m2)
        print(f"[train] registry: {name} v{version} ({method}) is @{reg.alias}")
