"""The ``importer`` section's settings (``ImportSettings`` and its nested dataclasses) and their
checks; ``auvid.data.importer`` re-exports ``ImportSettings``, where ``auvid.settings.SCHEMAS``
names it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from auvid.data.schema import NU
from auvid.data.units import QUANTITY, SOURCES, UNIT_FACTORS, normalise_unit


@dataclass(frozen=True)
class TextFormat:
    """How text logs are read: separator (None: ',' for .csv, '\\t' for .tsv, whitespace for
    .txt/.dat), lines to skip before the header, and column names for a file without a header."""

    sep: str | None
    skip_rows: int
    names: tuple[str, ...] | None

    def check(self) -> None:
        if self.skip_rows < 0:
            raise ValueError(f"text.skip_rows = {self.skip_rows} must be >= 0")
        if self.names is not None and len(set(self.names)) != len(self.names):
            raise ValueError(f"text.names {list(self.names)} lists a name twice")


@dataclass(frozen=True)
class ConsistencySettings:
    """Checks of the declared units against the signals themselves (``check_consistency``)."""

    enabled: bool
    min_correlation: float  # a pair is judged only when its signals correlate at least this much
    max_ratio: float  # an angle may change at most this factor more/less than its rates say
    max_speed_ratio: float  # track length vs integrated speed (currents make them differ)
    min_course_change_deg: float  # the track must turn this much before the heading is judged
    min_angle_change_deg: float  # an angle or its rates' integral must span this much

    def check(self) -> None:
        if not 0.0 < self.min_correlation <= 1.0:
            raise ValueError(f"consistency.min_correlation = {self.min_correlation}: in (0, 1]")
        for key in ("max_ratio", "max_speed_ratio"):
            if not getattr(self, key) > 1.0:
                raise ValueError(f"consistency.{key} = {getattr(self, key)} must be > 1")
        for key in ("min_course_change_deg", "min_angle_change_deg"):
            if not getattr(self, key) > 0:
                raise ValueError(f"consistency.{key} must be positive")


@dataclass(frozen=True)
class ImportSettings:
    """The ``importer`` section (conf/importer/default.yaml documents every key)."""

    input_dir: str
    output_dir: str
    pattern: str
    vehicle: str
    columns: dict[str, str | None]  # schema column -> log column (None: the schema name)
    units: dict[str, str | None]  # schema column -> unit of the log column (None: SI)
    fill: dict[str, float | None]  # constant for an absent non-DOF column (None: required)
    text: TextFormat
    time_step_s: float | None  # rebuild t = k * step (the logged stamps rounded or absent)
    sample_rate_hz: float | None  # resample every log to this rate (None: keep)
    irregular: Literal["resample", "refuse"]
    irregular_tolerance: float
    truncated_last_row: Literal["drop", "error"]  # a text log's last row cut off mid-row
    min_rows: int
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
        if self.time_step_s is not None and not self.time_step_s > 0:
            raise ValueError(f"time_step_s = {self.time_step_s}: must be positive")
        if self.sample_rate_hz is not None and not self.sample_rate_hz > 0:
            raise ValueError(f"sample_rate_hz = {self.sample_rate_hz}: must be positive")
        if self.min_rows < 2:
            raise ValueError(f"min_rows = {self.min_rows}: must be >= 2")
        if not 0 < self.irregular_tolerance < 1:
            raise ValueError(f"irregular_tolerance = {self.irregular_tolerance}: in (0, 1)")

    def source(self, col: str) -> str:
        """The log column that holds schema column ``col``."""
        return self.columns.get(col) or col
