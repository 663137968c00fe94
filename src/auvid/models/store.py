"""Writing trained models into a ``models/`` staging folder (see ``auvid.models.ensemble``)."""

from __future__ import annotations

import json
from pathlib import Path

from auvid.models.ensemble import MANIFEST


def save_dtcn(folder: Path, result, data, method: str, data_hash: str) -> None:
    import torch

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(result.model.state_dict(), folder / "weights.pt")
    info = {"method": method, "dof": result.dof, "config": result.model.cfg.to_dict(),
            "hparams": result.hparams, "val_rmse": result.val_rmse, "epochs": result.epochs,
            "best_epoch": result.best_epoch, "history_val_rmse": result.history,
            "wall_s": result.wall_s, "inputs": data.inputs, "window": data.window,
            "target": data.target, "data_hash": data_hash,
            "rollout": {"rmse": result.rollout_rmse, "epochs": result.rollout_epochs,
                        "kept": result.rollout_kept, "history_rmse": result.rollout_history}}
    (folder / "model.json").write_text(json.dumps(info, indent=2))


def save_joblib(path: Path, obj) -> None:
    import joblib

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    joblib.dump(obj, path)


def write_manifest(folder: Path, data, methods: dict, data_hash: str) -> None:
    meta = {"inputs": data.inputs, "window": data.window, "target": data.target, "dt": data.dt,
            "dofs": data.dofs, "scaler": data.scaler.to_dict(),
            "envelope": data.envelope.to_dict(), "source": data.source, "data_hash": data_hash,
            "methods": methods}
    (Path(folder) / MANIFEST).write_text(json.dumps(meta, indent=2))
