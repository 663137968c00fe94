"""``auvid tune [worker|collect]``: tune the per-DOF DTCN hyperparameters (Table 5, Figure 11).

* ``auvid tune`` runs every (sampler, DOF) study of ``tune.samplers`` x ``tune.dofs`` (or the one
  named by ``tune.only_sampler`` / ``tune.only_dof``) up to ``tune.n_trials``, then collects
  (unless one study was selected: dvc's matrix runs ``auvid tune collect`` last).
* ``auvid tune worker`` joins the same studies from another process or machine (same config and
  storage); it never fails RUNNING trials and never collects.
* ``auvid tune collect`` writes the tables, ``data/tuned/hyperparameters.json`` and the figures
  from the storage.

Objective: the DTCN's RMSE on the early-stopping split of the training tests (never the three
validation manoeuvres), from ``auvid.models.training.fit_dof``. Studies are resumable (see
``auvid.tuning.hpo``). MLflow: one parent run per study (tags sampler, dof, study), a nested run
per trial, and ``best_value`` with step = trial number in the parent run, so the MLflow UI
compares samplers side by side.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import zlib
from pathlib import Path

from auvid.config import ConfigError
from auvid.reporting import paper

PARAMS = ("lr", "weight_decay", "neurons", "keys")


# -- configuration ---------------------------------------------------------------------------------
def settings(cfg) -> dict:
    from omegaconf import OmegaConf

    from auvid.tuning.hpo import SAMPLERS, search_space

    t = OmegaConf.to_container(cfg.tune, resolve=True)
    for s in t["samplers"] + [t["sampler"]]:
        if s not in SAMPLERS:
            raise ConfigError(f"tune.samplers / tune.sampler: unknown sampler {s!r}; choose from {list(SAMPLERS)}")
    if int(t["n_trials"]) < 1 or int(t["population"]) < 1:
        raise ConfigError(f"tune.n_trials and tune.population must be >= 1, got {t['n_trials']}, {t['population']}")
    if int(t["n_jobs"]) < 1:
        raise ConfigError(f"tune.n_jobs must be >= 1, got {t['n_jobs']}")
    for key, allowed in (("only_dof", t["dofs"]), ("only_sampler", t["samplers"])):
        if t.get(key) is not None and t[key] not in allowed:
            raise ConfigError(f"tune.{key}={t[key]!r} is not in {allowed}")
    try:
        t["distributions"] = search_space(t["space"])
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    return t


def studies(t: dict) -> list[tuple[str, str]]:
    """(sampler, dof) pairs this invocation works on."""
    samplers = [t["only_sampler"]] if t.get("only_sampler") else list(t["samplers"])
    dofs = [t["only_dof"]] if t.get("only_dof") else list(t["dofs"])
    return [(s, d) for s in samplers for d in dofs]


def config_key(cfg, t: dict) -> str:
    """Hash of everything a trial's value depends on: a changed setting starts fresh studies."""
    from omegaconf import OmegaConf

    from auvid.artifacts import dir_hash
    from auvid.models.training import dataset_folder

    try:
        data = dir_hash(dataset_folder(cfg))
    except FileNotFoundError:
        data = "no-data"
    # n_trials is left out on purpose: a larger budget continues the same studies
    parts = {"space": t["space"], "population": t["population"],
             "max_epochs": t["max_epochs"], "seed": t["seed"], "prune": t["prune"], "data": data,
             "model": OmegaConf.to_container(cfg.model, resolve=True),
             "train": {k: OmegaConf.select(cfg, f"train.{k}") for k in
                       ("batch_size", "patience", "early_stopping_fraction", "max_epochs", "dofs")}}
    return hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:8]


def study_name(cfg, sampler: str, dof: str, key: str) -> str:
    return f"{cfg.study_name}-tune-{dof}-{sampler}-{key}"


def open_study(cfg, t: dict, sampler: str, dof: str, key: str):
    import optuna

    from auvid.tuning.hpo import make_sampler, open_storage, storage_url

    url = storage_url(t.get("storage"), Path(cfg.paths.studies), f"tune-{dof}-{sampler}")
    storage = open_storage(url, heartbeat_s=t.get("heartbeat_s"))
    name = study_name(cfg, sampler, dof, key)
    # one seed per DOF (not per sampler): the DOFs' studies do not all start from the same points
    seed = zlib.crc32(f"{t['seed']}-{dof}".encode()) % (2**31)
    smp = make_sampler(sampler, seed, int(t["n_trials"]), int(t["population"]), t["distributions"])
    pruner = optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=1) if t["prune"] \
        else optuna.pruners.NopPruner()
    study = optuna.create_study(study_name=name, storage=storage, sampler=smp, pruner=pruner,
                                direction="minimize", load_if_exists=True)
    study.set_user_attr("sampler", sampler)
    study.set_user_attr("dof", dof)
    return study, url


