"""Do the hyperparameters matter next to the seed, and which budget ranks them as the final models simulate?

    python experiments/tuning_variance.py [--study DIR] [--random 0] [--seeds 0 1 2]
        [--rungs 1 2 5 10] [--dofs u v ...] [--out reports/tables/tuning_variance.csv]
        [--fresh] [--tables-only] [-- overrides]

In the study folder DIR (conf/, data/denoised, data/truth and the tune stage's studies) it takes
per DOF the configurations a user would compare: the untuned one (conf/model), every tune study's
best (each sampler of ``tune.samplers``, each seed) and ``--random`` draws from ``tune.space``.
Each is trained once per seed of ``--seeds`` at the train stage's budget (``train.epochs`` on every
``train.window_stride``-th window, its batch size and epoch selection) on the training tests
without ``tune.objective.holdout``, and scored by the tuning objective on those held-out tests
(``tune.objective``: the free run over their first ``horizon`` steps, relative to persistence).
The rungs of a multi-fidelity schedule come from the same runs (``FitSettings.snapshots``: the
model an e-epoch training keeps), plus ``trial``, a tuning trial as the tune stage trains it
(``tune.epochs`` on every ``tune.window_stride``-th window).

For the table only, each fully trained model is also free-run on the validation manoeuvres in an
ensemble whose other DOFs are the untuned models of the same seed (``objective_rank.py``'s
``validation_score``: sqrt(1 - R2) against the truth, averaged where the DOF moves).

Written: ``--out`` (one row per DOF: ``share_config``, ``share_seed`` and the ``interval`` of the
configuration's share, ``auvid.tuning.variance.icc_shares`` on the log of the full-budget
objective, the same for the validation score, and per rung ``rho_<rung>``, the median over seeds
of Spearman's rho of the rung's objective with the validation score, and ``rho_full_<rung>``, with
the full-budget objective, and ``pick_<rung>``, the median over seeds of the validation score's
relative change from the untuned configuration to the one the rung's objective picks) and, beside it, ``<out stem>_scores.csv`` with every score. The scores are saved after each seed, and a rerun resumes from them (``--fresh``: start over;
``--tables-only``: the table from the seeds scored so far). The report
shows the table when its ``study_key`` (the tune studies' settings and dataset) is the
study's.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from objective_rank import draw, validation_score  # noqa: E402

DRAWS_SEED = 3
HPARAMS = ("lr", "weight_decay", "neurons", "keys")


def config_key(dof: str, name: str, hp) -> tuple:
    """What identifies a configuration's rows (its hyperparameters to 12 significant digits, as
    they come back from a CSV)."""
    return (dof, name) + tuple(float(f"{float(hp[k]):.12g}") for k in HPARAMS)


def configurations(t, model, handles, dof: str, n_random: int, rng) -> list[tuple[str, dict]]:
    """(name, hyperparameters) of ``dof``: untuned, each tune study's best, random draws."""
    out = [("untuned", dict(model.default_hparams()))]
    for h in handles:
        if h.dof == dof and any(tr.value is not None for tr in h.study.get_trials(deepcopy=False)):
            out.append((f"{h.sampler}-s{h.seed}", dict(h.study.best_params)))
    out += [(f"random-{i}", hp) for i, hp in enumerate(draw(t.space, n_random, rng))]
    seen, unique = set(), []
    for name, hp in out:  # two studies that found the same configuration train it once
        key = tuple(sorted(hp.items()))
        if key not in seen:
            seen.add(key)
            unique.append((name, hp))
    return unique


def fit_all(items, data, model, settings, stack: int):
    """``fit`` of every (dof, hyperparameters) at ``settings``, stacked by GRU size."""
    from auvid.models.training import ModelSpec, fit, stacks_by_gru_size

    out = [None] * len(items)
    for chunk in stacks_by_gru_size([hp for _, hp in items], stack):
        specs = [ModelSpec(items[i][0], items[i][1], settings.seed) for i in chunk]
        for i, r in zip(chunk, fit(specs, data, model, settings), strict=True):
            out[i] = r
    return out


def spearman(a, b) -> float:
    from scipy.stats import spearmanr

    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    return float(spearmanr(a[ok], b[ok]).statistic) if ok.sum() >= 3 else float("nan")


def median(values) -> float:
    """The median of the finite values (NaN when there is none)."""
    v = np.asarray(values, float)
    return float(np.median(v[np.isfinite(v)])) if np.isfinite(v).any() else float("nan")


