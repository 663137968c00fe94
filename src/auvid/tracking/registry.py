"""The MLflow model registry for auvid's DTCNs: weights plus a loader the package owns.

A registered version's source is a plain run artifact folder, never a pickled module::

    <name>/weights.pt    the state dict (tensors only: read back with torch.load(weights_only=True),
                         torch's restricted unpickler, which runs no code)
    <name>/model.json    what rebuilds the network (the DTCN config) and runs it (inputs, window,
                         target, scaler, envelope, dt), with "format": FORMAT

The folder is written by ``auvid.models.store.write_weights`` (the writer of ``models/``) and read
back by ``auvid.models.store.load_dtcn`` (its loader), so a registered DTCN is a ``models/``
DTCN folder plus its scaling. ``mlflow.pytorch`` is not used: its pickle format executes whatever
the pickle names when a colleague loads it, and it infers the environment unless told.
``mlflow.register_model`` is not used either: MLflow 3 registers LoggedModels only, so versions
are made with ``MlflowClient.create_model_version(source=<artifact URI of the folder>)``.

    from auvid.tracking import load_registered_dtcn
    model = load_registered_dtcn("models:/auvid-dtcn-u@champion")
    model, info = load_registered_dtcn("auvid-dtcn-u", version=3, with_info=True)

The training stage logs its DTCNs with ``log_dtcn_versions`` (one nested run per DTCN, its weights
registered as a version tagged with method and seed) and the evaluation stage points the
``champion`` alias with ``set_champions``; both read ``FitResult`` fields and the
``train.registry`` config, and open runs through :mod:`auvid.tracking.runs`.

Module level imports stay light (no mlflow, no torch): ``auvid.tracking`` re-exports this module.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from auvid.tracking.runs import log_metric_history, log_metrics, log_params, nested_run, setup

if TYPE_CHECKING:
    from auvid.models.settings import RegistrySettings

FORMAT = "auvid-dtcn-weights/1"
# what loading needs besides auvid, recorded in model.json (no environment inference)
TORCH_PIP_REQUIREMENTS = ["torch==2.13.0", "numpy==2.4.6"]


class UnsupportedModelFormat(ValueError):
    """A registered version whose artifacts are not auvid's weights format (e.g. a pickle)."""


@dataclass(frozen=True)
class LoggedWeights:
    """Where ``log_torch_model`` put a model: its artifact folder and registered version."""

    artifact_uri: str
    run_id: str
    registered_model_name: str | None = None
    registered_model_version: str | None = None


def log_torch_model(model, name: str, input_example=None, registered_model_name: str | None = None,
                    *, info: Mapping[str, Any] | None = None,
                    tags: Mapping[str, Any] | None = None) -> LoggedWeights:
    """A torch module as the artifact folder ``name`` of the active run (``weights.pt`` +
    ``model.json``: ``info``, the DTCN config, the format, the input shape of ``input_example``),
    registered as a version of ``registered_model_name`` with ``tags`` when that is given."""
    import mlflow
    import numpy as np

    from auvid.models import store

    run = mlflow.active_run()
    if run is None:
        raise RuntimeError("log_torch_model needs an active MLflow run (tracking.stage_run)")
    meta = dict(info or {})
    cfg = getattr(model, "cfg", None)
    if "config" not in meta and hasattr(cfg, "to_dict"):
        meta["config"] = cfg.to_dict()
    meta |= {"format": FORMAT, "requirements": TORCH_PIP_REQUIREMENTS}
    if input_example is not None:
        x = np.asarray(input_example)
        meta["input"] = {"shape": [-1, *x.shape[1:]], "dtype": str(x.dtype)}
    with tempfile.TemporaryDirectory(prefix="auvid-model-") as tmp:
        store.write_weights(Path(tmp), model, meta)
        mlflow.log_artifacts(tmp, artifact_path=name)
    uri = mlflow.get_artifact_uri(name)
    if not registered_model_name:
        return LoggedWeights(uri, run.info.run_id)
    version = _register(registered_model_name, uri, run.info.run_id, tags or {})
    return LoggedWeights(uri, run.info.run_id, registered_model_name, str(version.version))


def log_dtcn(result, data, method: str, data_hash: str, name: str,
             registered_model_name: str | None = None,
             tags: Mapping[str, Any] | None = None) -> LoggedWeights:
    """A trained DTCN (a ``FitResult``) with its ``models/`` description and the scaling of the
    data it was trained on (``data``: its ``TrainingData``): what running it needs."""
    from auvid.models import store

    info = store.dtcn_info(result, data, method, data_hash) | {
        "dt": data.dt, "scaler": data.scaler.to_dict(), "envelope": data.envelope.to_dict()}
    return log_torch_model(result.model, name, input_example=data.x_es[:2],
                           registered_model_name=registered_model_name, info=info, tags=tags)


def log_dtcn_versions(cfg, results: dict, datas: dict, data_hash: str,
                      registry: RegistrySettings) -> None:
    """Every DTCN of ``results`` ({(method, seed): [FitResult]}) in a nested run, its weights
    logged and registered (``registry.register``) as a version of ``<study>-dtcn-<dof>``
    tagged with its method and seed (``log_dtcn``: no pickle). The ``champion`` alias is set
    later (``set_champions``)."""
    register = bool(registry.register)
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