# -- objective -------------------------------------------------------------------------------------
def dtcn_objective(cfg, t: dict, dof: str):
    """Objective of one DOF's study: the DTCN's early-stopping RMSE (physical units)."""
    import optuna
    import torch

    from auvid.models.training import fit_dof, prepare_dof_data

    # one torch thread per parallel trial (imported here: a study already at budget needs no torch)
    torch.set_num_threads(1 if int(t["n_jobs"]) > 1 else int(cfg.train.get("num_threads", 1) or 1))
    data = prepare_dof_data(cfg, dof)
    space = t["distributions"]

    def objective(trial: optuna.Trial) -> float:
        hp = suggest(trial, space)
        result = fit_dof(cfg, dof, hp, data, trial=trial if t["prune"] else None,
                         max_epochs=t.get("max_epochs"))
        trial.set_user_attr("epochs", int(result.epochs))
        return float(result.val_rmse)

    return objective


def suggest(trial, space: dict) -> dict:
    from optuna.distributions import IntDistribution

    return {n: (trial.suggest_int(n, d.low, d.high, log=d.log) if isinstance(d, IntDistribution)
                else trial.suggest_float(n, d.low, d.high, log=d.log)) for n, d in space.items()}


# -- MLflow: parent run per study, nested run per trial (auvid.tracking.StudyRun) ----------------
class StudyLog:
    """Logs a study's trials to its MLflow parent run, from any worker; a progress bar on a TTY."""

    def __init__(self, cfg, sampler: str, dof: str, name: str, url: str, n_trials: int, done: int):
        from auvid import tracking

        self.run = tracking.StudyRun(
            cfg, "tune", name, run_name=f"tune-{sampler}-{dof}",
            tags={"sampler": sampler, "dof": dof, "optuna_storage": _redacted(url)},
            params={"sampler": sampler, "dof": dof, "optuna_study": name})
        self.run_id = self.run.run_id
        self.bar = _progress(n_trials, done, f"tune {sampler}/{dof}")

    def trial(self, study, trial) -> None:
        dur = ((trial.datetime_complete - trial.datetime_start).total_seconds()
               if trial.datetime_complete and trial.datetime_start else math.nan)
        self.run.log_trial(trial.number, trial.state.name, trial.value, trial.params, dur,
                           best=_best(study))
        if self.bar is not None:
            self.bar.update(1)

    def finish(self, study) -> None:
        from auvid.tuning.hpo import counted

        if self.bar is not None:
            self.bar.close()
        self.run.finish({"trials_counted": counted(study), "best_val_rmse": _best(study)})


def _progress(total: int, done: int, desc: str):
    """A tqdm bar over the study's trials on an interactive terminal; None in CI logs and pipes."""
    from auvid.models.training import progress_bar_wanted

    if not progress_bar_wanted():
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, desc=desc, unit="trial", leave=False)


def _redacted(url: str) -> str:
    from auvid.tuning.hpo import _redact

    return _redact(url)


# -- the stage -------------------------------------------------------------------------------------
def run(cfg, *subcommands: str) -> None:
    mode = subcommands[0] if subcommands else "run"
    if mode not in {"run", "worker", "collect"} or len(subcommands) > 1:
        raise ConfigError(f"auvid tune takes one of: (nothing), worker, collect; got {list(subcommands)}")
    t = settings(cfg)
    if mode == "collect":
        collect(cfg, t)
        return
    tune_studies(cfg, t, worker=(mode == "worker"))
    if mode == "run" and not (t.get("only_dof") or t.get("only_sampler")):
        collect(cfg, t)


def _quiet_optuna() -> None:
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)  # our own one line per study instead
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)