def summary(scores, rungs: list[str], full: str, study_key: str):
    """One row per DOF from the long score table (see the module docstring)."""
    import pandas as pd

    from auvid.tuning.variance import icc_shares

    rows = []
    for dof, g in scores.groupby("dof", sort=False):
        row = {"dof": dof, "study_key": study_key}
        for what, col in (("", "objective"), ("_val", "validation")):
            wide = g[g.rung == full].pivot(index="config", columns="seed", values=col)
            wide = np.log(np.maximum(wide[np.isfinite(wide).all(axis=1)], 1e-12))  # a failed run: its config is left out
            if min(wide.shape) < 2:  # one configuration (or seed): no shares to tell
                print(f"{dof}: {wide.shape[0]} configuration(s) x {wide.shape[1]} seed(s) with "
                      f"finite {col} scores; no variance shares")
                row |= {f"share_config{what}": np.nan, f"share_seed{what}": np.nan,
                        f"interval{what}": "", f"seed_common{what}": np.nan,
                        f"interaction{what}": np.nan}
            else:
                s = icc_shares(wide.to_numpy())
                row |= {f"share_config{what}": s.share_config, f"share_seed{what}": s.share_seed,
                        f"interval{what}": s.interval, f"seed_common{what}": s.seed_common,
                        f"interaction{what}": s.interaction}
            if not what:
                row |= {"configs": wide.shape[0], "seeds": wide.shape[1]}
        for rung in rungs:
            rho, rho_full = [], []
            for _, gs in g.groupby("seed"):
                a = gs[gs.rung == rung].set_index("config")
                b = gs[gs.rung == full].set_index("config").loc[a.index]
                rho.append(spearman(a.objective, b.validation))
                rho_full.append(spearman(a.objective, b.objective))
            row[f"rho_{rung}"] = median(rho)
            row[f"rho_full_{rung}"] = median(rho_full)
        # what a pick by each rung's objective buys on validation: per seed, the validation
        # score of the configuration with the rung's best objective against the untuned one's
        for rung in rungs:
            change = []
            for _, gs in g.groupby("seed"):
                a = gs[gs.rung == rung].dropna(subset=["objective"])
                pick = float(a.loc[a.objective.idxmin()].validation)
                change.append(pick / float(gs[gs.config == "untuned"].validation.iloc[0]) - 1)
            row[f"pick_{rung}"] = median(change)
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default=".")
    ap.add_argument("--random", type=int, default=0)
    ap.add_argument("--seeds", type=int, nargs="+", default=None, help="default: train.seeds")
    ap.add_argument("--rungs", type=int, nargs="*", default=[1, 2, 5, 10],
                    help="epochs of the intermediate rungs (all windows), below train.epochs")
    ap.add_argument("--dofs", nargs="+", default=None)
    ap.add_argument("--out", default=None, help="default: <paths.tables>/tuning_variance.csv")
    ap.add_argument("--fresh", action="store_true", help="ignore the seeds already scored")
    ap.add_argument("--tables-only", action="store_true",
                    help="write the table from the seeds already scored, train nothing")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    import pandas as pd
    import torch

    from auvid import progress
    from auvid.config import compose
    from auvid.data.schema import read_dataset
    from auvid.evaluation.accuracy import moving_dofs
    from auvid.models.training import FitSettings, prepare
    from auvid.tuning.matrix import dtcn_objective, open_studies, tune_job
    from auvid.tuning.objective import objective_values

    os.chdir(args.study)
    progress.configure(verbosity="quiet")
    cfg = compose(args.overrides)
    job = tune_job(cfg)
    t, model, train, folder = job.tune, job.model, job.train, job.data_folder
    torch.set_num_threads(train.num_threads)
    handles = open_studies(job)
    study_key = handles[0].study.study_name.rsplit("-", 1)[-1]  # settings and dataset (matrix)
    seeds = list(args.seeds if args.seeds is not None else train.seeds)
    dofs = [d for d in (args.dofs or t.dofs)]
    full = f"e{train.epochs}"
    snaps = tuple(e for e in sorted(set(args.rungs)) if 0 < e < train.epochs)
    rungs = ["trial"] + [f"e{e}" for e in snaps] + [full]
    out = Path(args.out or Path(cfg.paths.tables) / "tuning_variance.csv")

    trial = dtcn_objective(t, model, train, folder)  # the tune stage's data and trial budget
    data = prepare(folder, model, train, holdout=t.objective.holdout)
    none = replace(train.simulation, mode="none")
    _, tables = read_dataset(cfg.paths.denoised, split="validation")
    truth = read_dataset(cfg.paths.truth, split="validation")[1]
    moves = moving_dofs(truth, data.dofs)
    # the draws of DOF i come from one stream: a run with fewer or more --random draws shares the
    # first ones (the seed is arbitrary and fixed)
    configs = {d: configurations(t, model, handles, d, args.random,
                                 np.random.default_rng([DRAWS_SEED, i]))
               for i, d in enumerate(dofs)}
    items = [(d, name, hp) for d in dofs for name, hp in configs[d]]
    print(f"{len(items)} configurations ({', '.join(f'{d} {len(configs[d])}' for d in dofs)}) x "
          f"{len(seeds)} seeds; rungs {rungs}: {full} = train.epochs on every "
          f"{train.window_stride}th window ({len(data.x_fit)} windows), trial = {t.epochs} epoch(s) "
          f"on every {t.window_stride}th; scored on {list(t.objective.holdout)}", flush=True)
    scores_path = out.with_name(out.stem + "_scores.csv")
    rows, start = [], time.perf_counter()
    if scores_path.is_file() and not args.fresh:  # resume: keep the seeds already scored
        done = pd.read_csv(scores_path)
        wanted = {config_key(d, n, hp) for d, n, hp in items}
        done = done[(done.study_key.astype(str) == study_key) & done.seed.isin(seeds)
                    & np.array([config_key(r.dof, r.config, r._asdict()) in wanted
                                for r in done.itertuples()], bool)]
        kept = [s for s in seeds if len(done[done.seed == s]) == len(items) * len(rungs)]
        rows = done[done.seed.isin(kept)].to_dict("records")
        if kept:
            print(f"resuming {scores_path}: seeds {kept} already scored (--fresh to redo)")
        seeds = [s for s in seeds if s not in kept]
    if args.tables_only:  # the table from the seeds scored so far, no training
        print(f"--tables-only: the seeds scored so far; not run: {seeds}")
        seeds = []
    for seed in seeds:
        fs = replace(FitSettings.from_train(train, seed, simulation=none), snapshots=snaps)
        results = fit_all([(d, hp) for d, _, hp in items], data, model, fs, t.stack)
        trials = trial.score([(d, seed, hp) for d, _, hp in items])
        per_rung = {full: objective_values(results, data, t.objective)}
        for e in snaps:
            at = [replace(r, model=r.snapshots[e]) for r in results]
            per_rung[f"e{e}"] = objective_values(at, data, t.objective)
        per_rung["trial"] = [v if isinstance(v, float) else float("nan") for v, _ in trials]
        partners = {d: (r.model, data.scaler) for (d, name, _), r in zip(items, results, strict=True)
                    if name == "untuned"}
        missing = [d for d in data.dofs if d not in partners]
        if missing:  # DOFs not studied: their untuned models at the same budget, as partners
            extra = fit_all([(d, dict(model.default_hparams())) for d in missing], data, model,
                            replace(fs, snapshots=()), t.stack)
            partners |= {d: (r.model, data.scaler) for d, r in zip(missing, extra, strict=True)}
        for i, ((d, name, hp), r) in enumerate(zip(items, results, strict=True)):
            val = float("nan") if r.diverged else validation_score(
                partners | {d: (r.model, data.scaler)}, d, data, data.envelope, tables, truth,
                moves)
            for rung in rungs:
                rows.append({"study_key": study_key, "dof": d, "config": name, "seed": seed,
                             "rung": rung,
                             "objective": per_rung[rung][i],
                             "validation": val, **hp})  # the full-budget model's, every rung
        out.parent.mkdir(parents=True, exist_ok=True)
        pd.DataFrame(rows).to_csv(scores_path, index=False)  # nothing computed is lost
        print(f"seed {seed}: {len(items)} models trained and scored, "
              f"{time.perf_counter() - start:.0f} s", flush=True)
    scores = pd.DataFrame(rows)
    table = summary(scores, rungs, full, study_key)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    scores.to_csv(scores_path, index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 40):
        print(table.drop(columns=["study_key"]).round(3).to_string(index=False))
    print(f"wrote {out} and {scores_path} "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
