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


class DTCNObjective:
    """``objective(tasks) -> values``: one value per task (an exception for a failed trial)."""

    def __init__(self, data, model, fit_settings, objective, stack: int):
        self.data, self.model, self.fit_settings = data, model, fit_settings
        self.objective, self.stack = objective, int(stack)

    def __call__(self, tasks: list[Task]) -> list:
        scored = self.score([(t.handle.dof, int(t.handle.seed), t.params) for t in tasks])
        out = []
        for t, (value, info) in zip(tasks, scored, strict=True):
            for k, v in info.items():
                t.trial.set_user_attr(k, v)
            out.append(value)
        return out

    def score(self, items: list[tuple[str, int, dict]]) -> list[tuple[object, dict]]:
        """``(dof, seed, hyperparameters)`` -> (value or exception, trial facts) each."""
        from dataclasses import replace

        from auvid.models.training import ModelSpec, fit, stacks_by_gru_size

        out: list = [None] * len(items)
        by_seed: dict[int, list[int]] = defaultdict(list)
        for i, (_, seed, _) in enumerate(items):
            by_seed[seed].append(i)
        for seed, idx in sorted(by_seed.items()):
            for stacked in stacks_by_gru_size([items[i][2] for i in idx], self.stack):
                chunk = [idx[j] for j in stacked]
                specs = [ModelSpec(items[i][0], items[i][2], seed) for i in chunk]
                try:
                    results = fit(specs, self.data, self.model, replace(self.fit_settings, seed=seed))
                except Exception as exc:  # the whole stack failed: every trial of it fails
                    for i in chunk:
                        out[i] = (exc, {})
                    continue
                values = self._score(results)
                for i, r, v in zip(chunk, results, values, strict=True):
                    info = {"epochs": int(r.epochs), "one_step_rmse": float(r.val_rmse)}
                    out[i] = (FloatingPointError("training diverged (NaN/inf loss)")
                              if r.diverged else float(v), info)
        return out

    def _score(self, results) -> list[float]:
        return objective_values(results, self.data, self.objective)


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
