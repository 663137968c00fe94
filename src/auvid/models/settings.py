"""Typed settings of identification: the DTCN (``conf/model/``) and its training (``conf/train/``).

Import-light (no torch): ``auvid.config`` builds these when it composes the configuration, so a
wrong key or type is reported before any stage starts. Every value lives in ``conf/``; the
classes below hold no defaults for keys that ``conf/`` sets.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from auvid.data.schema import AUTO, auto_inputs
from auvid.models.peers import SindySettings, SubnetSettings
from auvid.settings import SettingsError
from auvid.vehicle.vessel import ManeuveringSettings

# The four hyperparameters of Table 5 (Sec. 5.1): the names used by conf/model (untuned defaults),
# conf/tune (search space), the tuned-values file and the tables.
HPARAMS = ("lr", "weight_decay", "neurons", "keys")
TARGETS = ("increment", "next")
SIMULATION_MODES = ("none", "dof", "ensemble")


class SettingsValueError(SettingsError):
    """An impossible value; the message names the key."""


@dataclass(frozen=True)
class ModelSettings:
    """Table 2 architecture, the sample layout and the untuned hyperparameters (``conf/model``)."""

    inputs: tuple[str, ...] | Literal["auto"]  # auto: from the manifest's DOFs (inputs_for)
    target: Literal["increment", "next"]
    target_smoothing: int
    window: int
    kernel_size: int
    filters: int
    conv_layers: int
    blocks: int
    dropout: float
    lr: float
    weight_decay: float
    neurons: int
    keys: int

    def check(self) -> None:
        if self.window < 1:
            raise SettingsValueError(f"model.window={self.window} must be >= 1")
        if self.target_smoothing < 1:
            raise SettingsValueError(f"model.target_smoothing={self.target_smoothing} must be >= 1")
        if self.inputs != AUTO and len(set(self.inputs)) != len(self.inputs):
            raise SettingsValueError(f"model.inputs {list(self.inputs)} lists a column twice")
        check_hparams(self.default_hparams(), "model")

    def inputs_for(self, dofs, actuators=()) -> list[str]:
        """The window's input columns for a dataset of ``dofs`` whose training tests vary the
        optional ``actuators`` (``auvid.data.schema.varying_actuators``): ``model.inputs``, with
        ``auto`` resolved by ``auvid.data.schema.auto_inputs`` (for all six DOFs and a constant
        propeller, the paper's 10)."""
        return auto_inputs(dofs, actuators) if self.inputs == AUTO else list(self.inputs)

    def default_hparams(self) -> dict:
        return {k: getattr(self, k) for k in HPARAMS}


def check_hparams(hp: dict, where: str) -> dict:
    """The four hyperparameters with their types, or an error naming the missing or bad one."""
    missing = [k for k in HPARAMS if k not in hp]
    if missing:
        raise SettingsValueError(f"{where}: hyperparameters {hp} miss {missing}")
    out = {"lr": float(hp["lr"]), "weight_decay": float(hp["weight_decay"]),
           "neurons": int(hp["neurons"]), "keys": int(hp["keys"])}
    if not (out["lr"] > 0 and out["weight_decay"] >= 0 and out["neurons"] >= 1 and out["keys"] >= 1):
        raise SettingsValueError(f"{where}: impossible hyperparameters {out}")
    return out


@dataclass(frozen=True)
class SimulationTraining:
    """Training for simulation (beyond the paper): after the one-step epochs, multiple shooting on
    short rollouts from data-initialised windows, the horizon growing from ``horizon_start`` to
    ``horizon`` steps over the ``epochs`` (a curriculum). ``mode`` dof: each DOF's model fed back
    its own predictions, the other inputs from the data; ensemble: the DOFs' models fed back
    together (the attitude angles among the inputs integrated from them), i.e. the identified
    simulator itself; none: one-step training only (the paper's)."""

    mode: Literal["none", "dof", "ensemble"]
    epochs: int
    horizon: int
    horizon_start: int
    stride: int
    batch_size: int
    lr_factor: float
    patience: int

    def check(self) -> None:
        if self.mode == "none":
            return
        if self.epochs < 1 or self.horizon < 1 or not 1 <= self.horizon_start <= self.horizon:
            raise SettingsValueError(
                f"train.simulation: need epochs >= 1 and 1 <= horizon_start <= horizon, got "
                f"epochs={self.epochs}, horizon_start={self.horizon_start}, horizon={self.horizon}")
        if self.stride < 1 or self.batch_size < 1 or self.lr_factor <= 0 or self.patience < 1:
            raise SettingsValueError("train.simulation: stride, batch_size, patience must be >= 1 "
                                     "and lr_factor > 0")

    def horizon_at(self, epoch: int) -> int:
        """The curriculum: linear from horizon_start (epoch 0) to horizon (last epoch)."""
        if self.epochs <= 1:
            return self.horizon
        f = min(max(epoch, 0), self.epochs - 1) / (self.epochs - 1)
        return int(round(self.horizon_start + f * (self.horizon - self.horizon_start)))


@dataclass(frozen=True)
class Selection:
    """Which epoch's weights each model keeps (``train.select``). ``one_step``: the lowest one-step
    early-stopping loss (the paper's early stopping); ``rollout``: the lowest error of
    ``horizon``-step rollouts of the DOF's model fed back its own predictions (the other inputs
    from the data) over the early-stopping tails, one segment every ``stride`` samples. The
    training loss is the one-step loss either way."""

    kind: Literal["one_step", "rollout"]
    horizon: int
    stride: int

    def check(self) -> None:  # kind: checked against the Literal when the config is read
        if self.horizon < 1 or self.stride < 1:
            raise SettingsValueError(f"train.select: horizon and stride must be >= 1, got "
                                     f"horizon={self.horizon}, stride={self.stride}")


@dataclass(frozen=True)
class SVRSettings:
    max_samples: int
    C: float
    epsilon: float


@dataclass(frozen=True)
class RFSettings:
    n_estimators: int
    max_depth: int | None
    min_samples_leaf: int
    max_samples: float | None


@dataclass(frozen=True)
class RidgeSettings:
    alpha: float


@dataclass(frozen=True)
class RegistrySettings:
    register: bool
    alias: str


@dataclass(frozen=True)
class HybridSettings:
    """``train.hybrid``: the grey box (``auvid.models.hybrid``): the backbone's terms where the
    vessel has none, and how the residual networks are trained.

    Args:
        backbone: manoeuvring-model settings (terms per DOF, ridge, derivative half-width,
            minimum speed; ``auvid.vehicle.vessel.ManeuveringSettings``) for a vessel of the
            ``fossen6dof`` family; a ``maneuvering`` vessel uses its own.
        epochs: one-step epochs of the residual networks.
        horizons: truncation lengths (steps) of the simulation training swept; 0 is the one-step
            training alone. The one with the lowest free-running error on the early-stopping
            tails is kept.
        simulation_epochs: epochs of each simulation training.
        stride: one rollout segment every ``max(stride, horizon / 2)`` samples (a longer
            horizon costs as much per epoch as a short one).
        batch_size: segments per batch of the simulation training.
        lr_factor: its learning rate is conf/model's ``lr`` x this.
        residual_bound: each residual is clipped at this x the largest one of the fit samples.
    """

    backbone: ManeuveringSettings
    epochs: int
    horizons: tuple[int, ...]
    simulation_epochs: int
    stride: int
    batch_size: int
    lr_factor: float
    residual_bound: float

    def check(self) -> None:
        if self.epochs < 1 or self.simulation_epochs < 1 or self.stride < 1 or self.batch_size < 1:
            raise SettingsValueError("train.hybrid: epochs, simulation_epochs, stride and "
                                     "batch_size must be >= 1")
        if not self.horizons or any(h < 0 for h in self.horizons):
            raise SettingsValueError(f"train.hybrid.horizons={list(self.horizons)}: list steps "
                                     ">= 0 (0: one-step training only)")
        if not self.lr_factor > 0 or not self.residual_bound > 0:
            raise SettingsValueError("train.hybrid: lr_factor and residual_bound must be > 0")


@dataclass(frozen=True)
class TrainSettings:
    """``conf/train``: what is trained, on which samples, for how long, on how many seeds."""

    dofs: tuple[str, ...]
    seeds: tuple[int, ...]
    epochs: int
    patience: int
    window_stride: int
    batch_size: int
    early_stopping_fraction: float
    envelope_margin: float
    num_threads: int
    select: Selection
    simulation: SimulationTraining
    mirror: tuple[Literal["dtcn", "dbo-dtcn"], ...]  # methods also trained on mirror images
    baselines: tuple[str, ...]
    peers: tuple[str, ...]  # the field's methods beside the paper's: hybrid, sindy, subnet
    history: int
    svr: SVRSettings
    rf: RFSettings
    arx: RidgeSettings
    mechanistic: RidgeSettings
    hybrid: HybridSettings
    sindy: SindySettings
    subnet: SubnetSettings
    registry: RegistrySettings

    def check(self) -> None:
        if not self.seeds:
            raise SettingsValueError("train.seeds must list at least one seed")
        if len(set(self.seeds)) != len(self.seeds):
            raise SettingsValueError(f"train.seeds {list(self.seeds)} repeats a seed")
        if self.epochs < 1 or self.patience < 1 or self.batch_size < 1 or self.window_stride < 1:
            raise SettingsValueError("train.epochs, patience, batch_size and window_stride must be >= 1")
        if not 0.0 < self.early_stopping_fraction < 0.9:
            raise SettingsValueError(f"train.early_stopping_fraction={self.early_stopping_fraction} "
                                     "must be in (0, 0.9)")
        if self.num_threads < 1 or self.history < 1:
            raise SettingsValueError("train.num_threads and train.history must be >= 1")
        unknown = [b for b in self.baselines if b not in BASELINES]
        if unknown:
            raise SettingsValueError(f"train.baselines: unknown {unknown}; choose from {list(BASELINES)}")
        unknown = [b for b in self.peers if b not in PEERS]
        if unknown:
            raise SettingsValueError(f"train.peers: unknown {unknown}; choose from {list(PEERS)}")
        self.hybrid.check()


BASELINES = ("persistence", "arx", "svr", "rf", "mechanistic")
PEERS = ("hybrid", "sindy", "subnet")
