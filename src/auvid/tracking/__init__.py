"""MLflow at the edge: the one place that imports mlflow, names experiments and runs and logs to them.

Nothing else in auvid imports mlflow; stages call these helpers:

* runs: ``stage_run`` (one per stage, or ``nested=True`` / ``nested_run`` inside it), ``TuningLog``
  (the tuning matrix: one run per Optuna study, shared by workers), ``latest_stage_runs`` (the
  report's provenance);
* values: ``log_config`` (config sections as params + the whole config as an artifact),
  ``log_params`` / ``log_param``, ``log_metrics`` / ``log_metric`` / ``log_metric_history``;
  names are flattened (``a.b.c``) and cleaned (:func:`auvid.tracking.names.clean_key`), metric
  values that are not finite numbers are left out;
* artifacts: ``log_table`` (MLflow table + CSV), ``log_text``, ``log_files`` (files, folders,
  figures);
* the registry (:mod:`auvid.tracking.registry`): ``log_torch_model``, ``log_dtcn_versions``,
  ``set_champions``, ``set_model_alias``, ``tag_model_version``, ``load_registered_dtcn`` (DTCNs
  as weights plus auvid's own loader, no pickled code).

The tracking URI is, in order: ``$MLFLOW_TRACKING_URI``, ``tracking.uri`` (conf/tracking/),
``sqlite:///mlflow.db`` (MLflow 3's embedded default; the old ``./mlruns`` file store is refused by
MLflow 3.18, and Lightning's ``MLFlowLogger`` must be handed this URI explicitly or it falls back to
that file store). Module level imports stay light: mlflow is imported inside the functions.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvid.tracking.names import clean_key, flatten, metric_values, param_values, redact
from auvid.tracking.registry import (
    TORCH_PIP_REQUIREMENTS,
    UnsupportedModelFormat,
    load_registered_dtcn,
    log_torch_model,
    set_model_alias,
    tag_model_version,
)

__all__ = [
    "DEFAULT_URI", "TrackingSettings", "TrackingUnavailable", "base_tags",
    "check_reachable", "clean_key", "flatten", "latest_stage_runs", "log_config", "log_files",
    "log_metric", "log_metric_history", "log_metrics", "log_param", "log_params", "log_table",
    "log_text", "log_torch_model", "nested_run", "redact", "set_model_alias", "setup",
    "TuningLog", "log_dtcn_versions", "set_champions", "load_registered_dtcn",
    "TORCH_PIP_REQUIREMENTS", "UnsupportedModelFormat",
    "stage_run", "tag_model_version", "tracking_uri",
]

DEFAULT_URI = "sqlite:///mlflow.db"


@dataclass(frozen=True)
class TrackingSettings:
    """``conf/tracking/``: where MLflow writes (``$MLFLOW_TRACKING_URI`` wins over it)."""

    uri: str


class TrackingUnavailable(RuntimeError):
    """The tracking server or database cannot be reached; raised before any work starts."""


def tracking_uri(cfg=None) -> str:
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    if cfg is not None and cfg.get("tracking") is not None:
        from auvid.settings import from_section

        return from_section(TrackingSettings, cfg.tracking, "tracking").uri
    return DEFAULT_URI


def check_reachable(uri: str, timeout_s: float = 5.0) -> None:
    """Fail fast with a clear message when the store behind ``uri`` cannot be used."""
    if uri.startswith(("http://", "https://")):
        import urllib.error
        import urllib.request

        try:
            urllib.request.urlopen(uri.rstrip("/") + "/health", timeout=timeout_s)  # noqa: S310
        except (urllib.error.URLError, OSError) as exc:
            raise TrackingUnavailable(
                f"MLflow tracking server {uri} is unreachable ({exc}); start it or set "
                "MLFLOW_TRACKING_URI / tracking.uri to a reachable store (default sqlite:///mlflow.db)"
            ) from exc
    elif uri.startswith("sqlite:///"):
        db = Path(uri.removeprefix("sqlite:///"))
        folder = db.parent if str(db.parent) else Path(".")
        if not folder.exists() or not os.access(folder, os.W_OK):
            raise TrackingUnavailable(f"MLflow sqlite store {uri}: folder {folder} is not writable")
    elif uri.startswith(("postgresql", "mysql", "mssql")):
        import sqlalchemy

        try:
            engine = sqlalchemy.create_engine(uri, connect_args=_connect_timeout(uri, timeout_s))
            with engine.connect():
                pass
        except Exception as exc:  # driver errors vary: report them all the same way
            raise TrackingUnavailable(f"MLflow database {redact(uri)} is unreachable: {exc}") from exc


def _connect_timeout(uri: str, timeout_s: float) -> dict:
    return {"connect_timeout": int(timeout_s)} if uri.startswith("postgresql") else {}


def setup(cfg) -> str:
    """Point MLflow at the configured store (checked first) and select the study's experiment."""
    import mlflow

    uri = tracking_uri(cfg)
    check_reachable(uri)
    mlflow.set_tracking_uri(uri)
    mlflow.set_experiment(str(cfg.study_name))
    return uri


