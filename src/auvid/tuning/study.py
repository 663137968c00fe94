"""The tuning matrix: one Optuna study per (sampler, DOF, replicate seed), run and collected.

``open_handles`` opens (or resumes) the studies; ``tune`` runs them in rounds (``runner``) with
an objective (``DTCNObjective`` by default); ``collect`` turns the storage into Table 5, the
sampler comparison (per study, per (sampler, DOF) over the seeds, and a rank test across
samplers) and the tuned hyperparameters per seed. No MLflow here: the stage passes a ``log``
object (``auvid.tracking.TuningLog``) that receives the studies and their trials.
"""

from __future__ import annotations

import hashlib
import json
import math
import zlib
from dataclasses import asdict
from pathlib import Path

import numpy as np

from auvid.models.settings import HPARAMS
from auvid.tuning.hpo import RUNG_VALUES
from auvid.tuning.runner import StudyHandle
from auvid.tuning.settings import TuneSettings


def config_key(parts: dict) -> str:
    """Hash of everything a trial's value depends on: a changed setting starts fresh studies
    (``n_trials`` is left out on purpose: a larger budget continues the same studies)."""
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:8]


def key_parts(tune: TuneSettings, model, train, data_hash: str) -> dict:
    return {"space": {k: asdict(v) for k, v in tune.space.items()}, "population": tune.population,
            "batch": tune.batch, "epochs": tune.epochs, "window_stride": tune.window_stride,
            "objective": asdict(tune.objective), "model": asdict(model),
            "train": {k: getattr(train, k) for k in ("batch_size", "patience",
                                                     "early_stopping_fraction", "epochs", "dofs",
                                                     "envelope_margin")},
            "data": data_hash} | (
        # a schedule changes every trial's value; without one the key stays what it was
        {"rungs": tune.schedule(train.epochs, train.window_stride), "reduction": tune.reduction}
        if tune.rungs else {})


def study_name(prefix: str, sampler: str, dof: str, seed: int, key: str) -> str:
    return f"{prefix}-tune-{dof}-{sampler}-s{seed}-{key}"


def sampler_seed(seed: int, dof: str) -> int:
    """One seed per (replicate, DOF), the same for every sampler of that DOF."""
    return zlib.crc32(f"{seed}-{dof}".encode()) % (2**31)


def open_handles(tune: TuneSettings, seeds, prefix: str, key: str, studies_dir: Path,
                 sampler_options: dict | None = None) -> list[StudyHandle]:
    """Open or resume every study of ``tune.studies()`` x ``seeds``."""
    import optuna

    from auvid.tuning.hpo import make_sampler, open_storage, search_space, storage_url

    space = search_space(tune.space)
    url = storage_url(tune.storage, Path(studies_dir), "tune")
    storage = open_storage(url, heartbeat_s=tune.heartbeat_s)
    out = []
    for sampler, dof in tune.studies():
        for seed in seeds:
            def new_sampler(s, _name=sampler):
                return make_sampler(_name, s, tune.n_trials, tune.population, space,
                                    **(sampler_options or {}).get(_name, {}))

            study = optuna.create_study(study_name=study_name(prefix, sampler, dof, seed, key),
                                        storage=storage,
                                        sampler=new_sampler(sampler_seed(seed, dof)),
                                        direction="minimize", load_if_exists=True)
            study.set_user_attr("sampler", sampler)
            study.set_user_attr("dof", dof)
            study.set_user_attr("seed", int(seed))
            out.append(StudyHandle(study, sampler, dof, int(seed), space, new_sampler,
                                   info={"storage": url}))
    return out


