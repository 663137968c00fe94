"""``auvid train``: every method on every seed (``auvid.models.identify``) -> ``paths.models``
(atomically), each DTCN logged to MLflow and registered as a version of its DOF's model (the
``champion`` alias is set by ``auvid evaluate``, from the free-running scores)."""

from __future__ import annotations

import time
import warnings
from pathlib import Path

from auvid.config import ConfigError, PathSettings


def run(cfg, *subcommands) -> None:
    import pandas as pd
    import torch

    from auvid import artifacts, progress, tracking
    from auvid.data.schema import read_manifest
    from auvid.models.identify import identify, read_tuned
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.models.training import dataset_folder
    from auvid.settings import from_section

    if subcommands:
        raise ConfigError(f"auvid train takes no sub-command, got {list(subcommands)}")
    t0 = time.perf_counter()
    model = from_section(ModelSettings, cfg.model, "model")
    train = from_section(TrainSettings, cfg.train, "train")
    paths = from_section(PathSettings, cfg.paths, "paths")
    torch.set_num_threads(train.num_threads)
    folder = dataset_folder(Path(paths.denoised), Path(paths.raw))
    data_hash = artifacts.dir_hash(folder)
    tuned_file = Path(paths.tuned) / "hyperparameters.json"
    present = read_manifest(folder).dofs  # a ship's logs have no w, p or q to be tuned for
    tuned = read_tuned(tuned_file, train.seeds, [d for d in train.dofs if d in present])
    if tuned is None:
        warnings.warn(f"{tuned_file} does not exist: no DBO-DTCN is trained (Table 6 will say "
                      "so); run `auvid tune` for the tuned models", stacklevel=1)
    models_dir = Path(paths.models)
    with tracking.stage_run(cfg, "train", tags={"data_hash": data_hash}), \
            artifacts.atomic_dir(models_dir) as staging:
        tracking.log_config(cfg, ["model", "train"])
        tracking.log_params({"data_hash": data_hash, "data_source": str(folder),
                             "tuned_available": tuned is not None})
        with TrainProgress() as monitor:
            out = identify(folder, model, train, tuned, staging, data_hash, _physics(cfg),
                           monitor)
        table = pd.DataFrame(out.rows)
        artifacts.write_csv(Path(paths.tables) / "train_summary.csv", table)
        tracking.log_table(table, "train_summary.csv")
        tracking.log_dtcn_versions(cfg, out.results, out.data, data_hash, train.registry)
        metrics = {f"{r['method']}.s{r['seed']}.{r['dof']}.es_rmse": r["es_rmse"]
                   for r in out.rows if r.get("seed") is not None}
        metrics |= {"wall_s": time.perf_counter() - t0, "dbo_dtcn_trained": int(tuned is not None)}
        artifacts.write_json(Path(paths.metrics) / "train.json", metrics)
        tracking.log_metrics(metrics)
    for (method, seed), res in out.results.items():
        if isinstance(res, list):
            progress.say(f"[train] {method:16s} seed {seed}: " + ", ".join(
                f"{r.dof} {r.val_rmse:.3g}" for r in res) + f" (early-stopping RMSE of the target; "
                f"{res[0].epochs} epochs, {res[0].windows_per_s:.0f} model-windows/s)")
    n_dtcn = sum(len(r) for r in out.results.values() if isinstance(r, list))
    progress.summary("train", f"{n_dtcn} DTCNs and {len(out.methods)} methods "
                     f"({', '.join(out.methods)}) -> {models_dir}/; summary -> "
                     f"{Path(paths.tables) / 'train_summary.csv'}", t0)


class TrainProgress:
    """The train stage's ``identify`` monitor: a progress bar over the DTCN ensembles (a
    fraction per epoch), then one over the baselines, and each epoch's per-model losses logged
    to the stage's MLflow run as they happen (``val_loss.<method>.s<seed>.<dof>`` and
    ``train_loss...`` at step = epoch), so the MLflow UI shows the curves grow."""

    def __init__(self):
        self.bar = self.base_bar = None
        self.done, self.epochs, self.baselines = 0, 1, 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for bar in (self.bar, self.base_bar):
            if bar is not None:
                bar.close()

    def start(self, fits: int, epochs_per_fit: int, baselines: int) -> None:
        from auvid import progress

        self.epochs, self.baselines = max(int(epochs_per_fit), 1), int(baselines)
        self.bar = progress.Progress("train", "DTCN ensembles", fits, unit="ensemble")

    def fit_started(self, method: str, seed: int, dofs: list[str]):
        from auvid import tracking

        def on_epoch(ev) -> None:
            frac = min(ev.epoch + 1, self.epochs) / self.epochs
            self.bar.set(self.done + frac, note=f"{method} s{seed} epoch {ev.epoch + 1}/"
                                                f"{self.epochs} ({ev.phase.replace('_', '-')})")
            losses = {"val_loss": {method: {f"s{seed}": dict(zip(dofs, ev.val_loss, strict=True))}}}
            if ev.train_loss is not None:
                losses["train_loss"] = {method: {f"s{seed}": dict(zip(dofs, ev.train_loss,
                                                                      strict=True))}}
            tracking.log_metrics(losses, step=ev.epoch)

        return on_epoch

    def fit_done(self, method: str, seed: int, results: list) -> None:
        from auvid import progress

        self.done += 1
        self.bar.set(self.done)
        progress.say(f"[train] {method} seed {seed}: {len(results)} DTCNs, "
                     f"{results[0].epochs if results else 0} epochs", "verbose")

    def baseline_done(self, kind: str, seed: int | None) -> None:
        from auvid import progress

        if self.base_bar is None:
            if self.bar is not None:
                self.bar.close()
            self.base_bar = progress.Progress("train", "baselines", self.baselines, unit="fit")
        self.base_bar.update(1, note=kind if seed is None else f"{kind} s{seed}")


def _physics(cfg):
    """What the mechanistic baseline is fitted with, by the vessel's family (``conf/vehicle/``):
    the ``Vessel`` (``maneuvering``) or its Fossen parameters (``fossen6dof``); None, with a
    warning, where they are unavailable."""
    from auvid.settings import SettingsError, from_section
    from auvid.vehicle.vessel import Vessel

    try:
        vessel = from_section(Vessel, cfg.vehicle, "vehicle")
        if vessel.family == "maneuvering":
            return vessel
        from auvid.vehicle.params import VehicleParams

        return VehicleParams.from_vessel(vessel)
    except (ImportError, SettingsError, ValueError, KeyError, TypeError) as exc:
        warnings.warn(f"mechanistic baseline skipped: vehicle parameters unavailable ({exc})",
                      stacklevel=1)
        return None