def _register(name: str, source: str, run_id: str, tags: Mapping[str, Any]):
    from mlflow.exceptions import MlflowException

    client = _client()
    try:
        client.create_registered_model(name)
    except MlflowException as exc:
        if exc.error_code != "RESOURCE_ALREADY_EXISTS":
            raise
    return client.create_model_version(name, source=source, run_id=run_id,
                                       tags={k: str(v) for k, v in tags.items()})


def set_model_alias(name: str, alias: str, version: str | int) -> None:
    """Point the registered model ``name``'s ``alias`` (e.g. ``champion``) at ``version``."""
    _client().set_registered_model_alias(name, str(alias), str(version))


def tag_model_version(name: str, version: str | int, tags: Mapping[str, Any]) -> None:
    """Tags on one version of a registered model (e.g. the method that produced it)."""
    client = _client()
    for key, value in tags.items():
        client.set_model_version_tag(name, str(version), key, str(value))


def point_alias(name: str, alias: str, tags: Mapping[str, Any]) -> str | None:
    """Point ``alias`` of ``name`` at its newest version carrying all ``tags``; that version, or
    None where none does (nor the model: nothing is changed then)."""
    want = {k: str(v) for k, v in tags.items()}
    match = [v for v in _client().search_model_versions(f"name = '{name}'")
             if all(v.tags.get(k) == value for k, value in want.items())]
    if not match:
        return None
    version = str(max(match, key=lambda v: int(v.version)).version)
    set_model_alias(name, alias, version)
    return version


def set_champions(cfg, choice: dict[str, tuple[str, int]],
                  registry: RegistrySettings) -> dict[str, str]:
    """Point ``registry.alias`` of each DOF's registered model at the version of the chosen
    (method, seed); returns {dof: "name vN"}. Versions are found by their tags."""
    if not registry.register:
        return {}
    setup(cfg)
    out = {}
    for dof, (method, seed) in choice.items():
        name = f"{cfg.study_name}-dtcn-{dof}"
        version = point_alias(name, str(registry.alias), {"method": method, "seed": seed})
        if version is not None:
            out[dof] = f"{name} v{version}"
    return out


def model_uri(uri_or_name: str, alias: str | None = None, version: str | int | None = None) -> str:
    """``models:/name@alias`` or ``models:/name/version`` of a name; a URI is kept as it is."""
    if ":/" in uri_or_name:
        if alias is not None or version is not None:
            raise ValueError(f"{uri_or_name}: give alias/version with a model name, not a URI")
        return uri_or_name
    if (alias is None) == (version is None):
        raise ValueError(f"registered model {uri_or_name!r}: give either alias or version")
    return f"models:/{uri_or_name}@{alias}" if alias is not None else \
        f"models:/{uri_or_name}/{version}"


def load_registered_dtcn(uri_or_name: str, alias: str | None = None,
                         version: str | int | None = None, *, with_info: bool = False,
                         tracking_uri: str | None = None):
    """The registered DTCN (``models:/name@alias``, ``models:/name/3``, ``runs:/...``, or a name
    with ``alias`` or ``version``) rebuilt by auvid's code, on the CPU, in eval mode; with
    ``with_info`` also its ``model.json`` (inputs, window, target, scaler, envelope, dt).

    The artifacts are downloaded (``mlflow.artifacts.download_artifacts``, the tracking URI of
    ``$MLFLOW_TRACKING_URI`` unless ``tracking_uri``) and checked before anything is unpickled;
    a version in another format (an ``mlflow.pytorch`` pickle) raises ``UnsupportedModelFormat``.
    """
    import mlflow

    from auvid.models.store import INFO, WEIGHTS, load_dtcn

    uri = model_uri(uri_or_name, alias, version)
    with tempfile.TemporaryDirectory(prefix="auvid-registered-") as tmp, _no_download_bar():
        folder = Path(mlflow.artifacts.download_artifacts(artifact_uri=uri, dst_path=tmp,
                                                          tracking_uri=tracking_uri))
        _check_format(uri, folder, INFO, WEIGHTS)
        model, info = load_dtcn(folder)
    return (model, info) if with_info else model


@contextlib.contextmanager
def _no_download_bar():
    """MLflow's per-download progress bar off (two small files: a bar each is noise in a log)."""
    import os

    key = "MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR"
    before = os.environ.get(key)
    os.environ[key] = "false"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = before


def _check_format(uri: str, folder: Path, info_name: str, weights_name: str) -> None:
    info_path = folder / info_name
    try:
        info = json.loads(info_path.read_text()) if info_path.is_file() else {}
    except (OSError, ValueError):
        info = {}
    if (isinstance(info, dict) and info.get("format") == FORMAT and "config" in info
            and (folder / weights_name).is_file()):
        return
    found = sorted(p.name for p in folder.iterdir())[:6] if folder.is_dir() else [folder.name]
    raise UnsupportedModelFormat(
        f"{uri}: not an auvid DTCN in format {FORMAT} ({weights_name} + {info_name}; found "
        f"{found}); refusing to load it (a pickled model runs code when loaded): register it "
        "again with `auvid train`")


def _client():
    import mlflow
    from mlflow import MlflowClient

    return MlflowClient(mlflow.get_tracking_uri())
