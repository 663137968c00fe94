"""Does a tuning objective see model quality? Rank correlation with free-running validation accuracy.

    python experiments/objective_rank.py [--study DIR] [--configs 24] [--seed 0] [--full]
                                         [--full-val] [--caps 100 400] [--trial-batch 16]
                                         [-- overrides]

In the study folder DIR (conf/, data/denoised, data/truth) it draws ``--configs`` random
hyperparameter sets per DOF from ``tune.space`` (what a random-sampler study's trials are), trains
each one as a tuning trial does (``tune.epochs`` on every ``tune.window_stride``-th window, stacked)
and scores it by the objectives of ``auvid.tuning.objective`` (one-step RMSE; multi-step
rollout error relative to persistence; the same over each test's whole early-stopping tail). Its free-running validation score is measured by putting
the trial's model into an ensemble with the untuned models of the other DOFs (trained as ``auvid
train`` trains them, at full budget; each model scaled as the data it was trained on, ``Members``)
and free-running the validation manoeuvres: sqrt(1 - R2) against the clean truth, averaged
over the manoeuvres where the DOF moves (a run the plant stopped scores 10). The validation
manoeuvres never enter an objective. Printed per DOF: Spearman's rho of each objective with that
score (positive: the objective ranks models as the simulation does), and with ``--full`` the rho
between the tuning-fidelity objective and the same objective after a full training (train.epochs
on every train.window_stride-th window: does the cheap trial rank configurations the same way).
With ``--full-val`` each configuration is also trained at full budget and free-run on the
validation manoeuvres (with the same partners): the rho of each trial-fidelity objective with
that score says whether a cheap trial ranks configurations as the final models will simulate.
``--caps`` adds the free-run objective capped at each of these step counts (same trial models);
``--trial-batch`` sets a trial's minibatch size (the full-budget models keep train.batch_size).
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

import numpy as np

STOPPED = 10.0


def draw(space: dict, n: int, rng: np.random.Generator) -> list[dict]:
    out = []
    for _ in range(n):
        hp = {}
        for name, e in space.items():
            lo, hi = (np.log(e.low), np.log(e.high)) if e.log else (e.low, e.high)
            v = rng.uniform(lo, hi)
            v = float(np.exp(v)) if e.log else float(v)
            hp[name] = int(round(v)) if e.int else v
        out.append(hp)
    return out


class Members:
    """One ensemble of DTCNs trained on differently prepared data: ``members`` {dof: (model,
    scaler)}, each model run with the scaler it was trained with (a trial's data leaves the
    held-out tests out and strides the windows, so its scaler is not the full data's), the models
    that share a scaler stacked."""

    def __init__(self, members: dict, dofs: list[str], target: str):
        from auvid.models.baselines import DTCNPredictor
        from auvid.models.features import Scaler

        self.dofs, groups = list(dofs), {}
        for d in self.dofs:
            groups.setdefault(id(members[d][1]), []).append(d)
        self.parts = []
        for names in groups.values():
            sc = members[names[0]][1]
            idx = [self.dofs.index(d) for d in names]
            one = Scaler(sc.x_mean, sc.x_std, sc.y_mean[idx], sc.y_std[idx])
            self.parts.append((idx, DTCNPredictor("m", [members[d][0] for d in names], names, one,
                                                  target)))

    def predict(self, x, state, rudders) -> np.ndarray:
        out = np.empty((len(x), len(self.dofs)))
        for idx, p in self.parts:
            out[:, idx] = p.predict(x, state, rudders)
        return out


def validation_score(members: dict, dof: str, data, envelope, tables, truth, moves) -> float:
    """sqrt(1 - R2) of ``dof``'s free run against the truth, averaged over the validation
    manoeuvres where it moves; ``members`` as ``Members``."""
    from auvid.evaluation import accuracy

    pred = Members(members, data.dofs, data.target)
    meta = {"inputs": data.inputs, "dofs": data.dofs, "window": data.window, "dt": data.dt}
    preds = accuracy.predict_all({("m", 0): (pred, envelope)}, meta, tables, ["free-running"])
    acc = accuracy.accuracy_table(preds, truth, data.dofs, data.window, "truth")
    acc = acc[(acc.dof == dof) & acc.test.isin([t for t in tables if moves[(t, dof)]])]
    s = np.where(acc["complete"], np.sqrt(np.clip(1 - acc["r2"], 0, None)), STOPPED)
    return float(np.mean(np.minimum(s, STOPPED)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=".")
    ap.add_argument("--configs", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dofs", nargs="+", default=None)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--multi-horizon", type=int, default=25)
    ap.add_argument("--full-val", action="store_true")
    ap.add_argument("--caps", nargs="*", type=int, default=[])
    ap.add_argument("--trial-batch", type=int, default=None)
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    import torch
    from scipy.stats import spearmanr

    from auvid.config import compose
    from auvid.data.schema import read_dataset
    from auvid.evaluation.accuracy import moving_dofs
    from auvid.models.training import FitSettings, ModelSpec, fit, prepare
    from auvid.tuning.matrix import tune_job
    from auvid.tuning.objective import multi_step_scores

    os.chdir(args.study)
    cfg = compose(args.overrides)
    job = tune_job(cfg)
    t, model, train = job.tune, job.model, job.train
    torch.set_num_threads(train.num_threads)
    _, tables = read_dataset(cfg.paths.denoised, split="validation")
    truth = read_dataset(cfg.paths.truth, split="validation")[1]
    data = prepare(cfg.paths.denoised, model, replace(train, window_stride=t.window_stride),
                   holdout=t.objective.holdout)
    moves = moving_dofs(truth, data.dofs)
    none = replace(train.simulation, mode="none")
    fs = FitSettings.from_train(train, args.seed, epochs=t.epochs, simulation=none)
    if args.trial_batch is not None:  # a trial's minibatch size (the final models keep train.batch_size)
        fs = replace(fs, batch_size=args.trial_batch)
    s = t.objective.stride
    # multi_step: --horizon-step rollouts; free_run: capped at tune.objective.horizon when the
    # composed objective is free_run (as the tune stage does), else each test whole
    h = args.multi_horizon
    cap = t.objective.horizon if t.objective.kind == "free_run" else None
    start = time.perf_counter()
    # the other DOFs of the validation ensemble: the untuned models fully trained (as `auvid
    # train` trains them), so that the score measures the trial's DOF, not its partners
    full_data = prepare(cfg.paths.denoised, model, train)
    final = FitSettings.from_train(train, args.seed, simulation=none)  # as `auvid train` fits
    partners = fit([ModelSpec(d, model.default_hparams(), args.seed) for d in data.dofs],
                   full_data, model, final)
    ref = {r.dof: (r.model, full_data.scaler) for r in partners}
    rng = np.random.default_rng(args.seed)
    dofs = args.dofs or data.dofs
    print(f"{args.configs} random configurations per DOF, seed {args.seed}, trial budget "
          f"{fs.epochs} epochs on {len(data.x_fit)} windows, batch {fs.batch_size}; multi-step "
          f"horizon {h}, stride {s}; "
          f"free run {'capped at ' + str(cap) if cap else 'whole'} on "
          f"{list(data.holdout) or 'the early-stopping tails'}")
    print(f"{'dof':4s} {'rho(one_step, val)':>19s} {'rho(multi_step, val)':>21s} "
          f"{'rho(free_run, val)':>19s}"
          f"{'  rho(multi_step, full-fidelity multi_step)' if args.full else ''}  best val score "
          "by: one_step / multi_step / free_run / oracle")
    for d in dofs:
        cfgs = draw(t.space, args.configs, rng)
        results = []
        for c in range(0, len(cfgs), t.stack):
            specs = [ModelSpec(d, hp, args.seed) for hp in cfgs[c:c + t.stack]]
            results += fit(specs, data, model, fs)
        ok = [i for i, r in enumerate(results) if not r.diverged]
        one = np.array([results[i].val_rmse for i in ok])
        trials = [results[i].model for i in ok]
        multi = multi_step_scores(trials, [d] * len(ok), data, h, s)
        # free_run: whole held-out training tests (tune.objective.holdout) or the tails
        tail = multi_step_scores(trials, [d] * len(ok), data, None, s, max_steps=cap)
        val = np.array([validation_score(ref | {d: (m, data.scaler)}, d, data,
                                         full_data.envelope, tables, truth, moves) for m in trials])
        line = (f"{d:4s} {spearmanr(one, val).statistic:19.2f} "
                f"{spearmanr(multi, val).statistic:21.2f} {spearmanr(tail, val).statistic:19.2f}")
        capped = {c: tail if c == cap else multi_step_scores(
            trials, [d] * len(ok), data, None, s, max_steps=c)
            for c in args.caps}  # a cap equal to the objective's own is its score already
        for c, sc in capped.items():
            line += f"  rho(free_run {c}, val) {spearmanr(sc, val).statistic:.2f}"
        full = fit([ModelSpec(d, cfgs[i], args.seed) for i in ok], full_data, model, final) \
            if args.full or args.full_val else None
        if args.full_val:
            fval = np.array([validation_score(ref | {d: (r.model, full_data.scaler)}, d, data,
                                              full_data.envelope, tables, truth, moves)
                             for r in full])
            line += (f"  | full-budget val: rho with one_step {spearmanr(one, fval).statistic:.2f}, "
                     f"multi_step {spearmanr(multi, fval).statistic:.2f}, free_run "
                     f"{spearmanr(tail, fval).statistic:.2f}")
            line += "".join(f", free_run {c} {spearmanr(sc, fval).statistic:.2f}"
                            for c, sc in capped.items())
            line += (f", trial val {spearmanr(val, fval).statistic:.2f}; best full val by "
                     f"free_run {fval[np.argmin(tail)]:.3f}, oracle {fval.min():.3f}, "
                     f"median {np.median(fval):.3f}")
        if args.full:
            fm = multi_step_scores([r.model for r in full], [d] * len(full), full_data, h, s)
            line += f"  {spearmanr(multi, fm).statistic:41.2f}"
        line += (f"  {val[np.argmin(one)]:.3f} / {val[np.argmin(multi)]:.3f} / "
                 f"{val[np.argmin(tail)]:.3f} / {val.min():.3f}"
                 f"  ({len(ok)} of {len(cfgs)} trained, {time.perf_counter() - start:.0f} s)")
        print(line, flush=True)


if __name__ == "__main__":
    main()
