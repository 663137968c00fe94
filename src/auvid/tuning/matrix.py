"""The tune stage's study matrix: one Optuna study per (sampler, DOF, replicate seed) of
``tune.samplers`` x ``tune.dofs`` x ``train.seeds``, opened (or resumed) for the dataset the
tuning reads, run to budget with the DTCN objective while a progress bar reports the rounds, and
collected into the tables, the tuned hyperparameters and the figures.

``tune_job`` reads the typed settings from the config (the only function here that sees it);
``open_studies``, ``tune_studies`` and ``collect`` open, run and collect the matrix of a
``TuneJob``; ``dtcn_objective`` builds the objective the trials are scored by; ``TuneProgress`` is
what ``tune_studies`` reports with. ``auvid.tuning.study`` works on the studies alone (no paths,
no files); this module adds the paths, the dataset, the written files and the progress lines. The
MLflow runs are the stage's (``auvid.stages.tune``, through ``auvid.tracking``): ``tune_studies``
takes the trial log, ``collect`` returns what to log. Heavy imports (optuna, torch, pandas) happen
inside the functions, so that importing it stays light.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from auvid import progress
from auvid.config import ConfigError, PathSettings


@dataclass(frozen=True)
class TuneJob:
    """What the study matrix works from, typed: the tune, model and train settings (``model.inputs``
    resolved for the dataset, ``tune.dofs`` restricted to its DOFs), the paths and the study name
    (the studies' prefix)."""

    tune: Any  # auvid.tuning.settings.TuneSettings
    model: Any  # auvid.models.settings.ModelSettings
    train: Any  # auvid.models.settings.TrainSettings
    paths: PathSettings
    study_name: str

    @property
    def data_folder(self) -> Path:
        """The dataset the tuning reads: ``paths.denoised``, or ``paths.raw`` where it is a
        placeholder (``auvid.models.training.dataset_folder``)."""
        from auvid.models.training import dataset_folder

        return dataset_folder(Path(self.paths.denoised), Path(self.paths.raw))


def tune_job(cfg) -> TuneJob:
    """The ``TuneJob`` of ``cfg``, for the dataset the tuning reads: ``tune.dofs`` restricted to
    its DOFs and ``model.inputs: auto`` resolved as the train stage resolves it (its DOFs, and the
    propeller speed where the training tests vary it), so that the studies' key, which holds the
    model settings, is the same whether the inputs are listed or ``auto``."""
    from auvid.data.schema import MANIFEST, read_dataset, varying_actuators
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.settings import from_section
    from auvid.tuning.settings import TuneSettings

    t = from_section(TuneSettings, cfg.tune, "tune")
    model = from_section(ModelSettings, cfg.model, "model")
    paths = from_section(PathSettings, cfg.paths, "paths")
    job = TuneJob(t, model, from_section(TrainSettings, cfg.train, "train"), paths,
                  str(cfg.study_name))
    manifest, training = read_dataset(job.data_folder, split="train")
    present = manifest.dofs
    inputs = model.inputs_for(present, varying_actuators(training.values()))
    return replace(job, tune=dofs_present(t, present, f"{job.data_folder}/{MANIFEST}"),
                   model=replace(model, inputs=tuple(inputs)))


def dofs_present(t, present: list[str], where: str = "the dataset"):
    """``t`` with ``tune.dofs`` restricted to the DOFs ``present`` in the dataset's manifest (a
    4-DOF ship has no w or q to tune); a ``tune.only_dof`` it lacks is an error naming the setting."""
    if t.only_dof is not None and t.only_dof not in present:
        raise ConfigError(f"tune.only_dof={t.only_dof!r}: {where} has DOFs {present}")
    keep = tuple(d for d in t.dofs if d in present)
    if not keep:
        raise ConfigError(f"tune.dofs {list(t.dofs)}: none is in the DOFs {present} of {where}; "
                          "set tune.dofs")
    if keep != tuple(t.dofs):
        print(f"[tune] tune.dofs {list(t.dofs)}: tuning {list(keep)}, the DOFs the data have")
    return replace(t, dofs=keep)


def open_studies(job: TuneJob, objective_key: str | None = None):
    """Open (or resume) every study of the matrix in ``paths.studies``, keyed by the settings and
    the dataset's hash (``objective_key`` replaces that key); returns their handles."""
    from auvid.artifacts import dir_hash
    from auvid.tuning import study

    _quiet_optuna()
    t = job.tune
    key = objective_key or study.config_key(study.key_parts(t, job.model, job.train,
                                                            dir_hash(job.data_folder)))
    return study.open_handles(t, job.train.seeds, job.study_name, key, Path(job.paths.studies))


def tune_studies(job: TuneJob, handles, log=None, worker: bool = False, objective=None) -> int:
    """Run the studies to budget; ``log`` receives the studies and trials (the stage's
    ``auvid.tracking.TuningLog``), ``objective`` (tasks -> values) replaces the DTCN objective.
    Returns the number of trials this call ran."""
    from auvid.tuning import study

    t = job.tune
    if not worker:
        n = study.fail_orphans(handles, t.heartbeat_s)
        if n:
            print(f"[tune] failed {n} orphaned RUNNING trial(s) of a killed run")
    if objective is None:
        objective = dtcn_objective(t, job.model, job.train, job.data_folder)
    start = time.perf_counter()
    if not worker:  # the reference every sampler must beat, once per (DOF, seed)
        n = study.score_untuned(handles, objective, job.model.default_hparams())
        if n:
            progress.say(f"[tune] scored the untuned hyperparameters for {n} (DOF, seed) pairs in "
                         f"{progress.format_duration(time.perf_counter() - start)}")
    with TuneProgress(handles, t.n_trials) as shown:
        ran = study.tune(handles, objective, t, log=log, progress=shown.trial,
                         on_round=shown.round)
    progress.say(f"[tune] {ran} trials in {progress.format_duration(time.perf_counter() - start)} "
                 f"over {len(handles)} studies ({t.objective.kind} objective)")
    return ran


class TuneProgress:
    """Trials told of those planned (every study up to ``n_trials``), per round, with each
    sampler's best so far as the median over its studies of best / untuned objective (below 1:
    better than the untuned hyperparameters)."""

    def __init__(self, handles, n_trials: int):
        import math

        from auvid.tuning.hpo import counted
        from auvid.tuning.study import UNTUNED

        self.handles = list(handles)
        planned = sum(max(0, int(n_trials) - counted(h.study)) for h in self.handles)
        self.untuned = {id(h): h.study.user_attrs.get(UNTUNED) for h in self.handles}
        self.best = {}
        for h in self.handles:
            done = [t.value for t in h.study.get_trials(deepcopy=False)
                    if t.state.name == "COMPLETE" and t.value is not None and math.isfinite(t.value)]
            if done:
                self.best[id(h)] = min(done)
        self.rounds, self.told = 0, 0
        self.bar = progress.Progress("tune", "trials", planned, unit="trial")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.bar.close()

    def trial(self, handle, frozen) -> None:
        import math

        v = frozen.value
        if frozen.state.name == "COMPLETE" and v is not None and math.isfinite(v):
            self.best[id(handle)] = min(self.best.get(id(handle), math.inf), float(v))
        self.told += 1
        progress.say(f"[tune] {handle.sampler} {handle.dof} s{handle.seed} trial {frozen.number}: "
                     f"{frozen.state.name.lower()} {'' if v is None else f'{v:.4g}'}", "verbose")

    def round(self, i: int, tasks) -> None:
        """A round's trials are told together: the counts move once per round."""
        self.rounds = i + 1
        self.bar.set(self.told, note=self.note())

    def note(self) -> str:
        import statistics

        parts = []
        for sampler in dict.fromkeys(h.sampler for h in self.handles):
            ratios = [self.best[id(h)] / self.untuned[id(h)] for h in self.handles
                      if h.sampler == sampler and id(h) in self.best
                      and self.untuned[id(h)] not in (None, 0)]
            if ratios:
                parts.append(f"{sampler} {statistics.median(ratios):.3f}")
        best = f"; best/untuned {', '.join(parts)}" if parts else ""
        return f"round {self.rounds} done{best}"


def dtcn_objective(t, model, train, data_folder):
    """The DTCN objective (``auvid.tuning.objective.DTCNObjective``) on the dataset in
    ``data_folder``, as ``tune`` sets it up; ``tune.objective.holdout`` names training tests."""
    from auvid.data.schema import MANIFEST, read_manifest
    from auvid.models.training import FitSettings, prepare
    from auvid.tuning.objective import DTCNObjective

    training = read_manifest(data_folder).names("train")
    unknown = [n for n in t.objective.holdout if n not in training]
    if unknown:
        raise ConfigError(f"tune.objective.holdout: {unknown} are not training tests of "
                          f"{data_folder}/{MANIFEST} (training tests: {training})")
    # a trial sees every window_stride-th fit and early-stopping window (its one-step RMSE is
    # recorded beside its score). A schedule's last rung selects its epoch on every
    # early-stopping window, as the train stage does; each rung's windows are prepared once.
    none = replace(train.simulation, mode="none")
    schedule = t.schedule(train.epochs, train.window_stride)
    windows, rungs = {}, []
    for k, (epochs, stride) in enumerate(schedule):
        es = 1 if t.rungs and k == len(schedule) - 1 else stride
        if (stride, es) not in windows:
            windows[stride, es] = prepare(data_folder, model, replace(train, window_stride=stride),
                                          holdout=t.objective.holdout, es_stride=es)
        rungs.append((windows[stride, es], FitSettings.from_train(train, seed=0, epochs=epochs,
                                                                  simulation=none)))
    return DTCNObjective(rungs[0][0], model, rungs[0][1], t.objective, t.stack,
                         rungs=rungs if t.rungs else None, reduction=t.reduction)


def rung_costs(t, train) -> list[float]:
    """Each rung's training cost in final trainings (its epochs over its share of the windows,
    against the last rung's)."""
    sched = t.schedule(train.epochs, train.window_stride)
    top_e, top_s = sched[-1]
    return [(e / s) / (top_e / top_s) for e, s in sched]


def _quiet_optuna() -> None:
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)  # our own lines instead
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    # the runner asks outside Study.optimize and records the heartbeats itself
    warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used")


