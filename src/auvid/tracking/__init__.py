"""MLflow at the edge: the one package that imports mlflow, names experiments and runs and logs to
them. Nothing else in auvid imports mlflow; stages call the helpers re-exported here, one concern
per module:

* :mod:`auvid.tracking.runs`, the adapter: the tracking URI (``$MLFLOW_TRACKING_URI``, then
  ``tracking.uri`` of conf/tracking/, then ``sqlite:///mlflow.db``), its reachability check,
  ``setup``, ``stage_run`` / ``nested_run``, ``log_config`` / ``log_params`` / ``log_metrics`` /
  ``log_table`` / ``log_text`` / ``log_files``, ``latest_stage_runs`` (the report's provenance),
  ``TrackingSettings`` (conf/tracking/);
* :mod:`auvid.tracking.tuning_log`: ``TuningLog``, the tuning matrix (one run per Optuna study,
  shared by workers; trials as buffered metrics);
* :mod:`auvid.tracking.registry`: the model registry (``log_torch_model``, ``log_dtcn_versions``,
  ``set_champions``, ``set_model_alias``, ``tag_model_version``, ``load_registered_dtcn``: DTCNs
  as weights plus auvid's own loader, no pickled code);
* :mod:`auvid.tracking.names`: flattening and cleaning of param and metric names, redaction of
  credentials in URIs (no mlflow).

Module level imports stay light: mlflow is imported inside the functions, so importing this
package (as the CLI and the settings schemas do) does not import it.
"""

from __future__ import annotations

from auvid.tracking.names import clean_key, flatten, redact
from auvid.tracking.registry import (
    TORCH_PIP_REQUIREMENTS,
    UnsupportedModelFormat,
    load_registered_dtcn,
    log_dtcn_versions,
    log_torch_model,
    set_champions,
    set_model_alias,
    tag_model_version,
)
from auvid.tracking.runs import (
    DEFAULT_URI,
    TrackingSettings,
    TrackingUnavailable,
    base_tags,
    check_reachable,
    latest_stage_runs,
    log_config,
    log_files,
    log_metric,
    log_metric_history,
    log_metrics,
    log_param,
    log_params,
    log_table,
    log_text,
    nested_run,
    setup,
    stage_run,
    tracking_uri,
)
from auvid.tracking.tuning_log import TuningLog

__all__ = [
    "DEFAULT_URI", "TrackingSettings", "TrackingUnavailable", "base_tags",
    "check_reachable", "clean_key", "flatten", "latest_stage_runs", "log_config", "log_files",
    "log_metric", "log_metric_history", "log_metrics", "log_param", "log_params", "log_table",
    "log_text", "log_torch_model", "nested_run", "redact", "set_model_alias", "setup",
    "TuningLog", "log_dtcn_versions", "set_champions", "load_registered_dtcn",
    "TORCH_PIP_REQUIREMENTS", "UnsupportedModelFormat",
    "stage_run", "tag_model_version", "tracking_uri",
]
