"""Typed settings of the tune stage (``conf/tune/``). Import-light: no optuna or torch here."""

from __future__ import annotations

from typing import Literal

from auvid.models.settings import HPARAMS, SettingsValueError
from auvid.settings import Count, Float, Int, settings

SAMPLERS = ("dbo", "dbo-centroid", "tpe", "cmaes", "random", "gp", "qmc")
OBJECTIVES = ("one_step", "multi_step", "free_run")


@settings
class SpaceEntry:
    """One hyperparameter's range (the paper's box, Sec. 5.1)."""

    low: Float
    high: Float
    log: bool
    int: bool

    def check(self) -> None:
        if not self.low < self.high:
            raise ValueError(f"low={self.low} must be below high={self.high}")


@settings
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

    kind: Literal[OBJECTIVES]
    horizon: Count
    stride: Count
    holdout: tuple[str, ...]

    def check(self) -> None:
        if self.holdout and self.kind != "free_run":
            raise SettingsValueError(f"tune.objective.holdout {list(self.holdout)} needs "
                                     f"kind free_run, not {self.kind!r}")


@settings
class RungSettings:
    """One rung of the successive-halving schedule: a trial's training budget there, ``epochs``
    on every ``window_stride``-th fit and early-stopping window (None: the train stage's
    ``train.epochs`` / ``train.window_stride``, so a last rung of two Nones is the final
    training's budget)."""

    epochs: Count | None
    window_stride: Count | None


@settings
class TuneSettings:
    dofs: tuple[str, ...]
    samplers: tuple[Literal[SAMPLERS], ...]
    sampler: Literal[SAMPLERS]
    only_dof: str | None
    only_sampler: str | None
    n_trials: Count
    population: Count
    batch: Count
    epochs: Count | None
    window_stride: Count
    stack: Count
    rungs: tuple[RungSettings, ...]
    reduction: Int
    objective: ObjectiveSettings
    storage: str | None
    heartbeat_s: Float
    space: dict[str, SpaceEntry]

    def check(self) -> None:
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
