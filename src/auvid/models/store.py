"""Writing trained models into a ``models/`` staging folder (layout: ``auvid.models.identify``)."""

from __future__ import annotations

import json
from pathlib import Path

MANIFEST = "manifest.json"


def save_dtcn(folder: Path, result, data, method: str, data_hash: str) -> None:
    """``weights.pt`` and ``model.json`` (settings, hyperparameters, epoch selection). No timings:
    the same training gives the same bytes, so ``dvc repro`` does not rerun the stages after
    ``train`` when a rerun reproduces its models (the wall times are in ``train_summary.csv``)."""
    import torch

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(result.model.state_dict(), folder / "weights.pt")
    info = {"method": method, "dof": result.dof, "seed": result.spec.seed,
            "config": result.model.cfg.to_dict(), "hparams": result.hparams,
            "val_rmse": result.val_rmse, "epochs": result.epochs, "best_epoch": result.best_epoch,
            "selection": result.selection, "history_val_loss": result.history,
            "inputs": data.inputs,
            "window": data.window, "target": data.target, "data_hash": data_hash,
            "simulation": {"mode": result.simulation_mode, "epochs": result.simulation_epochs,
                           "kept": result.simulation_kept,
                           "history_rmse": result.simulation_history}}
    (folder / "model.json").write_text(json.dumps(info, indent=2))


def save_joblib(path: Path, obj) -> None:
    import joblib

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    joblib.dump(obj, path)


def write_manifest(folder: Path, data, methods: dict, data_hash: str, seeds: list[int],
                   datasets: dict) -> None:
    """``datasets``: per training dataset (plain, +mirror) its scaler and envelope; a method's
    ``data`` names the one its models were trained on."""
    meta = {"inputs": data.inputs, "window": data.window, "target": data.target, "dt": data.dt,
            "dofs": data.dofs, "seeds": [int(s) for s in seeds], "datasets": datasets,
            "scaler": data.scaler.to_dict(), "envelope": data.envelope.to_dict(),
            "source": data.source, "data_hash": data_hash, "methods": methods}
    (Path(folder) / MANIFEST).write_text(json.dumps(meta, indent=2))
