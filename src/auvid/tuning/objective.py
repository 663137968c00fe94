"""The DTCN tuning objective: a round's trials trained as stacked networks and scored.

Trials of the same replicate seed share the data order and the initial-weights seed (common
random numbers: two trials differ by their hyperparameters only) and are trained ``stack`` at a
time as one network (``auvid.models.training.fit``), in order of GRU size (``neurons``, then
trial order), so that each stack pads its GRUs to a similar largest size. Scores come from the
training tests, never from the validation manoeuvres (``ObjectiveSettings``): ``one_step`` and
``multi_step`` on the early-stopping tails, ``free_run`` on the held-out training tests
(``tune.objective.holdout``, which the trials are trained without; the tails when there are none).
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from auvid.tuning.hpo import RUNG_VALUES, STOPPED_AT
from auvid.tuning.runner import Task


def multi_step_scores(models: list, dofs: list[str], data, horizon: int | None,
                      stride: int, max_steps: int | None = None) -> np.ndarray:
    """Per model: RMSE of ``horizon``-step self-fed rollouts of its DOF (the other inputs from the
    data) over the early-stopping segments, divided by the RMSE of holding the last value
    (persistence). ``horizon`` None: one rollout per segment of ``data``'s held-out tests (whole,
    or their first ``max_steps`` steps) if it has any, else over each training test's
    early-stopping tail."""
    import torch

    from auvid.models.rollout import RolloutPlan
    from auvid.models.stack import StackedDTCN

    plan = RolloutPlan.build("dof", dofs, data.inputs, data.dofs, data.scaler, data.target,
                             data.dt)
    if horizon is None:
        seg, lengths = data.holdout_segments() if data.holdout else data.es_tails()
        if max_steps is not None:
            lengths = np.minimum(lengths, int(max_steps))
        horizon = int(lengths.max())
        seg = seg[:, :data.window + horizon]
        valid = torch.as_tensor(np.arange(horizon)[None, :] < lengths[:, None])[:, None, :]
    else:
        seg = data.segments(horizon, stride)[1]
        valid = None
    seg = torch.as_tensor(seg)
    net = StackedDTCN(models).eval()
    with torch.no_grad():
        pred = plan.run(net, seg, data.window, horizon)
    target = plan.targets(seg, data.window, horizon)
    hold = plan.persistence(seg, data.window, horizon)
    if valid is None:
        valid = torch.ones_like(target, dtype=torch.bool)
    valid = valid.expand_as(target)
    n = valid.sum(dim=(0, 2)).clamp_min(1)
    sq = lambda a: torch.where(valid, (a - target) ** 2, 0.0).sum(dim=(0, 2)) / n  # noqa: E731
    err, ref = torch.sqrt(sq(pred)), torch.sqrt(sq(hold))
    score = (err / ref.clamp_min(1e-12)).numpy().astype(float)
    return np.where(np.isfinite(score), score, np.inf)


def rung_step(k: int, reduction: int) -> int:
    """The step at which rung ``k``'s score is reported: Optuna's ``SuccessiveHalvingPruner`` with
    ``min_resource=1`` checks rung k's promotion at step ``reduction ** k``."""
    return int(reduction) ** int(k)


