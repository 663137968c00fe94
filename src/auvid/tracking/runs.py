"""The MLflow adapter: which store, whether it can be used, the runs of a stage and what is logged
to them.

* the store: ``tracking_uri`` is, in order, ``$MLFLOW_TRACKING_URI``, ``tracking.uri``
  (conf/tracking/, :class:`TrackingSettings`), :data:`DEFAULT_URI` ``sqlite:///mlflow.db``
  (MLflow 3's embedded default; the old ``./mlruns`` file store is refused by MLflow 3.18, and
  Lightning's ``MLFlowLogger`` must be handed this URI explicitly or it falls back to that file
  store); ``check_reachable`` fails fast (:class:`TrackingUnavailable`) before any work starts;
  ``setup`` points MLflow at the store and selects the study's experiment;
* runs: ``stage_run`` (one per stage, or ``nested=True`` / ``nested_run`` inside it, tagged with
  ``base_tags``), ``latest_stage_runs`` (the report's provenance);
* values: ``log_config`` (config sections as params + the whole config as an artifact),
  ``log_params`` / ``log_param``, ``log_metrics`` / ``log_metric`` / ``log_metric_history``;
  names are flattened (``a.b.c``) and cleaned (:func:`auvid.tracking.names.clean_key`), metric
  values that are not finite numbers are left out;
* artifacts: ``log_table`` (MLflow table + CSV), ``log_text``, ``log_files`` (files, folders,
  figures).

Module level imports stay light: mlflow (and omegaconf, sqlalchemy) are imported inside the
functions, so that importing auvid does not pay for them.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from auvid.settings import settings
from auvid.tracking.names import metric_values, param_values, redact

DEFAULT_URI = "sqlite:///mlflow.db"


@settings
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