def tune_studies(cfg, t: dict, worker: bool = False, objective_for=None) -> None:
    """Run the selected studies to budget; ``objective_for(dof)`` overrides the DTCN objective."""
    _quiet_optuna()
    from auvid.tuning.hpo import (
        counted,
        fail_orphans_without_heartbeat,
        fail_running,
        optimize_to_budget,
    )

    key = config_key(cfg, t)
    objectives: dict[str, object] = {}
    for sampler, dof in studies(t):
        study, url = open_study(cfg, t, sampler, dof, key)
        if not worker:  # orphans of a killed run (extra workers never fail others' trials)
            n = (fail_running(study) if url.startswith("journal:") else
                 fail_orphans_without_heartbeat(study, 2 * float(t.get("heartbeat_s") or 60)))
            if n:
                print(f"[tune] {study.study_name}: failed {n} orphaned RUNNING trial(s)")
        before = counted(study)
        if before >= int(t["n_trials"]):
            print(f"[tune] {study.study_name}: complete ({before}/{t['n_trials']} trials)")
            continue
        if dof not in objectives:
            objectives[dof] = objective_for(dof) if objective_for else dtcn_objective(cfg, t, dof)
        log = StudyLog(cfg, sampler, dof, study.study_name, url, int(t["n_trials"]), before)
        start = time.perf_counter()
        ran = optimize_to_budget(study, objectives[dof], int(t["n_trials"]), int(t["n_jobs"]),
                                 on_trial=log.trial)
        log.finish(study)
        best = _best(study)
        print(f"[tune] {sampler}/{dof}: +{ran} trials -> {counted(study)}/{t['n_trials']}, best val RMSE "
              f"{best:.4g} in {time.perf_counter() - start:.0f} s (study {study.study_name} at "
              f"{_redacted(url)}; MLflow run {log.run_id})")


def _best(study) -> float:
    try:
        return float(study.best_value)
    except ValueError:
        return math.nan


def collect(cfg, t: dict) -> None:
    """Tables, tuned hyperparameters and figures from the storage (no training)."""
    import pandas as pd

    from auvid import tracking
    from auvid.artifacts import save_figure, write_csv, write_json
    from auvid.tuning.figures import hpo_convergence
    from auvid.tuning.hpo import counted, trial_rows

    _quiet_optuna()
    key = config_key(cfg, t)
    hpo_rows, table5, tuned, figs = [], [], {}, []
    histories: dict[str, dict[str, list]] = {}
    missing = []
    for sampler in t["samplers"]:
        for dof in t["dofs"]:
            study, url = open_study(cfg, t, sampler, dof, key)
            rows = trial_rows(study)
            histories.setdefault(dof, {})[sampler] = rows
            n = counted(study)
            if n < int(t["n_trials"]):
                missing.append(f"{sampler}/{dof} ({n}/{t['n_trials']})")
            states = pd.Series([r["state"] for r in rows]).value_counts().to_dict() if rows else {}
            best = _best(study)
            hpo_rows.append({"sampler": sampler, "dof": dof, "best_val_rmse": best, "trials": n,
                             "complete": states.get("COMPLETE", 0), "pruned": states.get("PRUNED", 0),
                             "failed": states.get("FAIL", 0),
                             "time_s": float(sum(r["duration_s"] for r in rows if math.isfinite(r["duration_s"]))),
                             "study": study.study_name})
            if sampler == t["sampler"] and math.isfinite(best):
                bp = study.best_params
                tuned[dof] = {**{p: bp[p] for p in PARAMS if p in bp}, "val_rmse": best,
                              "sampler": sampler, "study": study.study_name}
                table5.append({"dof": dof, **{p: bp.get(p) for p in PARAMS}, "val_rmse": best,
                               **{f"paper_{p}": paper.TABLE5.get(dof, {}).get(p) for p in PARAMS}})
    if missing:
        raise RuntimeError(f"tune collect: studies below budget: {', '.join(missing)}; run `auvid tune` "
                           "(it resumes them) before collecting")
    tables, figures = Path(cfg.paths.tables), Path(cfg.paths.figures) / "tuning"
    hpo = pd.DataFrame(hpo_rows)
    with tracking.stage_run(cfg, "tune-collect", tags={"sampler": t["sampler"]}):
        out_hpo = write_csv(tables / "sampler_hpo.csv", hpo)
        out_t5 = write_csv(tables / "table5_hyperparameters.csv", pd.DataFrame(table5))
        out_json = write_json(Path(t.get("tuned_path") or cfg.train.tuned), tuned)
        for dof, by_sampler in histories.items():
            figs.append(save_figure(hpo_convergence(by_sampler, dof, list(PARAMS)),
                                    figures / f"hpo_convergence_{dof}.png"))
        metrics = {f"best_val_rmse.{r['sampler']}.{r['dof']}": r["best_val_rmse"] for r in hpo_rows}
        out_metrics = write_json(Path(cfg.paths.metrics) / "tune.json", metrics)
        tracking.log_table(hpo, "sampler_hpo.csv")
        tracking.log_files([out_t5, out_json] + figs)
        tracking.log_metrics(metrics)
    print(hpo.pivot(index="dof", columns="sampler", values="best_val_rmse").to_string())
    print(f"[tune] wrote {out_hpo}, {out_t5}, {out_json}, {out_metrics} and {len(figs)} figures under {figures}")
