"""The tune stage's study matrix, bound to the project config: one Optuna study per (sampler,
DOF, replicate seed) of ``tune.samplers`` x ``tune.dofs`` x ``train.seeds``, opened (or resumed)
for the dataset the tuning reads, run to budget with the DTCN objective while a progress bar
reports the rounds, and collected into the tables, the tuned hyperparameters and the figures.

``tune_settings`` reads the typed settings; ``open_studies``, ``tune_studies`` and ``collect``
open, run and collect the matrix; ``dtcn_objective`` builds the objective the trials are scored
by; ``TuneProgress`` is what ``tune_studies`` reports with. ``auvid.tuning.study`` works on the
studies alone (no config, no files, no MLflow); this module adds the config's paths, the
dataset, the written files, the MLflow runs (through ``auvid.tracking``) and the progress lines.
Heavy imports (optuna, torch, pandas, MLflow) happen inside the functions, so that importing it
stays light.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from auvid import progress
from auvid.config import ConfigError


def tune_settings(cfg):
    """(tune, model, train) typed settings, for the dataset the tuning reads: ``tune.dofs``
    restricted to its DOFs and ``model.inputs: auto`` resolved (so that the studies' key, which
    holds the model settings, is the same whether the inputs are listed or ``auto``)."""
    from auvid.models.settings import ModelSettings, TrainSettings
    from auvid.settings import from_section
    from auvid.tuning.settings import TuneSettings

    t = from_section(TuneSettings, cfg.tune, "tune")
    model = from_section(ModelSettings, cfg.model, "model")
    manifest, where = _dataset_manifest(cfg)
    present = manifest.dofs
    return (dofs_present(t, present, where),
            replace(model, inputs=tuple(model.inputs_for(present))),
            from_section(TrainSettings, cfg.train, "train"))


def _dataset_manifest(cfg):
    """The manifest of the dataset the tuning reads, and its path."""
    from auvid.data.schema import MANIFEST, read_manifest
    from auvid.models.training import dataset_folder

    folder = dataset_folder(Path(cfg.paths.denoised), Path(cfg.paths.raw))
    return read_manifest(folder), f"{folder}/{MANIFEST}"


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


def open_studies(cfg, t, model, train, objective_key: str | None = None):
    """Open (or resume) every study of the matrix in ``paths.studies``, keyed by the settings and
    the dataset's hash (``objective_key`` replaces that key); returns (handles, dataset folder)."""
    from auvid.artifacts import dir_hash
    from auvid.models.training import dataset_folder
    from auvid.tuning import study

    _quiet_optuna()
    folder = dataset_folder(Path(cfg.paths.denoised), Path(cfg.paths.raw))
    key = objective_key or study.config_key(study.key_parts(t, model, train, dir_hash(folder)))
    return study.open_handles(t, train.seeds, str(cfg.study_name), key,
                              Path(cfg.paths.studies)), folder


def tune_studies(cfg, t, model, train, handles, data_folder, worker: bool = False,
                 objective=None) -> int:
    """Run the studies to budget; ``objective`` (tasks -> values) replaces the DTCN objective.
    Returns the number of trials this call ran."""
    from auvid import tracking
    from auvid.tuning import study

    if not worker:
        n = study.fail_orphans(handles, t.heartbeat_s)
        if n:
            print(f"[tune] failed {n} orphaned RUNNING trial(s) of a killed run")
    if objective is None:
        objective = dtcn_objective(t, model, train, data_folder)
    start, log = time.perf_counter(), tracking.TuningLog(cfg)
    if not worker:  # the reference every sampler must beat, once per (DOF, seed)
        n = study.score_untuned(handles, objective, model.default_hparams())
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
    # recorded beside its score)
    data = prepare(data_folder, model, replace(train, window_stride=t.window_stride),
                   holdout=t.objective.holdout, es_stride=t.window_stride)
    fit = FitSettings.from_train(train, seed=0, epochs=t.epochs,
                                 simulation=replace(train.simulation, mode="none"))
    return DTCNObjective(data, model, fit, t.objective, t.stack)


def _quiet_optuna() -> None:
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)  # our own lines instead
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    # the runner asks outside Study.optimize and records the heartbeats itself
    warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used")


def collect(cfg, t, handles) -> str:
    """Tables, tuned hyperparameters and figures from the storage (no training); returns what
    it wrote, in words."""
    from auvid import tracking
    from auvid.artifacts import save_figure, write_csv, write_json
    from auvid.models.settings import HPARAMS
    from auvid.reporting import paper
    from auvid.tuning import study
    from auvid.tuning.figures import hpo_convergence
    from auvid.tuning.hpo import trial_rows

    _quiet_optuna()
    out = study.collect(handles, t, paper.TABLE5)
    tables, figures = Path(cfg.paths.tables), Path(cfg.paths.figures) / "tuning"
    trials = [{"sampler": h.sampler, "dof": h.dof, "seed": h.seed, **r} for h in handles
              for r in trial_rows(h.study)]
    with tracking.stage_run(cfg, "tune-collect", tags={"sampler": t.sampler}) as stage:
        written = [write_csv(tables / "sampler_hpo.csv", out["studies"]),
                   write_csv(tables / "sampler_hpo_summary.csv", out["summary"]),
                   write_csv(tables / "sampler_hpo_ranks.csv", out["ranks"]),
                   write_csv(tables / "tuning_curves.csv", out["curves"]),
                   write_csv(tables / "table5_hyperparameters.csv", out["table5"]),
                   write_json(Path(cfg.paths.tuned) / "hyperparameters.json", out["tuned"])]
        figs = [save_figure(hpo_convergence(out["curves"], trials, d, t.objective.kind,
                                            list(HPARAMS)), figures / f"hpo_convergence_{d}.png")
                for d in t.dofs]
        metrics = {f"best_median.{r['sampler']}.{r['dof']}": r["median"]
                   for _, r in out["summary"].iterrows()}
        metrics |= {f"mean_rank.{r['sampler']}": r["mean_rank"] for _, r in out["ranks"].iterrows()}
        written.append(write_json(Path(cfg.paths.metrics) / "tune.json", metrics))
        for name in ("studies", "summary", "ranks"):
            tracking.log_table(out[name], f"sampler_hpo_{name}.csv")
        tracking.log_files(written + figs)
        tracking.log_metrics(metrics)
        tracking.TuningLog(cfg).log_summary(out["curves"], stage.info.run_id)
    progress.say(out["summary"].pivot(index="dof", columns="sampler", values="median").to_string())
    if len(out["ranks"]):
        progress.say(out["ranks"].to_string(index=False))
    return (f"{len(written)} tables/files under {tables} and {Path(cfg.paths.tuned)}, "
            f"{len(figs)} figures under {figures}; tuned seeds: "
            f"{sorted(json.loads(json.dumps(out['tuned'])))}")