@dataclass
class Collected:
    """What ``collect`` wrote: the tables (``auvid.tuning.study.collect``'s dict), the files and
    figures, the metrics, and a line saying so; the stage logs them to MLflow."""

    tables: dict
    files: list[Path]
    figures: list[Path]
    metrics: dict[str, float] = field(default_factory=dict)
    summary: str = ""


def collect(job: TuneJob, handles) -> Collected:
    """Tables, tuned hyperparameters and figures from the storage (no training), written under
    ``paths.tables``, ``paths.tuned``, ``paths.figures``/tuning and ``paths.metrics``."""
    from auvid.artifacts import save_figure, write_csv, write_json
    from auvid.models.settings import HPARAMS
    from auvid.reporting import paper
    from auvid.tuning import study
    from auvid.tuning.figures import hpo_convergence
    from auvid.tuning.hpo import trial_rows

    _quiet_optuna()
    t, paths = job.tune, job.paths
    out = study.collect(handles, t, paper.TABLE5, rung_costs=rung_costs(t, job.train))
    tables, figures = Path(paths.tables), Path(paths.figures) / "tuning"
    trials = [{"sampler": h.sampler, "dof": h.dof, "seed": h.seed, **r} for h in handles
              for r in trial_rows(h.study)]
    written = [write_csv(tables / "sampler_hpo.csv", out["studies"]),
               write_csv(tables / "sampler_hpo_summary.csv", out["summary"]),
               write_csv(tables / "sampler_hpo_ranks.csv", out["ranks"]),
               write_csv(tables / "tuning_curves.csv", out["curves"]),
               write_csv(tables / "table5_hyperparameters.csv", out["table5"]),
               write_json(Path(paths.tuned) / "hyperparameters.json", out["tuned"])]
    figs = [save_figure(hpo_convergence(out["curves"], trials, d, t.objective.kind,
                                        list(HPARAMS)), figures / f"hpo_convergence_{d}.png")
            for d in t.dofs]
    metrics = {f"best_median.{r['sampler']}.{r['dof']}": r["median"]
               for _, r in out["summary"].iterrows()}
    metrics |= {f"mean_rank.{r['sampler']}": r["mean_rank"] for _, r in out["ranks"].iterrows()}
    written.append(write_json(Path(paths.metrics) / "tune.json", metrics))
    progress.say(out["summary"].pivot(index="dof", columns="sampler", values="median").to_string())
    if len(out["ranks"]):
        progress.say(out["ranks"].to_string(index=False))
    return Collected(out, written, figs, metrics,
                     f"{len(written)} tables/files under {tables} and {Path(paths.tuned)}, "
                     f"{len(figs)} figures under {figures}; tuned seeds: "
                     f"{sorted(json.loads(json.dumps(out['tuned'])))}")