def base_tags(cfg, stage: str) -> dict[str, str]:
    from auvid.artifacts import git_commit

    return {
        "stage": stage,
        "study": str(cfg.study_name),
        "profile": str(cfg.study.profile),
        "git_commit": git_commit(),
    }


@contextlib.contextmanager
def stage_run(cfg, stage: str, run_name: str | None = None, tags: dict[str, Any] | None = None,
              nested: bool = False) -> Iterator[Any]:
    """One MLflow run for (a part of) a stage; prints where it went when it ends."""
    import mlflow

    if not nested:
        setup(cfg)
    all_tags = base_tags(cfg, stage) | {k: str(v) for k, v in (tags or {}).items()}
    start = time.perf_counter()
    with mlflow.start_run(run_name=run_name or stage, tags=all_tags, nested=nested) as run:
        yield run
        mlflow.log_metric("stage_wall_s", time.perf_counter() - start)
    if not nested:
        from auvid.progress import say

        say(f"[{stage}] MLflow run {run.info.run_id} in experiment {cfg.study_name!r} "
            f"at {tracking_uri(cfg)}")


@contextlib.contextmanager
def nested_run(cfg, stage: str, run_name: str, tags: dict[str, Any] | None = None) -> Iterator[Any]:
    """A child run of the active stage run (e.g. one per current speed, one per model)."""
    with stage_run(cfg, stage, run_name=run_name, tags=tags, nested=True) as run:
        yield run


def log_params(params: Mapping[str, Any], prefix: str = "") -> None:
    """Log a nested mapping as ``prefix + a.b.c`` params (values as text, at most 500 characters)."""
    import mlflow

    values = param_values(params, prefix)
    if values:
        mlflow.log_params(values)


def log_param(key: str, value: Any) -> None:
    log_params({key: value})


def log_config(cfg, keys: list[str]) -> None:
    """Log the named config sections as params (flattened) and the whole config as an artifact."""
    from omegaconf import OmegaConf

    from auvid.config import to_yaml

    for key in keys:
        section = OmegaConf.select(cfg, key)
        if section is None:
            continue
        value = OmegaConf.to_container(section, resolve=True) if OmegaConf.is_config(section) \
            else section
        # a section is flattened under its key; a plain value (seed) or a list is one param
        log_params({key: value} if not isinstance(value, Mapping) else value,
                   prefix="" if not isinstance(value, Mapping) else f"{key}.")
    log_text(to_yaml(cfg), "config.yaml")


def log_metrics(metrics: Mapping[str, Any], step: int | None = None, prefix: str = "") -> None:
    """Log the finite numbers of a nested mapping as ``prefix + a.b.c`` metrics (names cleaned,
    booleans as 0/1; NaN/inf, text and None left out: some MLflow stores refuse them)."""
    import mlflow

    values = metric_values(metrics, prefix)
    if values:
        mlflow.log_metrics(values, step=step)


def log_metric(key: str, value: Any, step: int | None = None) -> None:
    log_metrics({key: value}, step=step)


def log_metric_history(key: str, values: Iterable[Any], start_step: int = 0) -> None:
    """One metric over steps: ``values[i]`` at step ``start_step + i`` (e.g. a loss per epoch)."""
    for i, value in enumerate(values):
        log_metric(key, value, step=start_step + i)


def log_text(text: str, artifact_file: str) -> None:
    import mlflow

    mlflow.log_text(text, artifact_file)


def log_table(frame, artifact_file: str) -> None:
    """A pandas table as an MLflow table (JSON, browsable in the UI) and as CSV."""
    import mlflow

    mlflow.log_table(data=frame, artifact_file=artifact_file.removesuffix(".csv") + ".json")
    log_text(frame.to_csv(index=False), artifact_file if artifact_file.endswith(".csv")
             else artifact_file + ".csv")


def log_files(paths: Iterable[str | Path], artifact_path: str | None = None) -> None:
    """Files and whole folders (figures, manifests, reports) as artifacts; missing ones skipped."""
    import mlflow

    for p in paths:
        p = Path(p)
        if p.is_dir():
            mlflow.log_artifacts(str(p), artifact_path=artifact_path)
        elif p.exists():
            mlflow.log_artifact(str(p), artifact_path=artifact_path)


