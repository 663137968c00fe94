"""Per-DOF samples and training: the API the tuning and training stages share.

``prepare_dof_data(cfg, dof)`` builds the windows of the 11 training tests (never the validation
manoeuvres), splits off the early-stopping samples, fits the scaling on the fit samples only;
``fit_dof(cfg, dof, hparams, data)`` trains one DTCN with Lightning and returns the best weights and
their early-stopping RMSE in physical units.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvid.data.schema import NU, read_dataset
from auvid.models.features import (
    Envelope,
    SampleError,
    Scaler,
    Windows,
    check_inputs,
    every_nth,
    split_training_segments,
    split_training_tests,
    target_of,
)

HPARAMS = ("lr", "weight_decay", "neurons", "keys")


def dataset_folder(cfg) -> Path:
    """The denoised dataset; the raw one (with a warning) while no denoised folder exists."""
    denoised, raw = Path(cfg.paths.denoised), Path(cfg.paths.raw)
    if (denoised / "manifest.json").is_file():
        return denoised
    if (raw / "manifest.json").is_file():
        warnings.warn(f"{denoised} has no dataset: training on the raw data in {raw} "
                      "(run `auvid denoise` first for the paper's pipeline)", stacklevel=2)
        return raw
    raise FileNotFoundError(f"no dataset in {denoised} or {raw}: run `auvid simulate` "
                            "(or `auvid import`) and `auvid denoise` first")


def model_dofs(cfg, manifest) -> list[str]:
    """The DOFs to model: ``train.dofs`` restricted to those present in the data."""
    wanted = list(cfg.train.dofs) if cfg.train.get("dofs") else list(NU)
    return [d for d in wanted if d in manifest.dofs]


@dataclass
class DofData:
    """Samples of one DOF: scaled fit / early-stopping windows plus what is needed to undo scaling."""

    dof: str
    dofs: list[str]  # every modelled DOF (the target scaling covers all of them)
    inputs: list[str]
    window: int
    target: str
    dt: float
    x_fit: np.ndarray  # (N, W, F) float32, scaled
    y_fit: np.ndarray  # (N,) float32, scaled
    x_es: np.ndarray
    y_es: np.ndarray
    scaler: Scaler
    envelope: Envelope
    source: str
    fit_windows: Windows = field(repr=False)
    es_windows: Windows = field(repr=False)
    seg_fit: np.ndarray | None = field(default=None, repr=False)  # (N, W+H, F) scaled, rollouts
    seg_es: np.ndarray | None = field(default=None, repr=False)

    @property
    def dof_index(self) -> int:
        return self.dofs.index(self.dof)

    @property
    def y_std(self) -> float:
        return float(self.scaler.y_std[self.dof_index])


def prepare_dof_data(cfg, dof: str) -> DofData:
    folder = dataset_folder(cfg)
    manifest, tables = read_dataset(folder, split="train")
    if not tables:
        raise SampleError(f"{folder}/manifest.json lists no test with split 'train'")
    dofs = model_dofs(cfg, manifest)
    if dof not in dofs:
        raise SampleError(f"DOF {dof!r} is not modelled: train.dofs ∩ dataset dofs = {dofs}")
    inputs = list(cfg.model.inputs)
    check_inputs(inputs, dofs)
    window, target = int(cfg.model.window), str(cfg.model.target)
    if window < 1:
        raise SampleError(f"model.window={window} must be >= 1")
    fit, es = split_training_tests(tables, inputs, dofs, window,
                                   float(cfg.train.early_stopping_fraction),
                                   int(cfg.model.get("target_smoothing", 1)))
    fit = every_nth(fit, int(cfg.train.get("window_stride", 1)))
    y_fit_all, y_es_all = target_of(fit, target), target_of(es, target)
    scaler = Scaler.fit(fit.x, y_fit_all)
    i = dofs.index(dof)
    scale = lambda y: ((y[:, i] - scaler.y_mean[i]) / scaler.y_std[i]).astype(np.float32)  # noqa: E731
    envelope = Envelope.fit(np.concatenate([fit.x, es.x]), inputs, float(cfg.train.envelope_margin))
    seg_fit = seg_es = None
    ro = rollout_settings(cfg)
    if ro["epochs"] > 0:
        sf, se = split_training_segments(tables, inputs, window, ro["horizon"],
                                         float(cfg.train.early_stopping_fraction), ro["stride"])
        if len(sf) == 0 or len(se) == 0:
            raise SampleError(f"train.rollout.horizon={ro['horizon']}: the training tests are too "
                              f"short for window {window} + horizon rollout segments")
        seg_fit, seg_es = scaler.x(sf), scaler.x(se)
    return DofData(dof=dof, dofs=dofs, inputs=inputs, window=window, target=target,
                   dt=1.0 / float(manifest.sample_rate_hz), x_fit=scaler.x(fit.x),
                   y_fit=scale(y_fit_all), x_es=scaler.x(es.x), y_es=scale(y_es_all),
                   scaler=scaler, envelope=envelope, source=str(folder), fit_windows=fit,
                   es_windows=es, seg_fit=seg_fit, seg_es=seg_es)


ROLLOUT_KEYS = {"epochs": int, "horizon": int, "stride": int, "patience": int, "lr_factor": float}


def rollout_settings(cfg) -> dict:
    """``train.rollout`` (multi-step fine-tuning, conf/train/default.yaml); no section or
    epochs 0 turns it off, otherwise every key must be given (no hidden defaults)."""
    ro = cfg.train.get("rollout") or {}
    if int(ro.get("epochs", 0)) == 0:
        return {"epochs": 0}
    missing = [k for k in ROLLOUT_KEYS if k not in ro]
    if missing:
        raise SampleError(f"train.rollout is missing {missing} (needs {list(ROLLOUT_KEYS)})")
    out = {k: cast(ro[k]) for k, cast in ROLLOUT_KEYS.items()}
    if out["epochs"] < 0 or out["horizon"] < 1 or out["stride"] < 1 or out["lr_factor"] <= 0:
        raise SampleError(f"impossible train.rollout settings {out}: epochs >= 0, horizon >= 1, "
                          "stride >= 1, lr_factor > 0")
    return out


@dataclass
class FitResult:
    dof: str
    model: object  # auvid.models.dtcn.DTCN, on the CPU, in eval mode, best early-stopping weights
    val_rmse: float  # physical units, on the early-stopping split
    hparams: dict
    epochs: int
    best_epoch: int
    history: list[float]  # val_rmse per epoch
    wall_s: float
    windows_per_s: float
    rollout_rmse: float | None = None  # physical units, H-step self-fed, early-stopping segments
    rollout_epochs: int = 0
    rollout_history: list[float] = field(default_factory=list)
    rollout_kept: bool = False  # False: fine-tuning did not beat the one-step weights (kept those)


def model_config(cfg, data: DofData, hparams: dict):
    from auvid.models.dtcn import DTCNConfig

    m = cfg.model
    return DTCNConfig(n_inputs=len(data.inputs), window=data.window,
                      kernel_size=int(m.kernel_size), filters=int(m.filters),
                      conv_layers=int(m.conv_layers), blocks=int(m.blocks),
                      dropout=float(m.dropout), neurons=int(hparams["neurons"]),
                      keys=int(hparams["keys"]))


def default_hparams(cfg) -> dict:
    return {k: cfg.model[k] for k in HPARAMS}


def check_hparams(hparams: dict) -> dict:
    missing = [k for k in HPARAMS if k not in hparams]
    if missing:
        raise SampleError(f"hyperparameters {hparams} miss {missing}")
    out = {"lr": float(hparams["lr"]), "weight_decay": float(hparams["weight_decay"]),
           "neurons": int(hparams["neurons"]), "keys": int(hparams["keys"])}
    if not (out["lr"] > 0 and out["weight_decay"] >= 0 and out["neurons"] >= 1 and out["keys"] >= 1):
        raise SampleError(f"impossible hyperparameters {out}")
    return out


def progress_bar_wanted() -> bool:
    return sys.stdout.isatty() and not os.environ.get("CI")


def fit_dof(cfg, dof: str, hparams: dict, data: DofData, trial=None, max_epochs: int | None = None,
            logger=None, rollout: bool | None = None) -> FitResult:
    """Train one DOF's DTCN; with an Optuna ``trial``, report ``val_loss`` per epoch and prune.

    One-step training (the paper's), then, when ``train.rollout.epochs`` > 0, fine-tuning on the
    H-step rollout error (``RolloutDTCNModule``). ``rollout`` None: as configured, except inside a
    tuning trial (the tuned objective stays the one-step early-stopping RMSE, at a trial's cost).
    """
    import lightning.pytorch as pl
    import torch

    from auvid.models.lightning import (
        DofDataModule,
        DTCNModule,
        RolloutDTCNModule,
        TrainingDiverged,
    )
    from auvid.models.lightning import rollout as run_rollout

    if data.dof != dof:
        raise ValueError(f"fit_dof: data were prepared for {data.dof!r}, not {dof!r}")
    hp = check_hparams(hparams)
    epochs = int(max_epochs if max_epochs is not None else
                 (cfg.train.max_epochs if cfg.train.get("max_epochs") else cfg.model.epochs))
    seed = int(cfg.seed)
    pl.seed_everything(seed, workers=True, verbose=False)  # the initial weights
    module = DTCNModule(model_config(cfg, data, hp), hp["lr"], hp["weight_decay"], data.y_std)
    dm = DofDataModule(data.x_fit, data.y_fit, data.x_es, data.y_es,
                       batch_size=int(cfg.train.batch_size), seed=seed)
    history, wall, n_epochs = _train(module, dm, epochs, int(cfg.train.patience), seed, trial,
                                     logger, dof)
    model = module.model.cpu().eval()
    val_rmse = _one_step_rmse(model, data)
    if not math.isfinite(val_rmse):
        raise TrainingDiverged(f"DOF {dof}: early-stopping RMSE is {val_rmse} with {hp}")
    best_epoch = int(np.argmin(history)) if history else 0
    windows = len(data.x_fit) * max(n_epochs, 1)
    ro = rollout_settings(cfg)
    rollout_rmse, rollout_history, rollout_epochs, rollout_kept = None, [], 0, False
    if (trial is None if rollout is None else rollout) and ro["epochs"] > 0:
        if data.seg_fit is None:
            raise ValueError(f"fit_dof: data for {dof!r} were prepared without rollout segments")
        col = data.inputs.index(dof)
        x_std, x_mean = float(data.scaler.x_std[col]), float(data.scaler.x_mean[col])
        y_mean = float(data.scaler.y_mean[data.dof_index])
        increment = data.target == "increment"
        gain, offset = data.y_std / x_std, (y_mean if increment else y_mean - x_mean) / x_std
        fine = RolloutDTCNModule(module.model.cfg, hp["lr"] * ro["lr_factor"], hp["weight_decay"],
                                 data.window, col, gain, offset, increment, x_std)
        fine.model.load_state_dict(module.model.state_dict())
        target = lambda seg: np.ascontiguousarray(seg[:, data.window:, col])  # noqa: E731
        rdm = DofDataModule(data.seg_fit, target(data.seg_fit), data.seg_es, target(data.seg_es),
                            batch_size=int(cfg.train.batch_size), seed=seed)
        seg_es, y_es = torch.as_tensor(data.seg_es), target(data.seg_es)

        def multi_step_rmse(net) -> float:
            with torch.no_grad():
                pred = run_rollout(net, seg_es, data.window, col, gain, offset, increment)
            return float(np.sqrt(np.mean((pred.numpy() - y_es) ** 2)) * x_std)

        before = multi_step_rmse(model)
        rollout_history, w2, rollout_epochs = _train(fine, rdm, ro["epochs"], ro["patience"],
                                                     seed, None, logger, dof)
        wall += w2
        windows += len(data.seg_fit) * ro["horizon"] * max(rollout_epochs, 1)
        tuned_model = fine.model.cpu().eval()
        rollout_rmse = multi_step_rmse(tuned_model)
        if not math.isfinite(rollout_rmse):
            raise TrainingDiverged(f"DOF {dof}: rollout fine-tuning diverged with {hp}")
        if rollout_rmse < before:  # else keep the one-step weights (the epoch-0 of early stopping)
            model, rollout_kept = tuned_model, True
            val_rmse = _one_step_rmse(model, data)
        else:
            rollout_rmse = before
    return FitResult(dof=dof, model=model, val_rmse=val_rmse, hparams=hp, epochs=n_epochs,
                     best_epoch=best_epoch, history=history, wall_s=wall,
                     windows_per_s=windows / max(wall, 1e-9), rollout_rmse=rollout_rmse,
                     rollout_epochs=rollout_epochs, rollout_history=rollout_history,
                     rollout_kept=rollout_kept)


def _one_step_rmse(model, data: DofData) -> float:
    """One-step early-stopping RMSE in physical units."""
    import torch

    with torch.no_grad():
        pred = model(torch.as_tensor(data.x_es)).numpy()
    return float(np.sqrt(np.mean((pred - data.y_es) ** 2)) * data.y_std)


def _train(module, dm, epochs: int, patience: int, seed: int, trial, logger, dof: str):
    """Fit ``module`` with early stopping on ``val_loss``; load the best epoch's weights.
    Returns (val_rmse per epoch, wall seconds, epochs run)."""
    import lightning.pytorch as pl
    import torch
    from lightning.pytorch.callbacks import Callback, EarlyStopping, ModelCheckpoint

    logging.getLogger("lightning.pytorch").setLevel(logging.WARNING)
    logging.getLogger("lightning.fabric").setLevel(logging.WARNING)
    warnings.filterwarnings("ignore", message=".*does not have many workers.*")
    warnings.filterwarnings("ignore", message=".*GPU available.*")
    pl.seed_everything(seed, workers=True, verbose=False)
    history: list[float] = []

    class _History(Callback):
        def on_validation_epoch_end(self, trainer, pl_module):
            v = trainer.callback_metrics.get("val_rmse")
            if v is not None:
                history.append(float(v))

    pruner = None
    with tempfile.TemporaryDirectory(prefix=f"auvid-ckpt-{dof}-") as ckpt_dir:
        checkpoint = ModelCheckpoint(dirpath=ckpt_dir, monitor="val_loss", mode="min",
                                     save_top_k=1, save_weights_only=True)
        callbacks = [EarlyStopping(monitor="val_loss", mode="min", patience=patience,
                                   check_finite=False),
                     checkpoint, _History()]
        if trial is not None:
            from optuna_integration import PyTorchLightningPruningCallback

            pruner = PyTorchLightningPruningCallback(trial, monitor="val_loss")
            callbacks.append(pruner)
        trainer = pl.Trainer(max_epochs=epochs, accelerator="auto", devices=1,
                             logger=logger if logger is not None else False,
                             callbacks=callbacks, enable_progress_bar=progress_bar_wanted(),
                             enable_model_summary=False, num_sanity_val_steps=0,
                             deterministic="warn", log_every_n_steps=1)
        start = time.perf_counter()
        trainer.fit(module, datamodule=dm)
        wall = time.perf_counter() - start
        if pruner is not None:
            pruner.check_pruned()  # raises optuna.TrialPruned
        best = checkpoint.best_model_path
        if best:
            state = torch.load(best, map_location="cpu", weights_only=True)["state_dict"]
            module.load_state_dict(state)
    return history, wall, int(trainer.current_epoch)
