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