def latest_stage_runs(cfg) -> tuple[str | None, list[dict]]:
    """The study's experiment id and, per stage, its latest top-level run (id, status, wall time)."""
    from mlflow import MlflowClient

    client = MlflowClient(tracking_uri(cfg))  # the configured store, whatever the process set before
    exp = client.get_experiment_by_name(str(cfg.study_name))
    if exp is None:
        return None, []
    runs = client.search_runs([exp.experiment_id], order_by=["attributes.start_time DESC"],
                              max_results=5000)
    latest: dict[str, dict] = {}
    for run in runs:
        tags = run.data.tags
        stage = tags.get("stage")
        if not stage or "mlflow.parentRunId" in tags or stage in latest:
            continue
        end = run.info.end_time or run.info.start_time
        latest[stage] = {"stage": stage, "run_id": run.info.run_id, "status": run.info.status,
                         "wall_s": round((end - run.info.start_time) / 1000.0, 1)}
    return exp.experiment_id, sorted(latest.values(), key=lambda r: r["stage"])


class TuningLog:
    """MLflow for the tuning matrix: one parent run per Optuna study (tags ``sampler``, ``dof``,
    ``seed``, ``optuna_study``, ``role=study``), found by its tags so that workers share it.

    Each trial is logged as metrics of its study's run with ``step`` = trial number: ``value``
    (COMPLETE trials), ``best_value`` (the study's best so far) and ``duration_s``; trial
    hyperparameters as ``param.<name>`` metrics. Metrics are buffered and written in batches (one
    nested run per trial would cost tens of ms each, thousands of trials per study matrix): every
    ``FLUSH_EVERY`` metrics of a run, and every ``FLUSH_S`` seconds, so that the MLflow UI shows
    a running tuning as it goes.
    ``log_summary`` adds one run per (sampler, DOF) with the median and range of the best value
    over the seeds per trial: the curves the MLflow compare view plots side by side.
    """

    FLUSH_EVERY = 200
    FLUSH_S = 10.0

    def __init__(self, cfg, stage: str = "tune"):
        from mlflow import MlflowClient

        self._client = MlflowClient(setup(cfg))
        self.experiment_id = self._client.get_experiment_by_name(str(cfg.study_name)).experiment_id
        self._tags = base_tags(cfg, stage)
        self.run_ids: dict[str, str] = {}
        self._best: dict[str, float] = {}
        self._buffer: dict[str, list] = {}
        self._flushed = time.monotonic()

    def _run_for(self, study_name: str, run_name: str, tags: dict[str, Any]) -> str:
        if study_name in self.run_ids:
            return self.run_ids[study_name]
        found = self._client.search_runs(
            [self.experiment_id], f"tags.optuna_study = '{study_name}' and tags.role = 'study'",
            max_results=1)
        if found:
            run_id = found[0].info.run_id
            self._client.update_run(run_id, "RUNNING")
        else:
            run_id = self._client.create_run(
                self.experiment_id, run_name=run_name,
                tags=self._tags | {k: str(v) for k, v in tags.items()} | {
                    "optuna_study": study_name, "role": "study"}).info.run_id
        self.run_ids[study_name] = run_id
        self._buffer[run_id] = []
        return run_id

    def study(self, handle) -> str:
        """The run of ``handle``'s study (created with its params on first sight)."""
        name = handle.study.study_name
        new = name not in self.run_ids
        run_id = self._run_for(name, f"tune-{handle.sampler}-{handle.dof}-s{handle.seed}",
                               {"sampler": handle.sampler, "dof": handle.dof, "seed": handle.seed,
                                "optuna_storage": redact(handle.info.get("storage", ""))})
        if new:
            import math

            from mlflow.entities import Param

            with contextlib.suppress(Exception):  # params already logged by another worker
                self._client.log_batch(run_id, params=[
                    Param("sampler", handle.sampler), Param("dof", handle.dof),
                    Param("seed", str(handle.seed)), Param("optuna_study", name)])
            # best so far of the trials other processes told before (a resumed run, a worker)
            done = [t.value for t in handle.study.get_trials(deepcopy=False)
                    if t.state.name == "COMPLETE" and t.value is not None and math.isfinite(t.value)]
            self._best[run_id] = min(done, default=math.inf)
        return run_id

    def trial(self, handle, frozen) -> None:
        import math

        from mlflow.entities import Metric

        run_id = self.study(handle)
        now, n = int(time.time() * 1000), int(frozen.number)
        out = self._buffer[run_id]
        if frozen.value is not None and frozen.state.name == "COMPLETE" and math.isfinite(frozen.value):
            out.append(Metric("value", float(frozen.value), now, n))
            self._best[run_id] = min(self._best.get(run_id, math.inf), float(frozen.value))
        if math.isfinite(self._best.get(run_id, math.inf)):
            out.append(Metric("best_value", self._best[run_id], now, n))
        if frozen.datetime_complete and frozen.datetime_start:
            out.append(Metric("duration_s", (frozen.datetime_complete
                                             - frozen.datetime_start).total_seconds(), now, n))
        for k, v in frozen.params.items():
            out.append(Metric(f"param.{k}", float(v), now, n))
        if len(out) >= self.FLUSH_EVERY:
            self._flush(run_id)
        if time.monotonic() - self._flushed >= self.FLUSH_S:
            for rid in list(self._buffer):
                self._flush(rid)
            self._flushed = time.monotonic()

    def _flush(self, run_id: str) -> None:
        metrics = self._buffer.get(run_id) or []
        for i in range(0, len(metrics), 1000):  # MLflow's batch limit
            self._client.log_batch(run_id, metrics=metrics[i:i + 1000])
        self._buffer[run_id] = []

    def finish(self, handles) -> None:
        for h in handles:
            run_id = self.study(h)
            self._flush(run_id)
            self._client.set_terminated(run_id, "FINISHED")

    def log_summary(self, curves, stage_run_id: str | None = None) -> list[str]:
        """One run per (sampler, DOF) (tags ``role=summary``) with ``best_median``,
        ``best_min``, ``best_max`` over the seeds per trial; nested under ``stage_run_id``."""
        from mlflow.entities import Metric

        ids = []
        now = int(time.time() * 1000)
        for (sampler, dof), g in curves.groupby(["sampler", "dof"], sort=False):
            stats = g.groupby("trial")["best_value"].agg(["median", "min", "max"])
            tags = self._tags | {"sampler": sampler, "dof": dof, "role": "summary",
                                 "seeds": str(g["seed"].nunique())}
            if stage_run_id:
                tags["mlflow.parentRunId"] = stage_run_id
            run_id = self._client.create_run(self.experiment_id, run_name=f"tune-{sampler}-{dof}",
                                             tags=tags).info.run_id
            metrics = [Metric(f"best_{k}", float(v), now, int(t))
                       for t, row in stats.iterrows() for k, v in row.items() if v == v]
            for i in range(0, len(metrics), 1000):
                self._client.log_batch(run_id, metrics=metrics[i:i + 1000])
            self._client.set_terminated(run_id, "FINISHED")
            ids.append(run_id)
        return ids


