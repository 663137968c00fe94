"""Identify the vehicle: every method's models on every seed, written to a ``models/`` folder.

``identify(folder, model, train, tuned, staging)`` trains, per seed of ``train.seeds``, the
untuned DTCN (``dtcn``, conf/model's hyperparameters) and, when tuned values exist, the DBO-DTCN
(``dbo-dtcn``, the tuning of that seed), each ensemble as one stacked network of its DOFs' DTCNs
(a stack pads every GRU to its largest hidden size, and its dropout masks are drawn for the whole
stack: an ensemble's training does not depend on what else is trained); the methods of
``train.mirror`` again on the training tests plus their port/starboard mirror images
(``dtcn+mirror``, ``dbo-dtcn+mirror``); then the baselines of ``train.baselines`` and the field's
methods of ``train.peers`` (the grey-box ``hybrid``, ``sindy``, ``subnet``). It returns the
summary rows (one per method, seed and DOF) and the fitted results; the stage logs them.

Layout of ``models/`` (read by ``auvid.models.ensemble`` without MLflow)::

    manifest.json                          inputs, window, target, dt, dofs, seeds, methods, data
    <dtcn method>/s<seed>/<dof>/weights.pt + model.json
    <arx|svr|rf>/s<seed>/<dof>.joblib
    mechanistic/coefficients.json          (least squares: the same for every seed)
    hybrid/backbone.json + hybrid/s<seed>/<dof>/weights.pt + model.json   (the grey box)
    sindy/s<seed>/model.json, subnet/s<seed>/model.pt                      (the peers)
"""

from __future__ import annotations

import dataclasses
import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvid.models.settings import HPARAMS, ModelSettings, TrainSettings, check_hparams
from auvid.models.training import (
    EpochCallback,
    FitSettings,
    ModelSpec,
    TrainingData,
    fit,
    max_epochs,
    prepare,
)

MANIFEST = "manifest.json"
MIRROR = "+mirror"


@dataclass
class Identified:
    """What ``identify`` trained: summary rows, DTCN fit results per (method, seed), methods."""

    rows: list[dict] = field(default_factory=list)
    results: dict[tuple[str, int], list] = field(default_factory=dict)
    methods: dict[str, dict] = field(default_factory=dict)
    data: dict[str, TrainingData] = field(default_factory=dict)
    wall_s: float = 0.0


