"""Typed settings of the tune stage (``conf/tune/``). Import-light: no optuna or torch here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from auvid.models.settings import HPARAMS, SettingsValueError

SAMPLERS = ("dbo", "dbo-centroid", "tpe", "cmaes", "random", "gp", "qmc")
OBJECTIVES = ("one_step", "multi_step", "free_run")


@dataclass(frozen=True)
class SpaceEntry:
    """One hyperparameter's range (the paper's box, Sec. 5.1)."""

    low: float
    high: float
    log: bool
    int: bool


@dataclass(frozen=True)
class ObjectiveSettings:
    """What a trial is scored by, on the early-stopping tails of the training tests.

    ``one_step``: the one-step RMSE of the training target (the paper's cost function, Sec. 5.1).
    ``multi_step``: the RMSE of ``horizon``-step rollouts of the DOF's model fed back its own
    predictions, the other inputs from the data (one segment every ``stride`` samples), divided by
    that of holding the last value (persistence): scale-free, so DOFs compare, and below 1 only
    where the model simulates better than standing still. ``free_run``: the same over one rollout
    per test from its start, at most ``horizon`` steps (``stride`` unused): of the ``holdout``
    training tests, which the trials are then trained without (generalisation to an unseen
    manoeuvre), or, with no holdout, of each training test's early-stopping tail."""

    kind: Literal["one_step", "multi_step", "free_run"]
    horizon: int
    stride: int
    holdout: tuple[str, ...]

    def check(self) -> None:
        if self.horizon < 1 or self.stride < 1:
            raise SettingsValueError("tune.objective.horizon and stride must be >= 1")
        if self.holdout and self.kind != "free_run":
            raise SettingsValueError(f"tune.objective.holdout {list(self.holdout)} needs "
                                     f"kind free_run, not {self.kind!r}")


@dataclass(frozen=True)
class RungSettings:
    """One rung of the successive-halving schedule: a trial's training budget there, ``epochs``
    on every ``window_stride``-th fit and early-stopping window (None: the train stage's
    ``train.epochs`` / ``train.window_stride``, so a last rung of two Nones is the final
    training's budget)."""

    epochs: int | None
    window_stride: int | None

    def check(self) -> None:
        for key in ("epochs", "window_stride"):
            value = getattr(self, key)
            if value is not None and value < 1:
                raise SettingsValueError(f"tune.rungs: {key}={value} must be >= 1 (or null)")


@dataclass(frozen=True)
class TuneSettings:
    dofs: tuple[str, ...]
    samplers: tuple[str, ...]
    sampler: str
    only_dof: str | None
    only_sampler: str | None
    n_trials: int
    population: int
    batch: int
    epochs: int | None
    window_stride: int
    stack: int
    rungs: tuple[RungSettings, ...]
    reduction: int
    objective: ObjectiveSettings
    storage: str | None
    heartbeat_s: float
    space: dict[str, SpaceEntry]

    def check(self) -> None:
        for s in (*self.samplers, self.sampler):
            if s not in SAMPLERS:
                raise SettingsValueError(f"tune.samplers / tune.sampler: unknown sampler {s!r}; "
                                         f"choose from {list(SAMPLERS)}")
        if self.n_trials < 1 or self.population < 1 or self.batch < 1 or self.stack < 1:
            raise SettingsValueError("tune.n_trials, population, batch and stack must be >= 1")
        if self.window_stride < 1 or (self.epochs is not None and self.epochs < 1):
            raise SettingsValueError("tune.window_stride and tune.epochs must be >= 1")
        if self.rungs and self.reduction < 2:
            raise SettingsValueError(f"tune.reduction={self.reduction}: successive halving keeps "
                                     "1 in `reduction` trials per rung; it must be >= 2")
        for key, allowed in (("only_dof", self.dofs), ("only_sampler", self.samplers)):
            value = getattr(self, key)
            if value is not None and value not in allowed:
                raise SettingsValueError(f"tune.{key}={value!r} is not in {list(allowed)}")
        if sorted(self.space) != sorted(HPARAMS):
            raise SettingsValueError(f"tune.space must name exactly {list(HPARAMS)}, got "
                                     f"{sorted(self.space)}")
        for name, e in self.space.items():
            if not e.low < e.high:
                raise SettingsValueError(f"tune.space.{name}: low={e.low} must be below high={e.high}")

    def schedule(self, train_epochs: int, train_stride: int) -> list[tuple[int, int]]:
        """(epochs, window_stride) per rung, lowest first: ``rungs`` with their Nones resolved
        against the train stage's budget, or, without rungs, the single rung ``epochs`` (None:
        ``train_epochs``) on every ``window_stride``-th window. A rung must not cost less than
        the one below it (more epochs or as many on at least as many windows)."""
        if not self.rungs:
            return [(int(self.epochs if self.epochs is not None else train_epochs),
                     int(self.window_stride))]
        out = [(int(r.epochs if r.epochs is not None else train_epochs),
                int(r.window_stride if r.window_stride is not None else train_stride))
               for r in self.rungs]
        for k in range(1, len(out)):
            (e0, s0), (e1, s1) = out[k - 1], out[k]
            if e1 < e0 or s1 > s0 or (e1, s1) == (e0, s0):
                raise SettingsValueError(
                    f"tune.rungs[{k}] (epochs {e1}, window_stride {s1}) must train more than "
                    f"tune.rungs[{k - 1}] (epochs {e0}, window_stride {s0}): at least as many "
                    "epochs on at least as many windows, and not the same budget")
        return out

    def studies(self) -> list[tuple[str, str]]:
        """(sampler, DOF) pairs this invocation works on."""
        samplers = [self.only_sampler] if self.only_sampler else list(self.samplers)
        dofs = [self.only_dof] if self.only_dof else list(self.dofs)
        return [(s, d) for s in samplers for d in dofs]
