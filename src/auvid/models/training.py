"""Samples and training of the per-DOF DTCNs: the API the tuning and training stages share.

``prepare(folder, model, train)`` builds the windows of the training tests once for every DOF
(never the validation manoeuvres), splits off the early-stopping tail of each test and fits the
scaling on the fit samples only. ``fit(specs, data, settings)`` trains the models of ``specs``
(one DOF and four hyperparameters each) as one stacked network through Lightning and returns each
model's best early-stopping weights, with their one-step and multi-step errors.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from auvid.data.schema import NU, read_dataset, varying_actuators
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
from auvid.models.settings import (
    ModelSettings,
    Selection,
    SimulationTraining,
    TrainSettings,
    check_hparams,
)

# Sign of each column under a port/starboard mirror (x-z plane of the body): the lateral and
# heading-plane quantities change sign, the vertical-plane ones do not.
MIRROR_SIGN = {"v": -1, "p": -1, "r": -1, "y": -1, "phi": -1, "psi": -1, "delta1": -1}
MIRROR_SUFFIX = "~mirror"


def dataset_folder(denoised: Path, raw: Path) -> Path:
    """The denoised dataset; the raw one (with a warning) while no denoised folder exists."""
    denoised, raw = Path(denoised), Path(raw)
    if (denoised / "manifest.json").is_file():
        return denoised
    if (raw / "manifest.json").is_file():
        warnings.warn(f"{denoised} has no dataset: training on the raw data in {raw} "
                      "(run `auvid denoise` first for the paper's pipeline)", stacklevel=2)
        return raw
    raise FileNotFoundError(f"no dataset in {denoised} or {raw}: run `auvid simulate` "
                            "(or `auvid import`) and `auvid denoise` first")


def mirrored(tables: dict) -> dict:
    """Port/starboard mirror images of the tests (physics prior of a laterally symmetric hull)."""
    out = {}
    for name, frame in tables.items():
        m = frame.copy()
        for col, sign in MIRROR_SIGN.items():
            if col in m.columns:
                m[col] = sign * m[col]
        out[f"{name}{MIRROR_SUFFIX}"] = m
    return out


@dataclass
class TrainingData:
    """Scaled fit / early-stopping windows of every modelled DOF, and what undoes the scaling."""

    dofs: list[str]  # modelled DOFs, the order of the target columns
    inputs: list[str]
    window: int
    target: str
    dt: float
    x_fit: np.ndarray  # (N, W, F) float32, scaled
    y_fit: np.ndarray  # (N, D) float32, scaled
    x_es: np.ndarray
    y_es: np.ndarray
    scaler: Scaler
    envelope: Envelope
    source: str
    es_fraction: float
    mirror: bool
    fit_windows: Windows = field(repr=False)
    es_windows: Windows = field(repr=False)
    tables: dict = field(repr=False, default_factory=dict)  # the training tests (with mirrors)
    holdout: dict = field(repr=False, default_factory=dict)  # training tests kept out, whole
    _segments: dict = field(repr=False, default_factory=dict)

    def dof_index(self, dof: str) -> int:
        if dof not in self.dofs:
            raise SampleError(f"DOF {dof!r} is not modelled: train.dofs ∩ dataset dofs = {self.dofs}")
        return self.dofs.index(dof)

    def y_std(self, dof: str) -> float:
        return float(self.scaler.y_std[self.dof_index(dof)])

    def es_tails(self) -> tuple[np.ndarray, np.ndarray]:
        """Scaled early-stopping tails, one per training test, as rollout segments: (T, L, F) with
        the ``window`` rows before the cut first and NaN after each tail's end, and each
        segment's number of predicted rows (T,)."""
        if "tails" not in self._segments:
            from auvid.data.schema import column_array
            from auvid.models.features import early_stopping_cut

            segs = []
            for frame in self.tables.values():
                cut = early_stopping_cut(len(frame), self.es_fraction)
                feats = np.stack([column_array(frame, c) for c in self.inputs], axis=1)
                segs.append(feats[max(cut - self.window, 0):])
            self._segments["tails"] = self._padded(segs)
        return self._segments["tails"]

    def holdout_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """The held-out tests as rollout segments, whole: (T, L, F) scaled, NaN after each test's
        end, and each segment's number of predicted rows (T,)."""
        if not self.holdout:
            raise SampleError("no held-out tests (prepare(..., holdout=...))")
        if "holdout" not in self._segments:
            from auvid.data.schema import column_array

            segs = [np.stack([column_array(f, c) for c in self.inputs], axis=1)
                    for f in self.holdout.values()]
            self._segments["holdout"] = self._padded(segs)
        return self._segments["holdout"]

    def _padded(self, segs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        longest = max(len(a) for a in segs)
        out = np.full((len(segs), longest, len(self.inputs)), np.nan)
        for i, a in enumerate(segs):
            out[i, :len(a)] = a
        return self.scaler.x(out), np.array([len(a) - self.window for a in segs])

    def segments(self, horizon: int, stride: int) -> tuple[np.ndarray, np.ndarray]:
        """Scaled (fit, early-stopping) rollout segments (N, W + horizon, F), cut where the
        windows are cut; cached."""
        key = (int(horizon), int(stride))
        if key not in self._segments:
            sf, se = split_training_segments(self.tables, self.inputs, self.window, horizon,
                                             self.es_fraction, stride)
            if len(sf) == 0 or len(se) == 0:
                raise SampleError(f"rollout horizon {horizon}: the training tests are too short "
                                  f"for window {self.window} + horizon segments")
            self._segments[key] = (self.scaler.x(sf), self.scaler.x(se))
        return self._segments[key]


def prepare(folder: Path, model: ModelSettings, train: TrainSettings,
            mirror: bool = False, holdout: tuple[str, ...] = (), es_stride: int = 1) -> TrainingData:
    """Windows of the training tests of the dataset in ``folder`` (see the module docstring);
    ``mirror``: with the tests' port/starboard mirror images added (``mirrored``); ``holdout``:
    training tests left out of the samples and kept whole (``holdout_segments``), e.g. for a
    tuning objective that scores generalisation to a manoeuvre the trial has not seen;
    ``es_stride``: every n-th early-stopping window in ``x_es``/``y_es`` (the envelope and
    ``es_windows`` keep them all)."""
    folder = Path(folder)
    manifest, tables = read_dataset(folder, split="train")
    if not tables:
        raise SampleError(f"{folder}/manifest.json lists no test with split 'train'")
    unknown = [n for n in holdout if n not in tables]
    if unknown:
        raise SampleError(f"held-out tests {unknown} are not training tests of {folder} "
                          f"(training tests: {sorted(tables)})")
    held = {n: tables.pop(n) for n in holdout}
    if not tables:
        raise SampleError(f"holding out {list(holdout)} leaves no training test")
    dofs = [d for d in train.dofs if d in manifest.dofs]
    if not dofs:
        raise SampleError(f"train.dofs {list(train.dofs)}: none is in the dataset's DOFs "
                          f"{manifest.dofs} ({folder}/manifest.json)")
    inputs = model.inputs_for(manifest.dofs, varying_actuators([*tables.values(), *held.values()]))
    check_inputs(inputs, dofs)
    for name, frame in tables.items():
        absent = [c for c in inputs if c not in frame.columns]
        if absent:
            raise SampleError(f"{folder}/{name}.parquet has no column(s) {absent} of model.inputs "
                              f"{inputs}: set model.inputs (auto: the DOFs the manifest lists, "
                              f"{manifest.dofs}, their attitude angles and rudders)")
    if mirror:
        tables = {**tables, **mirrored(tables)}
    window = model.window
    fit, es = split_training_tests(tables, inputs, dofs, window, train.early_stopping_fraction,
                                   model.target_smoothing)
    fit = every_nth(fit, train.window_stride)
    y_fit, y_es = target_of(fit, model.target), target_of(es, model.target)
    scaler = Scaler.fit(fit.x, y_fit)
    scale_y = lambda y: ((y - scaler.y_mean) / scaler.y_std).astype(np.float32)  # noqa: E731
    envelope = Envelope.fit(np.concatenate([fit.x, es.x]), inputs, train.envelope_margin)
    return TrainingData(dofs=dofs, inputs=inputs, window=window, target=model.target,
                        dt=1.0 / float(manifest.sample_rate_hz), x_fit=scaler.x(fit.x),
                        y_fit=scale_y(y_fit), x_es=scaler.x(es.x[::es_stride]),
                        y_es=scale_y(y_es[::es_stride]),
                        scaler=scaler, envelope=envelope, source=str(folder),
                        es_fraction=train.early_stopping_fraction, mirror=mirror,
                        fit_windows=fit, es_windows=es, tables=tables, holdout=held)


@dataclass(frozen=True)
class ModelSpec:
    """One model to train: its DOF, hyperparameters and initial-weights seed."""

    dof: str
    hparams: dict
    seed: int


@dataclass(frozen=True)
class FitSettings:
    """How ``fit`` trains: epochs, early stopping and the epoch each model keeps, batches, the
    data-order seed, the simulation phase, torch threads."""

    epochs: int
    patience: int
    batch_size: int
    seed: int
    select: Selection
    simulation: SimulationTraining
    num_threads: int
    # one-step epochs (from 1) after which each model's kept weights are also exported
    # (``FitResult.snapshots``): what a training of that many epochs keeps, from the same run
    snapshots: tuple[int, ...] = ()

    @classmethod
    def from_train(cls, train: TrainSettings, seed: int, epochs: int | None = None,
                   simulation: SimulationTraining | None = None) -> FitSettings:
        return cls(epochs=int(epochs if epochs is not None else train.epochs),
                   patience=train.patience, batch_size=train.batch_size, seed=int(seed),
                   select=train.select,
                   simulation=simulation if simulation is not None else train.simulation,
                   num_threads=train.num_threads)


@dataclass
class FitResult:
    spec: ModelSpec
    model: object  # auvid.models.dtcn.DTCN, on the CPU, in eval mode, best early-stopping weights
    val_rmse: float  # one-step early-stopping RMSE of the target, physical units
    epochs: int
    best_epoch: int
    history: list[float]  # the selection's early-stopping loss (scaled MSE) per epoch
    wall_s: float  # this model's share of the stacked training's wall time
    windows_per_s: float  # model-windows per second of the whole stack
    simulation_mode: str = "none"
    simulation_epochs: int = 0
    simulation_history: list[float] = field(default_factory=list)
    simulation_kept: bool = False  # False: the simulation phase did not beat the one-step weights
    selection: str = "one_step"  # what chose the kept epoch (``FitSettings.select.kind``)
    diverged: bool = False  # the training loss went NaN/inf (the weights are not usable)
    # {epochs: the model a one-step training of that many epochs keeps} for
    # ``FitSettings.snapshots`` (a training stopped earlier: its kept model)
    snapshots: dict[int, object] = field(default_factory=dict)

    @property
    def dof(self) -> str:
        return self.spec.dof

    @property
    def hparams(self) -> dict:
        return self.spec.hparams


def model_config(model: ModelSettings, n_inputs: int, hparams: dict):
    from auvid.models.dtcn import DTCNConfig

    return DTCNConfig(n_inputs=n_inputs, window=model.window, kernel_size=model.kernel_size,
                      filters=model.filters, conv_layers=model.conv_layers, blocks=model.blocks,
                      dropout=model.dropout, neurons=int(hparams["neurons"]),
                      keys=int(hparams["keys"]))


@dataclass(frozen=True)
class EpochEvent:
    """One epoch of a stacked training, as told to ``fit``'s ``on_epoch``: its phase
    (``one_step`` or ``simulation``), its number counted over both phases (from 0), and per model
    of the stack the early-stopping loss and the mean training loss (scaled)."""

    phase: str
    epoch: int
    val_loss: np.ndarray
    train_loss: np.ndarray | None


EpochCallback = Callable[[EpochEvent], None]


@dataclass
class Stack:
    """A stacked training in progress: the specs, their checked hyperparameters, the network
    (``auvid.models.stack.DTCNBatch``) and the per-model results so far."""

    specs: list[ModelSpec]
    hparams: list[dict]
    net: object
    results: list[FitResult]
    diverged: np.ndarray
    snapshots: dict[int, list[dict]] = field(default_factory=dict)  # {epochs: member states}

    def finish(self) -> list[FitResult]:
        """The results with each model's weights (CPU, eval mode) and snapshots."""
        final = self.net.export()
        if self.snapshots:
            kept = [self.net.member_state(m) for m in range(len(self.specs))]
            for epochs, states in sorted(self.snapshots.items()):
                for m, state in enumerate(states):
                    self.net.load_member_state(m, state)
                for r, snap in zip(self.results, self.net.export(), strict=True):
                    r.snapshots[epochs] = snap
            for m, state in enumerate(kept):
                self.net.load_member_state(m, state)
        for r, m, bad in zip(self.results, final, self.diverged, strict=True):
            r.model = m
            r.diverged = bool(bad) or not np.isfinite(r.val_rmse)
        return self.results


def fit(specs: list[ModelSpec], data: TrainingData, model: ModelSettings,
        settings: FitSettings, on_epoch: EpochCallback | None = None) -> list[FitResult]:
    """Train the models of ``specs`` as one stacked network (see the module docstring).

    One-step training on the scaled targets (the paper's, ``fit_one_step``), then, when
    ``settings.simulation.mode`` is not none, multiple-shooting training on H-step rollouts
    (``fit_simulation``). ``on_epoch`` is told every epoch of both (progress, live logging)."""
    if not specs:
        return []
    if settings.simulation.mode == "ensemble":
        _ensemble_groups(specs, data)  # refused before any training
    stack = fit_one_step(specs, data, model, settings, on_epoch)
    if settings.simulation.mode != "none":
        fit_simulation(stack, data, settings.simulation, settings, on_epoch)
    return stack.finish()


def stacks_by_gru_size(hparams: list[dict], stack: int) -> list[list[int]]:
    """Indices of ``hparams`` in stacks of at most ``stack`` models, in order of GRU size
    (``neurons``, then the given order): a stack pads every GRU to its largest hidden size."""
    order = sorted(range(len(hparams)), key=lambda i: (int(hparams[i].get("neurons", 0)), i))
    return [order[c:c + int(stack)] for c in range(0, len(order), int(stack))]


def max_epochs(settings: FitSettings) -> int:
    """The most epochs ``fit`` can run with ``settings`` (one-step and simulation phases)."""
    sim = settings.simulation
    return int(settings.epochs) + (int(sim.epochs) if sim.mode != "none" else 0)


def fit_one_step(specs: list[ModelSpec], data: TrainingData, model: ModelSettings,
                 settings: FitSettings, on_epoch: EpochCallback | None = None) -> Stack:
    """The paper's training: Adam on the one-step error of the scaled targets, each model's best
    early-stopping epoch kept (best by ``settings.select``)."""
    import torch

    from auvid.models.dtcn import DTCN
    from auvid.models.lightning import (
        KeepBest,
        OneStepLoss,
        Snapshots,
        StackDataModule,
        StackModule,
    )

    hps = [check_hparams(s.hparams, f"DOF {s.dof}") for s in specs]
    dofs = [s.dof for s in specs]
    cols = [data.dof_index(d) for d in dofs]
    torch.set_num_threads(settings.num_threads)
    models = []
    for spec, hp in zip(specs, hps, strict=True):
        torch.manual_seed(int(spec.seed))  # the initial weights, whatever else is stacked
        models.append(DTCN(model_config(model, len(data.inputs), hp)))
    torch.manual_seed(settings.seed)  # dropout masks
    select = settings.select.kind if settings.epochs > 1 else "one_step"
    if select == "rollout":
        val_loss, es = _rollout_selection(dofs, data, settings.select)
    else:
        val_loss, es = None, (data.x_es, data.y_es[:, cols])
    module = StackModule(models, [h["lr"] for h in hps], [h["weight_decay"] for h in hps],
                         OneStepLoss(), val_loss)
    dm = StackDataModule((data.x_fit, data.y_fit[:, cols]), es, settings.batch_size,
                         settings.seed, es_batch_size=1024 if val_loss is None else 256)
    keep = KeepBest(len(specs), settings.patience)
    snaps = Snapshots(keep, settings.snapshots) if settings.snapshots else None
    wall, epochs = _run(module, dm, settings.epochs, keep, _phase(on_epoch, "one_step", 0), snaps)
    keep.restore(module.net)
    taken = dict(snaps.taken) if snaps else {}
    for e in settings.snapshots:  # beyond the epochs run (or stopped early): the kept weights
        taken.setdefault(int(e), [module.net.member_state(m) for m in range(len(specs))])
    windows = len(data.x_fit) * max(epochs, 1) * len(specs)
    y_std = np.array([data.scaler.y_std[c] for c in cols])
    val_rmse = np.sqrt(keep.best) * y_std if val_loss is None else \
        _one_step_es_rmse(module.net, dofs, data)
    results = [FitResult(spec=s, model=None, val_rmse=float(val_rmse[i]), epochs=epochs,
                         best_epoch=int(keep.best_epoch[i]),
                         history=[float(h[i]) for h in keep.history], wall_s=wall / len(specs),
                         windows_per_s=windows / max(wall, 1e-9), selection=select)
               for i, s in enumerate(specs)]
    return Stack(list(specs), hps, module.net, results, module.diverged.copy(), taken)


def _rollout_selection(dofs: list[str], data: TrainingData, select: Selection):
    """The early-stopping loss that chooses the kept epoch under ``kind: rollout``, and its
    batches: each DOF's model fed back its own predictions over ``select.horizon`` steps of the
    early-stopping tails."""
    from auvid.models.lightning import RolloutLoss
    from auvid.models.rollout import RolloutPlan

    plan = RolloutPlan.build("dof", dofs, data.inputs, data.dofs, data.scaler, data.target,
                             data.dt, None)
    _, seg_es = data.segments(select.horizon, select.stride)
    return RolloutLoss(plan, data.window, select.horizon), (seg_es,)


def _one_step_es_rmse(net, dofs: list[str], data: TrainingData) -> np.ndarray:
    """One-step early-stopping RMSE (physical units) of the members of a stacked network
    (``DTCNBatch`` or ``StackedDTCN``), in ``dofs`` order."""
    import torch

    with torch.no_grad():
        net.eval()
        x, cols = torch.as_tensor(data.x_es), [data.dof_index(d) for d in dofs]
        out = torch.cat([net(x[i:i + 1024]) for i in range(0, len(x), 1024)]).numpy()
    err = np.sqrt(np.mean((out - data.y_es[:, cols]) ** 2, axis=0))
    return err * data.scaler.y_std[cols]


def _ensemble_groups(specs: list[ModelSpec], data: TrainingData) -> list[int]:
    """The ensemble of each spec in ensemble simulation training: whole ensembles in DOF order."""
    dofs, D = [s.dof for s in specs], len(data.dofs)
    if len(specs) % D or any(dofs[i] != data.dofs[i % D] for i in range(len(specs))):
        raise SampleError(f"ensemble simulation training needs whole ensembles in DOF order "
                          f"{data.dofs}, got {dofs}")
    return [i // D for i in range(len(specs))]


def fit_simulation(stack: Stack, data: TrainingData, sim: SimulationTraining,
                   settings: FitSettings, on_epoch: EpochCallback | None = None,
                   backbone=None) -> None:
    """Multiple-shooting training after the one-step epochs, at ``lr x sim.lr_factor``; per model,
    kept only where it lowers that model's multi-step early-stopping loss. ``ensemble`` mode needs
    the stack to be whole ensembles (every modelled DOF once, in DOF order). ``backbone``: a grey
    box's physics part (``RolloutPlan.backbone``), which the networks' outputs are added to."""
    import torch

    from auvid.models.lightning import KeepBest, RolloutLoss, StackDataModule, StackModule
    from auvid.models.rollout import RolloutPlan

    specs, hps, net, results = stack.specs, stack.hparams, stack.net, stack.results
    dofs = [s.dof for s in specs]
    groups = _ensemble_groups(specs, data) if sim.mode == "ensemble" else None
    plan = RolloutPlan.build(sim.mode, dofs, data.inputs, data.dofs, data.scaler, data.target,
                             data.dt, groups, backbone)
    seg_fit, seg_es = data.segments(sim.horizon, sim.stride)
    loss = RolloutLoss(plan, data.window, sim.horizon, sim.horizon_at)
    before = [net.member_state(i) for i in range(len(specs))]
    with torch.no_grad():
        es_t = torch.as_tensor(seg_es)
        base = np.zeros(len(specs))
        for i in range(0, len(es_t), 1024):
            chunk = es_t[i:i + 1024]
            base += loss(net.eval(), (chunk,), 0, False).numpy() * len(chunk)
        base /= len(es_t)
    torch.manual_seed(settings.seed + 1)
    # Lightning keeps the mode a module starts in: back to training mode (dropout) after the
    # evaluation above
    fine = StackModule(net.train(), [h["lr"] * sim.lr_factor for h in hps],
                       [h["weight_decay"] for h in hps], loss)
    dm = StackDataModule((seg_fit,), (seg_es,), sim.batch_size, settings.seed + 1,
                         es_batch_size=256)
    keep = KeepBest(len(specs), sim.patience)
    wall, epochs = _run(fine, dm, sim.epochs, keep,
                        _phase(on_epoch, "simulation", int(settings.epochs)))
    stack.diverged |= fine.diverged
    for i, r in enumerate(results):
        r.simulation_mode, r.simulation_epochs = sim.mode, epochs
        r.simulation_history = [float(np.sqrt(base[i]))] + [float(np.sqrt(h[i])) for h in keep.history]
        if keep.states[i] is not None and keep.best[i] < base[i]:
            net.load_member_state(i, keep.states[i])
            r.simulation_kept = True
        else:
            net.load_member_state(i, before[i])
        r.wall_s += wall / len(specs)
    # the one-step early-stopping RMSE of the weights finally kept
    for r, e in zip(results, _one_step_es_rmse(net, dofs, data), strict=True):
        r.val_rmse = float(e)


def _phase(on_epoch: EpochCallback | None, phase: str, offset: int):
    """``on_epoch`` as the ``fn(epoch, val, train)`` of one phase's ``EpochHook``; epochs count
    on from ``offset`` (the simulation phase's first epoch follows the one-step epochs)."""
    if on_epoch is None:
        return None
    return lambda epoch, val, train: on_epoch(EpochEvent(phase, offset + epoch, val, train))


def _run(module, dm, epochs: int, keep, on_epoch=None, snapshots=None) -> tuple[float, int]:
    """Fit ``module`` for up to ``epochs`` with ``keep`` watching (then ``snapshots``, a
    ``Snapshots``, and ``on_epoch(epoch, val, train)`` told after it each epoch); (wall seconds,
    epochs run)."""
    import lightning.pytorch as pl

    from auvid.models.lightning import EpochHook

    logging.getLogger("lightning.pytorch").setLevel(logging.WARNING)
    logging.getLogger("lightning.fabric").setLevel(logging.WARNING)
    warnings.filterwarnings("ignore", message=".*does not have many workers.*")
    warnings.filterwarnings("ignore", message=".*GPU available.*")
    warnings.filterwarnings("ignore", message=".*is an instance of.*Batches.*")
    warnings.filterwarnings("ignore", message=".*LeafSpec.*")  # lightning 2.6 on torch 2.13
    trainer = pl.Trainer(max_epochs=epochs, accelerator="auto", devices=1, logger=False,
                         callbacks=[keep] + ([snapshots] if snapshots else [])
                         + ([EpochHook(on_epoch)] if on_epoch else []),
                         enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False,
                         num_sanity_val_steps=0, deterministic="warn")
    start = time.perf_counter()
    trainer.fit(module, datamodule=dm)
    module.cpu()
    return time.perf_counter() - start, int(trainer.current_epoch)


def one_step_rmse(models: list, dofs: list[str], data: TrainingData) -> dict[str, float]:
    """One-step early-stopping RMSE of the target per DOF (physical units)."""
    from auvid.models.stack import StackedDTCN

    err = _one_step_es_rmse(StackedDTCN(models), dofs, data)
    return {d: float(e) for d, e in zip(dofs, err, strict=True)}


__all__ = ["NU", "TrainingData", "ModelSpec", "FitSettings", "FitResult", "Stack", "prepare", "fit",
           "fit_one_step", "fit_simulation", "EpochEvent", "max_epochs", "stacks_by_gru_size",
           "dataset_folder", "mirrored", "model_config", "one_step_rmse"]
