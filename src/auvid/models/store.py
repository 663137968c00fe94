"""Writing trained models into a ``models/`` staging folder (layout: ``auvid.models.identify``)."""

from __future__ import annotations

import json
from pathlib import Path

MANIFEST = "manifest.json"
WEIGHTS = "weights.pt"
INFO = "model.json"


def save_dtcn(folder: Path, result, data, method: str, data_hash: str) -> None:
    """``weights.pt`` and ``model.json`` (settings, hyperparameters, epoch selection). No timings:
    the same training gives the same bytes, so ``dvc repro`` does not rerun the stages after
    ``train`` when a rerun reproduces its models (the wall times are in ``train_summary.csv``)."""
    write_weights(folder, result.model, dtcn_info(result, data, method, data_hash))


def dtcn_info(result, data, method: str, data_hash: str) -> dict:
    """What ``model.json`` says of a trained DTCN: its config (rebuilt by
    ``load_dtcn``), hyperparameters, epoch selection and inputs."""
    return {"method": method, "dof": result.dof, "seed": result.spec.seed,
            "config": result.model.cfg.to_dict(), "hparams": result.hparams,
            "val_rmse": result.val_rmse, "epochs": result.epochs, "best_epoch": result.best_epoch,
            "selection": result.selection, "history_val_loss": result.history,
            "inputs": data.inputs,
            "window": data.window, "target": data.target, "data_hash": data_hash,
            "simulation": {"mode": result.simulation_mode, "epochs": result.simulation_epochs,
                           "kept": result.simulation_kept,
                           "history_rmse": result.simulation_history}}


def write_weights(folder: Path, model, info: dict) -> None:
    """A torch module as ``weights.pt`` (its state dict: tensors only, so that it loads with
    ``torch.load(..., weights_only=True)``, which runs no code) and ``model.json`` (``info``)."""
    import torch

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(model.state_dict(), folder / WEIGHTS)
    (folder / INFO).write_text(json.dumps(info, indent=2))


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


def load_dtcn(folder: Path):
    """A saved DTCN (``weights.pt`` + ``model.json``) in eval mode, and its ``model.json``."""
    import torch

    from auvid.models.dtcn import DTCN, DTCNConfig

    info_path, weights = Path(folder) / INFO, Path(folder) / WEIGHTS
    for p in (info_path, weights):
        if not p.is_file():
            raise FileNotFoundError(f"{p} not found: incomplete model folder (re-run `auvid train`)")
    info = json.loads(info_path.read_text())
    model = DTCN(DTCNConfig(**info["config"]))
    model.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True))
    return model.eval(), info
