"""MLflow at the edge: the one place that names experiments and runs, tags them and logs artifacts.

Library code never imports mlflow; stages call these helpers. The tracking URI is, in order:
``$MLFLOW_TRACKING_URI``, ``cfg.tracking.uri``, ``sqlite:///mlflow.db`` (MLflow 3's embedded default;
the old ``./mlruns`` file store is refused by MLflow 3.18, and Lightning's ``MLFlowLogger`` must be
handed this URI explicitly or it falls back to that file store).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

DEFAULT_URI = "sqlite:///mlflow.db"


class TrackingUnavailable(RuntimeError):
    """The tracking server or database cannot be reached; raised before any work starts."""


def tracking_uri(cfg=None) -> str:
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    if cfg is not None:
        from omegaconf import OmegaConf

        uri = OmegaConf.select(cfg, "tracking.uri", default=None)
        if uri:
            return str(uri)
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
            raise TrackingUnavailable(f"MLflow database {_redact(uri)} is unreachable: {exc}") from exc


def _connect_timeout(uri: str, timeout_s: float) -> dict:
    return {"connect_timeout": int(timeout_s)} if uri.startswith("postgresql") else {}


def _redact(uri: str) -> str:
    if "@" in uri and "://" in uri:
        scheme, rest = uri.split("://", 1)
        return f"{scheme}://***@{rest.split('@', 1)[1]}"
    return uri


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
        print(f"[{stage}] MLflow run {run.info.run_id} in experiment {cfg.study_name!r} "
              f"at {tracking_uri(cfg)}")


def log_params_flat(params: dict[str, Any], prefix: str = "") -> None:
    """Log a nested dict as ``a.b.c`` params (MLflow caps values at 500 characters)."""
    import mlflow

    mlflow.log_params({k: str(v)[:500] for k, v in _flatten(params, prefix).items()})


def log_config(cfg, keys: list[str]) -> None:
    """Log the named config sections as params (flattened) and the whole config as an artifact."""
    import mlflow
    from omegaconf import DictConfig, OmegaConf

    from auvid.config import to_yaml

    for key in keys:
        section = OmegaConf.select(cfg, key)
        if section is None:
            continue
        if isinstance(section, DictConfig):
            log_params_flat(OmegaConf.to_container(section, resolve=True), prefix=f"{key}.")
        else:  # a plain value (seed) or a list
            value = OmegaConf.to_container(section, resolve=True) if OmegaConf.is_config(section) \
                else section
            mlflow.log_param(key, str(value)[:500])
    mlflow.log_text(to_yaml(cfg), "config.yaml")


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= _flatten(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out


def log_table(frame, artifact_file: str) -> None:
    """A pandas table as an MLflow table (JSON, browsable in the UI) and as CSV."""
    import mlflow

    mlflow.log_table(data=frame, artifact_file=artifact_file.removesuffix(".csv") + ".json")
    mlflow.log_text(frame.to_csv(index=False), artifact_file if artifact_file.endswith(".csv")
                    else artifact_file + ".csv")


def log_files(paths, artifact_path: str | None = None) -> None:
    import mlflow

    for p in paths:
        p = Path(p)
        if p.is_dir():
            mlflow.log_artifacts(str(p), artifact_path=artifact_path)
        elif p.exists():
            mlflow.log_artifact(str(p), artifact_path=artifact_path)


TORCH_PIP_REQUIREMENTS = ["torch==2.13.0", "numpy==2.4.6"]


def log_torch_model(model, name: str, input_example, registered_model_name: str | None = None):
    """Log a torch model with signature and input example, fast.

    Explicit pip requirements skip MLflow's environment inference (8-14 s per small model here
    against 0.05 s), and the pickle format skips MLflow 3's default ``torch.export`` (pt2) step
    (2.4 s CPU per DTCN against 0.1 s).
    """
    import mlflow
    from mlflow.models import infer_signature

    model.eval()
    import torch

    with torch.no_grad():
        output = model(torch.as_tensor(input_example)).numpy()
    signature = infer_signature(input_example, output)
    return mlflow.pytorch.log_model(
        model, name=name, signature=signature, input_example=input_example,
        pip_requirements=TORCH_PIP_REQUIREMENTS, registered_model_name=registered_model_name,
        serialization_format="pickle",
    )


def log_metrics(metrics: dict[str, float], step: int | None = None) -> None:
    """Log the finite values of ``metrics`` to the active run (MLflow refuses NaN/inf in some stores)."""
    import math

    import mlflow

    mlflow.log_metrics({k: float(v) for k, v in metrics.items() if math.isfinite(float(v))}, step=step)


def log_param(key: str, value: Any) -> None:
    import mlflow

    mlflow.log_param(key, str(value)[:500])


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


class StudyRun:
    """The MLflow parent run of one Optuna study, shared by every process that works on the study.

    The parent run is found by its tags ``optuna_study=<study>`` and ``role=study`` (or created,
    with ``tags`` and ``params``), so workers on several machines log into the same run; each
    trial becomes a nested run (tags ``role=trial``, ``state``, ``trial_number``) and the study's
    best value so far is the parent's metric ``best_value`` with ``step`` = trial number. Uses
    MlflowClient calls with explicit run ids: thread-safe for parallel trials (no active run).
    """

    def __init__(self, cfg, stage: str, study: str, run_name: str, tags: dict[str, Any],
                 params: dict[str, Any] | None = None):
        from mlflow import MlflowClient

        self._client = MlflowClient(setup(cfg))
        self.experiment_id = self._client.get_experiment_by_name(str(cfg.study_name)).experiment_id
        self.tags = base_tags(cfg, stage) | {k: str(v) for k, v in tags.items()} | {
            "optuna_study": study, "role": "study"}
        found = self._client.search_runs(
            [self.experiment_id], f"tags.optuna_study = '{study}' and tags.role = 'study'",
            max_results=1)
        if found:
            self.run_id = found[0].info.run_id
        else:
            self.run_id = self._client.create_run(self.experiment_id, run_name=run_name,
                                                  tags=self.tags).info.run_id
            self._client.log_batch(self.run_id, params=_param_list(params or {}))

    def log_trial(self, number: int, state: str, value: float | None, params: dict[str, Any],
                  duration_s: float, best: float | None = None) -> str:
        """One finished trial as a nested run; ``best``: the study's best value after it."""
        import math

        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        run_id = self._client.create_run(self.experiment_id, run_name=f"trial-{number}", tags=self.tags | {
            "mlflow.parentRunId": self.run_id, "role": "trial", "state": state,
            "trial_number": str(number)}).info.run_id
        metrics = [Metric("duration_s", float(duration_s), now, 0)]
        if value is not None:
            metrics.append(Metric("value", float(value), now, 0))
        self._client.log_batch(run_id, metrics=metrics, params=_param_list(params))
        self._client.set_terminated(run_id, "FINISHED" if state == "COMPLETE" else "FAILED")
        if best is not None and math.isfinite(best):
            self._client.log_metric(self.run_id, "best_value", float(best), now, step=number)
        return run_id

    def finish(self, metrics: dict[str, float]) -> None:
        """Final metrics of this process's share of the study; marks the parent run finished."""
        import math

        now = int(time.time() * 1000)
        for k, v in metrics.items():
            if v is not None and math.isfinite(float(v)):
                self._client.log_metric(self.run_id, k, float(v), now)
        self._client.set_terminated(self.run_id, "FINISHED")


def _param_list(params: dict[str, Any]):
    from mlflow.entities import Param

    return [Param(k, str(v)[:500]) for k, v in params.items()]