def log_dtcn_versions(cfg, results: dict, datas: dict, data_hash: str) -> None:
    """Every DTCN of ``results`` ({(method, seed): [FitResult]}) in a nested run, its weights
    logged and registered (``train.registry.register``) as a version of ``<study>-dtcn-<dof>``
    tagged with its method and seed (``auvid.tracking.registry``: no pickle). The ``champion``
    alias is set later (``set_champions``)."""
    from auvid.tracking.registry import log_dtcn

    register = bool(cfg.train.registry.register)
    for (method, seed), res in results.items():
        if not isinstance(res, list):
            continue
        data = datas["plain" if "+mirror" not in method else "+mirror"]
        for r in res:
            with nested_run(cfg, "train", f"{method}-s{seed}-{r.dof}",
                            tags={"method": method, "seed": seed, "dof": r.dof,
                                  "data_hash": data_hash}):
                log_params({**r.hparams, "method": method, "seed": seed, "dof": r.dof,
                            "epochs_run": r.epochs, "simulation": r.simulation_mode})
                log_metrics({"es_rmse_target": r.val_rmse, "train_wall_s": r.wall_s,
                             "windows_per_s": r.windows_per_s,
                             "simulation_kept": r.simulation_kept})
                log_metric_history("val_loss", r.history)
                log_metric_history("simulation_val_rmse", r.simulation_history)
                log_dtcn(r, data, method, data_hash, name=f"{method}-s{seed}-{r.dof}",
                         registered_model_name=f"{cfg.study_name}-dtcn-{r.dof}" if register
                         else None, tags={"method": method, "seed": seed})


def set_champions(cfg, choice: dict[str, tuple[str, int]]) -> dict[str, str]:
    """Point ``train.registry.alias`` of each DOF's registered model at the version of the chosen
    (method, seed); returns {dof: "name vN"}. Versions are found by their tags."""
    from auvid.tracking.registry import point_alias

    if not cfg.train.registry.register:
        return {}
    setup(cfg)
    out = {}
    for dof, (method, seed) in choice.items():
        name = f"{cfg.study_name}-dtcn-{dof}"
        version = point_alias(name, str(cfg.train.registry.alias), {"method": method, "seed": seed})
        if version is not None:
            out[dof] = f"{name} v{version}"
    return out