def fail_orphans(handles: list[StudyHandle], heartbeat_s: float) -> int:
    """Fail the RUNNING trials a killed process left (coordinator only, never a worker)."""
    import optuna
    from optuna.trial import TrialState

    from auvid.tuning.hpo import fail_orphans_without_heartbeat, fail_running

    n = 0
    for h in handles:
        if h.info["storage"].startswith("journal:"):
            n += fail_running(h.study)
            continue
        before = len(h.study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
        optuna.storages.fail_stale_trials(h.study)  # RUNNING trials whose heartbeat stopped
        fail_orphans_without_heartbeat(h.study, 2 * float(heartbeat_s))
        n += before - len(h.study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
    return n


def tune(handles: list[StudyHandle], objective, tune_settings: TuneSettings, log=None,
         progress=None, on_round=None) -> int:
    """Run every study to budget in rounds; returns the number of trials this call ran.
    ``progress(handle, frozen_trial)`` after each trial is told, ``on_round(i, tasks)`` after
    each round (``auvid.tuning.runner.run_rounds``)."""
    from auvid.tuning.runner import run_rounds

    def on_trial(handle, frozen):
        if log is not None:  # a schedule's rung scores beside the trial's value
            rungs = frozen.user_attrs.get(RUNG_VALUES, [])
            log.trial(handle, frozen, {f"rung{k}.value": v for k, v in enumerate(rungs)})
        if progress is not None:
            progress(handle, frozen)

    if log is not None:
        for h in handles:
            log.study(h)
    ran = run_rounds(handles, objective, tune_settings.n_trials, tune_settings.batch,
                     on_trial=on_trial, on_round=on_round)
    if log is not None:
        log.finish(handles)
    return ran


UNTUNED = "untuned_value"  # study user attr: the objective of the untuned hyperparameters


def score_untuned(handles: list[StudyHandle], objective, hparams: dict) -> int:
    """The objective of the untuned hyperparameters (conf/model's) for each (DOF, seed) whose
    studies lack it, stored in those studies (``UNTUNED``): what tuning must beat. Returns how
    many (DOF, seed) pairs were scored. ``objective`` needs a ``score`` method (the DTCN one)."""
    score = getattr(objective, "score", None)
    todo = sorted({(h.dof, h.seed) for h in handles if UNTUNED not in h.study.user_attrs})
    if score is None or not todo:
        return 0
    results = score([(d, s, dict(hparams)) for d, s in todo])
    for (d, s), (value, _info) in zip(todo, results, strict=True):
        v = float(value) if isinstance(value, int | float) else float("nan")
        for h in handles:
            if (h.dof, h.seed) == (d, s):
                h.study.set_user_attr(UNTUNED, v)
    return len(todo)


# -- collect ---------------------------------------------------------------------------------------
def best_so_far(rows: list[dict]) -> list[float]:
    """Best COMPLETE value after each counted trial (NaN before the first)."""
    best, out = math.inf, []
    for r in rows:
        v = r["value"]
        if r["state"] == "COMPLETE" and v is not None and math.isfinite(v):
            best = min(best, v)
        out.append(best if math.isfinite(best) else math.nan)
    return out


def schedule_columns(trials: list[dict], rung_costs: list[float]) -> tuple[dict, list[float]]:
    """Under a multi-fidelity schedule: a study's ``trials_rung<k>`` (trials that trained at rung
    k), ``best_rung<k>`` (the best score there, the proxy rungs below the last) and ``budget``
    (what the study trained, in final trainings: each rung reached costs ``rung_costs[k]``), and
    the cumulative budget after each trial."""
    row, spent, cumulative = {}, 0.0, []
    for k in range(len(rung_costs)):
        at = [r["rungs"][k] for r in trials if len(r["rungs"]) > k]
        row[f"trials_rung{k}"] = len(at)
        row[f"best_rung{k}"] = min(at) if at else math.nan
    for r in trials:
        spent += sum(rung_costs[:len(r["rungs"])])
        cumulative.append(spent)
    return row | {"budget": spent}, cumulative


def collect(handles: list[StudyHandle], tune_settings: TuneSettings, paper_table5: dict,
            rung_costs: list[float] | None = None) -> dict:
    """Tables and tuned values from the storage (no training): a dict with ``studies`` (one row
    per study), ``table5`` (the chosen sampler's best hyperparameters per DOF and seed, beside the
    paper's), ``summary`` (per sampler and DOF: median and range over seeds), ``ranks``
    (Friedman test across samplers and Wilcoxon DBO vs each), ``curves`` (best-so-far per trial)
    and ``tuned`` ({seed: {dof: hyperparameters}}). Raises if a study is below budget.

    With ``rung_costs`` (a schedule's cost per rung, in final trainings) the best values are the
    last rung's (only trials that completed it count) and the studies and curves get the
    schedule's columns (``schedule_columns``)."""
    import pandas as pd

    from auvid.tuning.hpo import counted, trial_rows

    rows, table5, curves, tuned, missing = [], [], [], {}, []
    for h in handles:
        trials = trial_rows(h.study)
        n = counted(h.study)
        if n < tune_settings.n_trials:
            missing.append(f"{h.sampler}/{h.dof}/seed {h.seed} ({n}/{tune_settings.n_trials})")
            continue
        states = pd.Series([r["state"] for r in trials]).value_counts().to_dict()
        curve = best_so_far(trials)
        best = curve[-1] if curve else math.nan
        extra, budget = (schedule_columns(trials, rung_costs) if rung_costs and len(rung_costs) > 1
                         else ({}, None))
        rows.append({"sampler": h.sampler, "dof": h.dof, "seed": h.seed, "best_value": best,
                     "untuned_value": h.study.user_attrs.get(UNTUNED, math.nan),
                     "trials": n, "complete": states.get("COMPLETE", 0),
                     "pruned": states.get("PRUNED", 0), "failed": states.get("FAIL", 0),
                     "time_s": float(np.nansum([r["duration_s"] for r in trials])),
                     "study": h.study.study_name, **extra})
        curves += [{"sampler": h.sampler, "dof": h.dof, "seed": h.seed, "trial": i,
                    "best_value": v, **({} if budget is None else {"budget": budget[i]})}
                   for i, v in enumerate(curve)]
        if h.sampler == tune_settings.sampler and math.isfinite(best):
            bp = h.study.best_params
            one_step = h.study.best_trial.user_attrs.get("one_step_rmse")
            tuned.setdefault(str(h.seed), {})[h.dof] = {
                **{p: bp[p] for p in HPARAMS}, "value": best, "objective": tune_settings.objective.kind,
                "one_step_rmse": one_step, "sampler": h.sampler, "study": h.study.study_name}
            table5.append({"dof": h.dof, "seed": h.seed, **{p: bp[p] for p in HPARAMS},
                           "value": best, "untuned_value": h.study.user_attrs.get(UNTUNED, math.nan),
                           "one_step_rmse": one_step,
                           **{f"paper_{p}": paper_table5.get(h.dof, {}).get(p) for p in HPARAMS}})
    if missing:
        raise RuntimeError(f"tune collect: studies below budget: {', '.join(missing)}; run `auvid "
                           "tune` (it resumes them) before collecting")
    studies = pd.DataFrame(rows)
    return {"studies": studies, "table5": pd.DataFrame(table5), "curves": pd.DataFrame(curves),
            "summary": summary_over_seeds(studies), "ranks": rank_test(studies, tune_settings.sampler),
            "tuned": tuned}


def summary_over_seeds(studies):
    """Per (sampler, DOF): median, min and max of the final best values over the seeds."""
    import pandas as pd

    if studies.empty:
        return pd.DataFrame(columns=["sampler", "dof", "seeds", "median", "min", "max"])
    g = studies.groupby(["sampler", "dof"], sort=False)["best_value"]
    return pd.DataFrame({"seeds": g.size(), "median": g.median(), "min": g.min(),
                         "max": g.max()}).reset_index()


def rank_test(studies, reference: str):
    """Ranks of the samplers' final values per (DOF, seed) block: mean rank per sampler, the
    Friedman test across samplers, and the Wilcoxon signed-rank test of ``reference`` against
    each other sampler (paired by block; two-sided)."""
    import pandas as pd
    from scipy import stats

    cols = ["sampler", "mean_rank", "wins_vs_reference", "blocks", "wilcoxon_p_vs_reference",
            "friedman_p"]
    if studies.empty:
        return pd.DataFrame(columns=cols)
    wide = studies.pivot_table(index=["dof", "seed"], columns="sampler", values="best_value")
    wide = wide.dropna()
    if wide.empty or wide.shape[1] < 2:
        return pd.DataFrame(columns=cols)
    ranks = wide.rank(axis=1, method="average")
    friedman = math.nan
    if wide.shape[1] >= 3 and len(wide) >= 2:
        try:
            friedman = float(stats.friedmanchisquare(*[wide[c] for c in wide.columns]).pvalue)
        except ValueError:
            friedman = math.nan
    out = []
    for s in wide.columns:
        p, wins = math.nan, math.nan
        if reference in wide.columns and s != reference:
            diff = wide[reference] - wide[s]
            wins = int((diff < 0).sum())
            if (diff != 0).any():
                p = float(stats.wilcoxon(wide[reference], wide[s]).pvalue)
        out.append({"sampler": s, "mean_rank": float(ranks[s].mean()), "wins_vs_reference": wins,
                    "blocks": len(wide), "wilcoxon_p_vs_reference": p, "friedman_p": friedman})
    return pd.DataFrame(out, columns=cols).sort_values("mean_rank").reset_index(drop=True)
