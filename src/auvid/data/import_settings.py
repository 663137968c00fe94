"""The ``importer`` section's settings (``ImportSettings`` and its nested dataclasses) and their
checks; ``auvid.data.importer`` re-exports ``ImportSettings``, where ``auvid.settings.SCHEMAS``
names it.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from auvid.data.schema import NU
from auvid.data.units import QUANTITY, SOURCES, UNIT_FACTORS, normalise_unit
from auvid.settings import Float, Int, NonNegativeInt, PositiveFloat, settings


@settings
class TextFormat:
    """How text logs are read: separator (None: ',' for .csv, '\\t' for .tsv, whitespace for
    .txt/.dat), lines to skip before the header, and column names for a file without a header."""

    sep: str | None
    skip_rows: NonNegativeInt
    names: tuple[str, ...] | None

    def check(self) -> None:
        if self.names is not None and len(set(self.names)) != len(self.names):
            raise ValueError(f"text.names {list(self.names)} lists a name twice")


@settings
class ConsistencySettings:
    """Checks of the declared units against the signals themselves (``check_consistency``)."""

    enabled: bool
    # a pair is judged only when its signals correlate at least this much
    min_correlation: Annotated[Float, Field(gt=0, le=1)]
    # an angle may change at most this factor more/less than its rates say
    max_ratio: Annotated[Float, Field(gt=1)]
    # track length vs integrated speed (currents make them differ)
    max_speed_ratio: Annotated[Float, Field(gt=1)]
    min_course_change_deg: PositiveFloat
    min_angle_change_deg: PositiveFloat


@settings
class ImportSettings:
    """The ``importer`` section (conf/importer/default.yaml documents every key)."""

    input_dir: str
    output_dir: str
    pattern: str
    vehicle: str
    columns: dict[str, str | None]  # schema column -> log column (None: the schema name)
    units: dict[str, str | None]  # schema column -> unit of the log column (None: SI)
    fill: dict[str, Float | None]  # constant for an absent non-DOF column (None: required)
    text: TextFormat
    time_step_s: PositiveFloat | None  # rebuild t = k * step (the logged stamps rounded or absent)
    sample_rate_hz: PositiveFloat | None  # resample every log to this rate (None: keep)
    irregular: Literal["resample", "refuse"]
    irregular_tolerance: Annotated[Float, Field(gt=0, lt=1)]
    truncated_last_row: Literal["drop", "error"]  # a text log's last row cut off mid-row
    min_rows: Annotated[Int, Field(ge=2)]
    default_split: Literal["train", "validation"]
    consistency: ConsistencySettings
    tests: dict[str, dict[str, Any]]  # per-file overrides by stem
    figures: bool

    def check(self) -> None:
        for key in ("columns", "units", "fill"):
            bad = [c for c in getattr(self, key) if c not in QUANTITY]
            if bad:
                raise ValueError(f"{key}: unknown column(s) {bad} (known: {list(QUANTITY)})")
        for col, unit in self.units.items():
            if unit is None:
                continue
            table = UNIT_FACTORS[QUANTITY[col]]
            if normalise_unit(unit)[1] not in table:
                raise ValueError(f"units.{col} = {unit!r}: not one of {list(table)} "
                                 "(a leading '-' flips the sign)")
        dofs = [c for c, v in self.fill.items() if v is not None and c in NU + SOURCES + ("t",)]
        if dofs:
            raise ValueError(f"fill.{dofs[0]}: velocities and time are never filled (a DOF the "
                             "logs lack is recorded as absent in the manifest)")

    def source(self, col: str) -> str:
        """The log column that holds schema column ``col``."""
        return self.columns.get(col) or col
