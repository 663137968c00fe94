"""Settings of the report stage (``conf/report/``); light: no pandas, MLflow or plotting imports."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from auvid.settings import Count, settings


@settings
class ReportSettings:
    """What the report shows and where it goes.

    out_dir : folder of ``study.md`` / ``study.html``; ``paths.report`` wins where the config has it.
    mlflow_ui : base URL of an MLflow UI for links to the runs; null: the tracking URI itself when
        it is an ``http(s)`` server, else no links (run ids only).
    max_figures : figures shown per section; the others are listed by name.
    """

    out_dir: str
    mlflow_ui: Annotated[str, Field(pattern=r"^https?://")] | None
    max_figures: Count
