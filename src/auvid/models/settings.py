"""Typed settings of identification: the DTCN (``conf/model/``) and its training (``conf/train/``).

Import-light (no torch): ``auvid.config`` builds these when it composes the configuration, so a
wrong key or type is reported before any stage starts. Every value lives in ``conf/``; the
classes below hold no defaults for keys that ``conf/`` sets.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from auvid.data.schema import AUTO, auto_inputs
from auvid.models.peers import SindySettings, SubnetSettings
from auvid.settings import (
    Count,
    Float,
    Int,
    NonNegativeFloat,
    NonNegativeInt,
    PositiveFloat,
    SettingsError,
    settings,
)
from auvid.vehicle.vessel import ManeuveringSettings

# The four hyperparameters of Table 5 (Sec. 5.1): the names used by conf/model (untuned defaults),
# conf/tune (search space), the tuned-values file and the tables.
HPARAMS = ("lr", "weight_decay", "neurons", "keys")
TARGETS = ("increment", "next")
SIMULATION_MODES = ("none", "dof", "ensemble")
BASELINES = ("persistence", "arx", "svr", "rf", "mechanistic")
PEERS = ("hybrid", "sindy", "subnet")


class SettingsValueError(SettingsError):
    """An impossible value; the message names the key."""


@settings
class ModelSettings:
    """Table 2 architecture, the sample layout and the untuned hyperparameters (``conf/model``)."""

    inputs: tuple[str, ...] | Literal["auto"]  # auto: from the manifest's DOFs (inputs_for)
    target: Literal[TARGETS]
    target_smoothing: Count
    window: Count
    kernel_size: Count
    filters: Count
    conv_layers: Count
    blocks: Count
    dropout: Annotated[Float, Field(ge=0, lt=1)]
    lr: PositiveFloat
    weight_decay: NonNegativeFloat
    neurons: Count
    keys: Count

    def check(self) -> None:
        if self.inputs != AUTO and len(set(self.inputs)) != len(self.inputs):
            raise SettingsValueError(f"model.inputs {list(self.inputs)} lists a column twice")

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


@settings
class SimulationTraining:
    """Training for simulation (beyond the paper): after the one-step epochs, multiple shooting on
    short rollouts from data-initialised windows, the horizon growing from ``horizon_start`` to
    ``horizon`` steps over the ``epochs`` (a curriculum). ``mode`` dof: each DOF's model fed back
    its own predictions, the other inputs from the data; ensemble: the DOFs' models fed back
    together (the attitude angles among the inputs integrated from them), i.e. the identified
    simulator itself; none: one-step training only (the paper's)."""

    mode: Literal[SIMULATION_MODES]
    epochs: Int
    horizon: Int
    horizon_start: Int
    stride: Int
    batch_size: Int
    lr_factor: Float
    patience: Int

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


@settings
class Selection:
    """Which epoch's weights each model keeps (``train.select``). ``one_step``: the lowest one-step
    early-stopping loss (the paper's early stopping); ``rollout``: the lowest error of
    ``horizon``-step rollouts of the DOF's model fed back its own predictions (the other inputs
    from the data) over the early-stopping tails, one segment every ``stride`` samples. The
    training loss is the one-step loss either way."""

    kind: Literal["one_step", "rollout"]
    horizon: Count
    stride: Count


@settings
class SVRSettings:
    max_samples: Count
    C: PositiveFloat
    epsilon: NonNegativeFloat


@settings
class RFSettings:
    n_estimators: Count
    max_depth: Count | None
    min_samples_leaf: Count
    max_samples: Float | None


@settings
class RidgeSettings:
    alpha: NonNegativeFloat


@settings
class RegistrySettings:
    register: bool
    alias: str


@settings
class RefineSettings:
    """``train.hybrid.refine``: the backbone's least-squares coefficients refined by simulation
    error (``auvid.models.hybrid.refine_backbone``).

    Args:
        iterations: full-batch Adam steps on the fit segments' truncated free runs; 0 keeps the
            least-squares coefficients.
        horizon: steps of each truncated free run.
        lr: Adam's learning rate on each coefficient's relative shift.
    """

    iterations: NonNegativeInt
    horizon: Count
    lr: PositiveFloat


@settings
class HybridSettings:
    """``train.hybrid``: the grey box (``auvid.models.hybrid``): the backbone's terms where the
    vessel has none, and how the residual networks are trained.

    Args:
        backbone: manoeuvring-model settings (terms per DOF, ridge, derivative half-width,
            minimum speed; ``auvid.vehicle.vessel.ManeuveringSettings``) for a vessel of the
            ``fossen6dof`` family; a ``maneuvering`` vessel uses its own.
        refine: how the backbone's coefficients are refined by simulation error.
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
    refine: RefineSettings
    epochs: Count
    horizons: Annotated[tuple[NonNegativeInt, ...], Field(min_length=1)]  # 0: one-step only
    simulation_epochs: Count
    stride: Count
    batch_size: Count
    lr_factor: PositiveFloat
    residual_bound: PositiveFloat


@settings
class TrainSettings:
    """``conf/train``: what is trained, on which samples, for how long, on how many seeds."""

    dofs: tuple[str, ...]
    seeds: Annotated[tuple[Int, ...], Field(min_length=1)]
    epochs: Count
    patience: Count
    window_stride: Count
    batch_size: Count
    early_stopping_fraction: Annotated[Float, Field(gt=0, lt=0.9)]
    envelope_margin: Float
    num_threads: Count
    select: Selection
    simulation: SimulationTraining
    mirror: tuple[Literal["dtcn", "dbo-dtcn"], ...]  # methods also trained on mirror images
    baselines: tuple[Literal[BASELINES], ...]
    peers: tuple[Literal[PEERS], ...]  # the field's methods beside the paper's
    history: Count
    svr: SVRSettings
    rf: RFSettings
    arx: RidgeSettings
    mechanistic: RidgeSettings
    hybrid: HybridSettings
    sindy: SindySettings
    subnet: SubnetSettings
    registry: RegistrySettings

    def check(self) -> None:
        if len(set(self.seeds)) != len(self.seeds):
            raise SettingsValueError(f"train.seeds {list(self.seeds)} repeats a seed")