def read_tuned(path: Path, seeds, dofs: list[str]) -> dict[int, dict[str, dict]] | None:
    """Tuned hyperparameters ``{seed: {dof: hparams}}`` from ``auvid tune``, or None without a
    tuning run. A seed or DOF the file lacks keeps the untuned values (and is reported)."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: malformed tuned hyperparameters: {exc}") from exc
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping seed -> DOF -> hyperparameters")
    out: dict[int, dict[str, dict]] = {}
    for seed, per_dof in raw.items():
        if not isinstance(per_dof, dict):
            raise ValueError(f"{path}: seed {seed!r} maps to {per_dof!r}, not DOF -> hyperparameters")
        out[int(seed)] = {d: check_hparams(v if isinstance(v, dict) else {}, f"{path} seed {seed} DOF {d}")
                          for d, v in per_dof.items()}
    missing = [f"seed {s} DOF {d}" for s in seeds for d in dofs if d not in out.get(int(s), {})]
    if missing:
        warnings.warn(f"{path}: no tuned hyperparameters for {', '.join(missing)}; the DBO-DTCN "
                      "uses the untuned values there (column `tuned` of train_summary.csv)",
                      stacklevel=2)
    return out


class Monitor:
    """What ``identify`` tells as it goes (this base ignores it; the train stage shows progress
    and logs live to MLflow): the planned work, then each DTCN ensemble and baseline fit."""

    def start(self, fits: int, epochs_per_fit: int, baselines: int) -> None:
        """``fits`` DTCN ensembles of up to ``epochs_per_fit`` epochs, then ``baselines`` fits."""

    def fit_started(self, method: str, seed: int, dofs: list[str]) -> EpochCallback | None:
        """A DTCN ensemble starts; the callback returned (if any) is told each of its epochs."""
        return None

    def fit_done(self, method: str, seed: int, results: list) -> None:
        """A DTCN ensemble is trained (its ``FitResult`` per DOF)."""

    def baseline_done(self, kind: str, seed: int | None) -> None:
        """A baseline is fitted (``seed`` None for those fitted once)."""


def identify(folder: Path, model: ModelSettings, train: TrainSettings, tuned, staging: Path,
             data_hash: str, physics=None, monitor: Monitor | None = None) -> Identified:
    """Train every method on every seed into ``staging`` (see the module docstring).

    ``tuned``: ``read_tuned``'s values or None (no DBO-DTCN); ``physics``: what the mechanistic
    baseline is fitted with, by the vessel's family: a ``VehicleParams`` (``fossen6dof``: the
    least-squares Fossen model) or a ``Vessel`` of family ``maneuvering`` (the ship's manoeuvring
    model, ``auvid.models.maneuvering``); None: that baseline is skipped. ``monitor`` is told
    the progress."""

    from auvid.models import store

    t0 = time.perf_counter()
    staging = Path(staging)
    out = Identified()
    monitor = monitor or Monitor()
    methods = ["dtcn"] + (["dbo-dtcn"] if tuned is not None else [])
    mirror_methods = [m for m in methods if m in train.mirror]
    n_seeds = len(train.seeds)
    n_base = sum(n_seeds for k in ("arx", "svr", "rf") if k in train.baselines) + \
        int("persistence" in train.baselines) + \
        int("mechanistic" in train.baselines and physics is not None) + \
        n_seeds * int("hybrid" in train.peers and physics is not None) + \
        n_seeds * len([p for p in ("sindy", "subnet") if p in train.peers])
    monitor.start((len(methods) + len(mirror_methods)) * n_seeds,
                  max_epochs(FitSettings.from_train(train, 0)), n_base)
    for suffix, mirror, group in [("", False, methods)] + (
            [(MIRROR, True, mirror_methods)] if mirror_methods else []):
        data = prepare(folder, model, train, mirror=mirror)
        out.data[suffix or "plain"] = data
        for seed in train.seeds:
            for method in group:  # one stack per ensemble (see the module docstring)
                name = method + suffix
                specs = [ModelSpec(d, model.default_hparams() if method == "dtcn" else
                                   tuned.get(int(seed), {}).get(d, model.default_hparams()),
                                   int(seed)) for d in data.dofs]
                on_epoch = monitor.fit_started(name, int(seed), list(data.dofs))
                results = fit(specs, data, model, FitSettings.from_train(train, int(seed)),
                              on_epoch)
                bad = [f"{name}/{r.dof}" for r in results if r.diverged]
                if bad:
                    from auvid.models.lightning import TrainingDiverged

                    raise TrainingDiverged(f"seed {seed}: training diverged (NaN/inf loss) for {bad}")
                out.results[(name, int(seed))] = results
                for r in results:
                    store.save_dtcn(staging / name / f"s{seed}" / r.dof, r, data, name, data_hash)
                monitor.fit_done(name, int(seed), results)
        for base in group:
            out.methods[base + suffix] = {
                "kind": "dtcn", "seeds": [int(s) for s in train.seeds], "data": suffix or "plain",
                "hparams": {str(s): {r.dof: r.hparams for r in out.results[(base + suffix, int(s))]}
                            for s in train.seeds},
                "tuned": base == "dbo-dtcn",
                "source": "conf/model" if base == "dtcn" else "tuned hyperparameters"}
    plain = out.data["plain"]
    _baselines(out, plain, train, staging, physics, monitor)
    if "hybrid" in train.peers:
        _fit_hybrid(out, plain, model, train, staging, physics, monitor, data_hash)
    _fit_peers(out, plain, train, staging, monitor)
    store.write_manifest(staging, plain, out.methods, data_hash, seeds=list(train.seeds),
                         datasets={k: {"scaler": v.scaler.to_dict(), "envelope": v.envelope.to_dict()}
                                   for k, v in out.data.items()})
    out.rows = summary_rows(out, tuned)
    out.wall_s = time.perf_counter() - t0
    return out


def _baselines(out: Identified, data: TrainingData, train: TrainSettings, staging: Path,
               physics, monitor: Monitor) -> None:
    from auvid.models import baselines, store

    fitw = data.fit_windows
    history = int(min(train.history, data.window))
    for kind in ("arx", "svr", "rf"):
        if kind not in train.baselines:
            continue
        for seed in train.seeds:
            start = time.perf_counter()
            settings = getattr(train, kind)
            reg = baselines.fit_window_regressor(kind, fitw, data.dofs, data.scaler, data.target,
                                                 settings, history, int(seed))
            for d in data.dofs:
                store.save_joblib(staging / kind / f"s{seed}" / f"{d}.joblib", reg.regressors[d])
            out.results[(kind, int(seed))] = (reg, time.perf_counter() - start)
            monitor.baseline_done(kind, int(seed))
        out.methods[kind] = {"kind": "window", "history": history, "seeds": list(train.seeds),
                             "data": "plain"}
    if "mechanistic" in train.baselines and physics is not None:
        family = getattr(physics, "family", "fossen6dof")
        fit_ = _fit_maneuvering if family == "maneuvering" else _fit_mechanistic
        mech = fit_(data, train, staging, physics)
        if mech is not None:
            out.results[("mechanistic", 0)] = (mech, 0.0)
            out.methods["mechanistic"] = {"kind": "mechanistic", "family": family, "seeds": None,
                                          "data": "plain"}
        monitor.baseline_done("mechanistic", None)
    if "persistence" in train.baselines:
        out.results[("persistence", 0)] = (baselines.Persistence(data.dofs), 0.0)
        out.methods["persistence"] = {"kind": "persistence", "seeds": None, "data": "plain"}
        monitor.baseline_done("persistence", None)


def least_squares_backbone(data: TrainingData, train: TrainSettings, physics):
    """The hybrid's backbone before its refinement: the manoeuvring model fitted by least squares
    to the training tests of ``data``, on the vessel's own terms (``physics`` a ``maneuvering``
    ``Vessel``) or on ``train.hybrid.backbone``'s (a Fossen-family vessel's parameters), less the
    terms of DOFs the data lack (with a warning)."""
    from auvid.models.maneuvering import fit_maneuvering, usable_terms

    family = getattr(physics, "family", "fossen6dof")
    terms = physics.maneuvering if family == "maneuvering" else train.hybrid.backbone
    if family != "maneuvering":  # generic terms: those of DOFs the data lack go
        kept, dropped = usable_terms(terms.terms, data.dofs)
        if dropped:
            warnings.warn(f"hybrid backbone: train.hybrid.backbone terms {dropped} need DOFs the "
                          f"data lack (DOFs {list(data.dofs)}): left out", stacklevel=3)
        terms = dataclasses.replace(terms, terms=kept)
    return fit_maneuvering(list(data.tables.values()), data.dofs, terms, physics.length_m,
                           physics.gravity, data.dt, data.inputs)


def _fit_hybrid(out: Identified, data: TrainingData, model: ModelSettings, train: TrainSettings,
                staging: Path, physics, monitor: Monitor, data_hash: str) -> None:
    """The grey box (``auvid.models.hybrid``) on every seed: one least-squares backbone (the
    vessel's manoeuvring terms, or ``train.hybrid.backbone`` for a Fossen-family vessel),
    refined by simulation error, then each seed's residual networks."""
    from auvid.models import store
    from auvid.models.hybrid import NAME, fit_hybrid, refine_backbone
    from auvid.models.maneuvering import save_maneuvering

    if physics is None:
        warnings.warn("hybrid skipped: no vehicle description (its backbone needs the length)",
                      stacklevel=2)
        return
    family = getattr(physics, "family", "fossen6dof")
    backbone = least_squares_backbone(data, train, physics)
    refined = refine_backbone(data, backbone, train.hybrid.refine, train.hybrid.stride)
    backbone = refined.backbone
    (staging / NAME).mkdir(parents=True, exist_ok=True)
    save_maneuvering(backbone, staging / NAME / "backbone.json")
    horizons, tails, bound, dropped = {}, {}, None, {}
    for seed in train.seeds:
        fitted = fit_hybrid(data, backbone, model, FitSettings.from_train(train, int(seed)),
                            train.hybrid, int(seed))
        for r in fitted.results:
            store.save_dtcn(staging / NAME / f"s{seed}" / r.dof, r, fitted.data, NAME, data_hash)
        out.results[(NAME, int(seed))] = (fitted.predictor, fitted.wall_s)
        horizons[str(seed)], bound = fitted.horizon, fitted.predictor.bound
        tails[str(seed)] = {str(h): v for h, v in fitted.tail_scores.items()}
        dropped[str(seed)] = fitted.dropped
        monitor.baseline_done(NAME, int(seed))
    out.data[NAME] = fitted.data  # the residual's scaling: the same for every seed
    out.methods[NAME] = {"kind": NAME, "seeds": [int(s) for s in train.seeds], "data": NAME,
                         "backbone": f"{NAME}/backbone.json",
                         "backbone_terms": "vehicle.maneuvering" if family == "maneuvering"
                         else "train.hybrid.backbone",
                         "refine": {"step": refined.step,
                                    "tails_relative_error": refined.relative_error},
                         "horizon": horizons, "tail_mse": tails, "backbone_only": dropped,
                         "residual_bound": [float(b) for b in bound]}


def _fit_peers(out: Identified, data: TrainingData, train: TrainSettings, staging: Path,
               monitor: Monitor) -> None:
    """The field's black boxes from their own libraries (``auvid.models.peers``): PySINDy's
    sparse regression with control, deepSI's SUBNET; one fit per seed."""
    from auvid.models import peers

    kinds = {"sindy": (peers.fit_sindy, peers.save_sindy, "model.json"),
             "subnet": (peers.fit_subnet, peers.save_subnet, "model.pt")}
    for kind, (fit_, save, file) in kinds.items():
        if kind not in train.peers:
            continue
        for seed in train.seeds:
            start = time.perf_counter()
            model = fit_(data, getattr(train, kind), int(seed))
            save(model, staging / kind / f"s{seed}" / file)
            out.results[(kind, int(seed))] = (model, time.perf_counter() - start)
            monitor.baseline_done(kind, int(seed))
        out.methods[kind] = {"kind": kind, "file": file, "seeds": [int(s) for s in train.seeds],
                             "data": "plain"}


def _fit_maneuvering(data: TrainingData, train: TrainSettings, staging: Path, vessel):
    """The ship's manoeuvring model on the DOFs modelled (None, with a warning, where they are
    not manoeuvring DOFs)."""
    from auvid.models.maneuvering import DOFS, fit_maneuvering, save_maneuvering

    other = [d for d in data.dofs if d not in DOFS]
    if other:
        warnings.warn(f"mechanistic baseline skipped: vehicle {vessel.name!r} (family maneuvering) "
                      f"models {list(DOFS)}, the data also have {other} (set train.dofs, or "
                      "describe the vehicle with family: fossen6dof)", stacklevel=2)
        return None
    model = fit_maneuvering(list(data.tables.values()), data.dofs, vessel.maneuvering,
                            vessel.length_m, vessel.gravity, data.dt, data.inputs)
    (staging / "mechanistic").mkdir(parents=True, exist_ok=True)
    save_maneuvering(model, staging / "mechanistic" / "coefficients.json")
    return model


def _fit_mechanistic(data: TrainingData, train: TrainSettings, staging: Path, params):
    """The least-squares Fossen model. DOFs the data lack enter its regressors as 0 (planar
    motion, for a surge-sway-yaw-roll dataset); it predicts the DOFs modelled only."""
    from auvid.data.schema import RUDDERS, column_array
    from auvid.models.baselines import fit_mechanistic, save_mechanistic
    from auvid.models.maneuvering import state_of

    s, n, r = [], [], []
    for frame in data.tables.values():
        st = state_of(frame)
        ru = np.stack([column_array(frame, c) for c in RUDDERS], axis=1)
        s.append(st[:-1])
        n.append(st[1:])
        r.append(ru[:-1])
    mech = fit_mechanistic(np.concatenate(s), np.concatenate(n), np.concatenate(r), params,
                           data.dt, data.dofs, alpha=train.mechanistic.alpha)
    (staging / "mechanistic").mkdir(parents=True, exist_ok=True)
    save_mechanistic(mech, staging / "mechanistic" / "coefficients.json")
    return mech


def one_step_next_rmse(predictor, data: TrainingData) -> dict[str, float]:
    """One-step RMSE of the next state on the early-stopping samples, per DOF (physical units):
    comparable across every method."""
    w = data.es_windows
    pred = predictor.predict(w.x, w.state, w.rudders)
    return {d: float(np.sqrt(np.mean((pred[:, j] - w.nu_next[:, j]) ** 2)))
            for j, d in enumerate(data.dofs)}


def summary_rows(out: Identified, tuned) -> list[dict]:
    """train_summary.csv: one row per (method, seed, DOF)."""
    from auvid.models import baselines

    rows = []
    for (method, seed), res in out.results.items():
        data = out.data["plain" if MIRROR not in method else MIRROR]
        if isinstance(res, list):  # DTCNs
            pred = baselines.DTCNPredictor(method, [r.model for r in res], data.dofs,
                                           data.scaler, data.target)
            nxt = one_step_next_rmse(pred, data)
            for r in res:
                rows.append({"method": method, "seed": seed, "dof": r.dof,
                             "tuned": method.startswith("dbo-dtcn") and tuned is not None
                             and r.dof in tuned.get(seed, {}),
                             "es_rmse": nxt[r.dof], "es_rmse_target": r.val_rmse,
                             "epochs": r.epochs, "best_epoch": r.best_epoch, "wall_s": r.wall_s,
                             "windows_per_s": r.windows_per_s,
                             "simulation_mode": r.simulation_mode,
                             "simulation_epochs": r.simulation_epochs,
                             "simulation_kept": r.simulation_kept,
                             **{k: r.hparams[k] for k in HPARAMS}})
        else:
            predictor, wall = res
            for d, v in one_step_next_rmse(predictor, data).items():
                rows.append({"method": method, "seed": None if method in ("mechanistic", "persistence")
                             else seed, "dof": d, "es_rmse": v, "wall_s": wall})
    return rows