class DTCNObjective:
    """``objective(tasks) -> values``: one value per task (an exception for a failed trial, an
    ``optuna.TrialPruned`` for one the schedule stopped).

    Args:
        data, fit_settings: the first (or only) rung's training windows and budget.
        model: the model settings (``ModelSettings``).
        objective: what a trained model is scored by (``ObjectiveSettings``).
        stack: trials trained together as one stacked network, at most.
        rungs: a successive-halving schedule instead: ``(data, fit_settings)`` per rung, lowest
            first (``data``/``fit_settings`` unused then). The round's trials all train at rung 0;
            after each rung Optuna's ``SuccessiveHalvingPruner`` (``reduction``, bootstrap 0)
            decides, trial by trial in study and trial-number order, which go on; the others are
            PRUNED with their last rung's score as their value. A trial that goes on trains
            afresh at the next rung's budget (nothing in an epoch depends on how many follow, so
            that costs the lower rung's epochs again and changes no score). A trial that reaches
            the last rung completes with that rung's score. Each rung's score is reported at step
            ``rung_step(k, reduction)`` and listed in the trial's ``rung_values`` user attr.

    References:
        Li et al., "Hyperband: a novel bandit-based approach to hyperparameter optimization",
        JMLR 18 (2018); the measured costs and rank correlations of the rungs:
        docs/experiments.md ("Do the hyperparameters matter next to the seed?").
    """

    def __init__(self, data, model, fit_settings, objective, stack: int,
                 rungs: list | None = None, reduction: int = 4):
        self.model, self.objective, self.stack = model, objective, int(stack)
        self.rungs = list(rungs) if rungs else [(data, fit_settings)]
        self.reduction = int(reduction)
        self.data, self.fit_settings = self.rungs[0]

    def __call__(self, tasks: list[Task]) -> list:
        import optuna

        out: list = [None] * len(tasks)
        alive = list(range(len(tasks)))
        pruner = optuna.pruners.SuccessiveHalvingPruner(
            min_resource=1, reduction_factor=self.reduction, min_early_stopping_rate=0,
            bootstrap_count=0)
        last = len(self.rungs) - 1
        for k in range(len(self.rungs)):
            scored = self.score([(tasks[i].handle.dof, int(tasks[i].handle.seed), tasks[i].params)
                                 for i in alive], rung=k)
            going_on = []
            for i, (value, info) in zip(alive, scored, strict=True):
                trial = tasks[i].trial
                for key, v in info.items():
                    trial.set_user_attr(key if last == 0 else f"rung{k}.{key}", v)
                if last == 0 or isinstance(value, BaseException):
                    out[i] = value
                    continue
                values = list(trial.user_attrs.get(RUNG_VALUES, [])) + [value]
                trial.set_user_attr(RUNG_VALUES, values)
                for key in ("epochs", "one_step_rmse"):  # the trial's facts: its last rung's
                    trial.set_user_attr(key, info[key])
                if k == last:
                    out[i] = value
                    continue
                trial.report(value, step=rung_step(k, self.reduction))
                going_on.append(i)
            alive = []
            # promotion in a fixed order (as the round is told): the same trials go on, run after run
            for i in sorted(going_on, key=lambda i: (tasks[i].handle.study.study_name,
                                                     tasks[i].number)):
                study, trial = tasks[i].handle.study, tasks[i].trial
                if pruner.prune(study, study._storage.get_trial(trial._trial_id)):
                    trial.set_user_attr(STOPPED_AT, k)
                    out[i] = optuna.TrialPruned(f"stopped after rung {k}")
                else:
                    alive.append(i)
            alive.sort()
        return out

    def score(self, items: list[tuple[str, int, dict]], rung: int = -1) -> list[tuple[object, dict]]:
        """``(dof, seed, hyperparameters)`` -> (value or exception, trial facts) each, trained and
        scored at ``rung`` (default: the last, the budget the schedule ends at)."""
        from dataclasses import replace

        from auvid.models.training import ModelSpec, fit, stacks_by_gru_size

        data, fit_settings = self.rungs[rung]
        out: list = [None] * len(items)
        by_seed: dict[int, list[int]] = defaultdict(list)
        for i, (_, seed, _) in enumerate(items):
            by_seed[seed].append(i)
        for seed, idx in sorted(by_seed.items()):
            for stacked in stacks_by_gru_size([items[i][2] for i in idx], self.stack):
                chunk = [idx[j] for j in stacked]
                specs = [ModelSpec(items[i][0], items[i][2], seed) for i in chunk]
                try:
                    results = fit(specs, data, self.model, replace(fit_settings, seed=seed))
                except Exception as exc:  # the whole stack failed: every trial of it fails
                    for i in chunk:
                        out[i] = (exc, {})
                    continue
                values = objective_values(results, data, self.objective)
                for i, r, v in zip(chunk, results, values, strict=True):
                    info = {"epochs": int(r.epochs), "one_step_rmse": float(r.val_rmse)}
                    out[i] = (FloatingPointError("training diverged (NaN/inf loss)")
                              if r.diverged else float(v), info)
        return out


def objective_values(results, data, objective) -> list[float]:
    """The tuning objective of each ``auvid.models.training.FitResult`` (NaN where the training
    diverged): its one-step RMSE, or the multi-step / free-run score of ``multi_step_scores``."""
    o = objective
    if o.kind == "one_step":
        return [r.val_rmse for r in results]
    ok = [i for i, r in enumerate(results) if not r.diverged]
    values = [float("nan")] * len(results)
    if ok:
        free = o.kind == "free_run"
        scores = multi_step_scores([results[i].model for i in ok], [results[i].dof for i in ok],
                                   data, None if free else o.horizon, o.stride,
                                   max_steps=o.horizon if free else None)
        for i, s in zip(ok, scores, strict=True):
            values[i] = float(s)
    return values
