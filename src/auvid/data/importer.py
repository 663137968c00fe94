"""Import a user's manoeuvring logs (CSV, Parquet, whitespace text) into the ``auvid.data.schema`` format.

Every log is read, mapped (column names, units -> SI, earth-frame or speed/course-over-ground
velocities -> body u, v), checked and, if its sampling is irregular, resampled (or refused) before
anything is written; ``write_dataset`` then writes all tests at once. Errors name the file, the
column and the data row (0-based, header excluded).

Checks, in order: enough rows (``importer.min_rows``, before any other), a text log's last row cut
off mid-row (``trim_cut_last_row``: dropped with a note, or refused), numbers and NaN/inf, required
columns, magnitudes (a rudder of 20 "rad"), time (duplicated, decreasing, or rebuilt from
``time_step_s`` when the logged stamps are rounded), a heading wrapped in degrees but declared
radians, then the signal's own consistency
(``check_consistency``): each Euler angle against the integral of its rates, the heading against
the course over ground of the x, y track, and the speed against the track's length. A unit the
signals contradict is an error naming the column and the unit that fits.
"""

from __future__ import annotations

import fnmatch
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from auvid.data.schema import COLUMNS, ETA, NU, RUDDERS, DatasetError, Manifest, TestInfo

_DEG = np.pi / 180.0
# unit -> factor to SI, per quantity (a leading '-' in a configured unit flips the sign)
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0, "h": 3600.0},
    "speed": {"m/s": 1.0, "kn": 1852.0 / 3600.0, "km/h": 1 / 3.6, "cm/s": 0.01, "mm/s": 0.001,
              "ft/s": 0.3048, "mph": 0.44704},
    "rate": {"rad/s": 1.0, "deg/s": _DEG, "deg/min": _DEG / 60.0, "rad/min": 1 / 60.0,
             "deg/h": _DEG / 3600.0},
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001, "km": 1000.0, "ft": 0.3048, "nmi": 1852.0},
    "angle": {"rad": 1.0, "deg": _DEG},
    "shaft": {"rps": 1.0, "rpm": 1 / 60.0, "rad/s": 1 / (2 * np.pi), "hz": 1.0},
}
# spellings seen in real logs -> the names above
UNIT_ALIASES = {"sec": "s", "second": "s", "seconds": "s", "msec": "ms", "µs": "us",
                "hr": "h", "hour": "h", "mps": "m/s", "m/sec": "m/s", "knot": "kn",
                "knots": "kn", "kt": "kn", "kts": "kn", "kph": "km/h", "kmh": "km/h",
                "fps": "ft/s", "dps": "deg/s", "°/s": "deg/s", "degree/s": "deg/s",
                "degrees/s": "deg/s", "deg/sec": "deg/s", "°/min": "deg/min", "dpm": "deg/min",
                "degrees/min": "deg/min", "rad/sec": "rad/s", "°": "deg", "degree": "deg",
                "degrees": "deg", "radian": "rad", "radians": "rad", "nm": "nmi",
                "rev/s": "rps", "r/s": "rps", "rev/min": "rpm", "r/min": "rpm", "1/s": "hz"}
# schema columns and the velocity sources that are converted to body u, v (w)
QUANTITY = {"t": "time", "u": "speed", "v": "speed", "w": "speed", "p": "rate", "q": "rate",
            "r": "rate", "x": "length", "y": "length", "z": "length", "phi": "angle",
            "theta": "angle", "psi": "angle", "delta1": "angle", "delta2": "angle", "n": "shaft",
            "vn": "speed", "ve": "speed", "vd": "speed", "sog": "speed", "cog": "angle"}
EARTH_VELOCITY = ("vn", "ve", "vd")  # NED velocity over ground, rotated to the body frame
SOG_COG = ("sog", "cog")  # speed and course over ground, rotated to the body frame
SOURCES = EARTH_VELOCITY + SOG_COG
# Largest plausible magnitude in SI for a manoeuvring log; beyond it the declared unit is suspect.
PLAUSIBLE_SI = {"speed": 20.0, "rate": 3.5, "phi": np.pi / 2, "theta": np.pi / 2 + 0.1,
                "delta1": 1.0, "delta2": 1.0}
_HINT = {"angle": "deg", "rate": "deg/s", "speed": "cm/s or km/h"}
TEXT_SUFFIXES = (".csv", ".txt", ".dat", ".tsv")
LOG_SUFFIXES = TEXT_SUFFIXES + (".parquet", ".pq")
CUT_NEIGHBOURS = 10  # rows before a text log's last row that it is compared with
CUT_Z = 10.0  # robust z-score of the last row's step beyond which its value counts as cut off
CUT_FLOOR = 1e-3  # ... and beyond this fraction of the column's magnitude (a constant column)


def _normalise_unit(unit: str) -> tuple[float, str]:
    """(sign, canonical name) of a configured unit such as '-deg/s' or 'Knots'."""
    text = str(unit).strip()
    sign = -1.0 if text.startswith("-") else 1.0
    name = text.lstrip("+-").strip().lower().replace(" ", "")
    return sign, UNIT_ALIASES.get(name, name)


def unit_factor(col: str, unit: str | None) -> float:
    """Factor from ``unit`` of schema column ``col`` to SI (None: the column is in SI)."""
    if unit is None:
        return 1.0
    sign, name = _normalise_unit(unit)
    return sign * UNIT_FACTORS[QUANTITY[col]][name]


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
            if _normalise_unit(unit)[1] not in table:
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


def infer_kind_split(stem: str, default_split: str) -> tuple[str, str]:
    """Kind and split from a file name: hzz/vzz/turn(ing) anywhere, 'val' for validation."""
    low = stem.lower()
    kind = "custom"
    for key, pattern in (("hzz", r"hzz|horizontal.?zig"), ("vzz", r"vzz|vertical.?zig"),
                         ("turning", r"turn")):
        if re.search(pattern, low):
            kind = key
            break
    split = "validation" if re.search(r"(^|[^a-z])val(id(ation)?)?([^a-z]|$)", low) else default_split
    return kind, split


def _separator(path: Path, text: TextFormat) -> str:
    return text.sep or {".csv": ",", ".tsv": "\t"}.get(path.suffix.lower(), r"\s+")


def read_log(path: Path, text: TextFormat, nrows: int | None = None):
    """One log as a DataFrame: CSV/TSV/TXT/DAT through ``text`` (its first ``nrows`` data rows
    when given), or Parquet."""
    import pandas as pd

    suffix = path.suffix.lower()
    if suffix not in LOG_SUFFIXES:
        raise DatasetError(f"{path}: unsupported file type {suffix!r} (one of {list(LOG_SUFFIXES)})")
    try:
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
        return pd.read_csv(path, sep=_separator(path, text), skiprows=text.skip_rows,
                           header=None if text.names else "infer",
                           names=list(text.names) if text.names else None, nrows=nrows)
    except Exception as exc:  # parser errors vary by engine: report them with the file
        raise DatasetError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from exc


def convert_log(frame, path: Path, settings: ImportSettings):
    """Map one raw log to schema columns in SI; return (table, dofs, notes, checks).

    Raises ``DatasetError`` naming the file, column and row of the first problem.
    """
    import pandas as pd

    where = str(path)
    check_rows(len(frame), where, settings)
    out = _numeric_columns(frame, where, settings)
    notes: list[str] = []
    note = _body_velocities(out, where, settings)
    if note:
        notes.append(note)
    note = _time_axis(out, len(frame), where, settings)
    if note:
        notes.append(note)
    dofs = [c for c in NU if c in out]
    if not dofs:
        raise DatasetError(f"{where}: none of the velocity columns "
                           f"{[settings.source(c) for c in NU]} is present (nor vn/ve or sog/cog "
                           "mapped in importer.columns): nothing to model")
    logged = set(out)
    missing = []
    for col in ETA + RUDDERS:
        if col not in out:
            if settings.fill.get(col) is not None:
                out[col] = np.full(len(frame), float(settings.fill[col]))
            else:
                missing.append(settings.source(col))
    if missing:
        raise DatasetError(f"{where}: missing required column(s) {missing}; map them in "
                           "importer.columns or give a constant in importer.fill")
    _check_plausible(out, where, settings)
    _check_time(out["t"], where, settings)
    if "psi" in logged:
        _check_heading_wraps(out, where, settings)
    out["psi"] = np.unwrap(out["psi"])  # headings logged in [0, 360) jump; the schema's psi is continuous
    checks = check_consistency(out, logged, where, settings) if settings.consistency.enabled else {}
    out, note = _regularise(out, where, settings)
    if note:
        notes.append(note)
    rows = len(out["t"])
    if rows < settings.min_rows:
        raise DatasetError(f"{where}: only {rows} rows after import, fewer than importer.min_rows = "
                           f"{settings.min_rows} (the model window needs more)")
    out["t"] = out["t"] - out["t"][0]
    order = [c for c in COLUMNS if c in out] + (["n"] if "n" in out else [])
    return pd.DataFrame({c: out[c] for c in order}), dofs, notes, checks


def check_rows(rows: int, where: str, settings: ImportSettings, after: str = "") -> None:
    """Refuse a log with fewer data rows than ``importer.min_rows`` (the first check of a log)."""
    if rows < settings.min_rows:
        raise DatasetError(f"{where}: only {rows} rows (header excluded{after}), fewer than "
                           f"the importer.min_rows = {settings.min_rows} needed (the model window "
                           "needs more)")


def _cut_last_row(frame, path: Path, text: TextFormat) -> str | None:
    """Why the last data row of a text log looks cut off (the file ended mid-row), or None.

    Cut off: fewer fields than each of the ``CUT_NEIGHBOURS`` rows before it, or a last field that
    is shorter than in each of them and either is no number or makes a step far outside the
    column's other steps (beyond all of them, ``CUT_Z`` robust standard deviations and
    ``CUT_FLOOR`` of the column's magnitude) towards zero: cutting the digits of a number written
    without an exponent moves it towards zero, never away.
    """
    import pandas as pd

    if path.suffix.lower() not in TEXT_SUFFIXES or len(frame) < 2:
        return None
    lines = path.read_bytes().decode("utf-8", "replace").splitlines()[text.skip_rows:]
    lines = [line for line in lines if line.strip()][0 if text.names else 1:]
    if len(lines) != len(frame):  # rows that span lines (quoted newlines): no line per row
        return None
    sep = _separator(path, text)

    def fields(line: str) -> list[str]:
        if sep == r"\s+":
            return line.split()
        return [f.strip() for f in (line.split(sep) if len(sep) == 1 else re.split(sep, line))]

    last = fields(lines[-1])
    before = [fields(line) for line in lines[-1 - CUT_NEIGHBOURS:-1]]
    width = min(len(f) for f in before)
    if len(last) < width:
        return f"{len(last)} fields where the rows before it have {width}"
    k = len(last) - 1
    if k >= len(frame.columns) or len(last[k]) >= min(len(f[k]) for f in before):
        return None
    name = frame.columns[k]
    values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
    if not np.isfinite(values[:-1]).all():
        return None  # not a numeric column: nothing to compare the value with
    head = (f"column {name!r} reads {last[k]!r} after {values[-2]:g}: shorter than in the "
            f"{len(before)} rows before it, and")
    if not np.isfinite(values[-1]):
        return f"{head} no number"
    if len(values) < 4:
        return None
    steps = np.diff(values)
    centre = float(np.median(steps[:-1]))
    spread = np.abs(steps[:-1] - centre)
    limit = max(float(spread.max()), CUT_Z * 1.4826 * float(np.median(spread)),
                CUT_FLOOR * float(np.abs(values[:-1]).max()))
    if not abs(steps[-1] - centre) > limit:
        return None
    expected = values[-2] + centre
    plain = not re.search("[eE]", "".join([last[k]] + [f[k] for f in before]))
    if plain and not (expected != 0 and 0 <= values[-1] / expected < 1):
        return None
    return (f"{head} a step of {steps[-1]:g} where the column's other steps lie within "
            f"{spread.max():g} of {centre:g}")


def trim_cut_last_row(frame, path: Path, settings: ImportSettings):
    """Drop a text log's last row when it is cut off (``_cut_last_row``), or refuse the log
    (``importer.truncated_last_row: error``); return (frame, note or None). The note joins the
    import's notes: printed by ``auvid import`` and kept in the manifest."""
    reason = _cut_last_row(frame, path, settings.text)
    if reason is None:
        return frame, None
    row = len(frame) - 1
    if settings.truncated_last_row == "error":
        raise DatasetError(f"{path}: the last row (row {row}) is cut off, {reason}; repair the "
                           "file or set importer.truncated_last_row: drop")
    check_rows(row, str(path), settings, after=", its cut-off last row dropped")
    note = (f"{path}: dropped the last row (row {row}), cut off: {reason} "
            "(importer.truncated_last_row: error refuses such a log)")
    return read_log(path, settings.text, nrows=row), note


def _numeric_columns(frame, where: str, settings: ImportSettings) -> dict[str, np.ndarray]:
    """Every schema/source column the log has, as float64 in SI. Sources (vn, ve, sog, cog) are
    taken only when ``importer.columns`` maps them, never by a matching name alone."""
    import pandas as pd

    out: dict[str, np.ndarray] = {}
    for col in QUANTITY:
        if col in SOURCES and not settings.columns.get(col):
            continue
        name = settings.source(col)
        if name not in frame.columns:
            if col in SOURCES:
                raise DatasetError(f"{where}: importer.columns.{col} = {name!r} is not a column "
                                   f"of the log (have {list(frame.columns)})")
            continue
        try:
            values = pd.to_numeric(frame[name], errors="raise").to_numpy(dtype=float, copy=True)
        except (ValueError, TypeError) as exc:
            bad = pd.to_numeric(frame[name], errors="coerce").isna() & frame[name].notna()
            row = int(np.flatnonzero(bad.to_numpy())[0]) if bad.any() else 0
            raise DatasetError(f"{where}: column {name!r} ({col}) is not numeric at row {row} "
                               f"({frame[name].iloc[row]!r})") from exc
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise DatasetError(f"{where}: column {name!r} ({col}) has NaN/inf at row {int(bad[0])} "
                               f"({bad.size} rows in all)")
        out[col] = values * unit_factor(col, settings.units.get(col))
    return out


def _body_velocities(out: dict[str, np.ndarray], where: str, settings: ImportSettings) -> str | None:
    """Replace earth-frame (vn, ve[, vd]) or speed/course-over-ground (sog, cog) velocities by the
    body-frame u, v (and w when vd is given): nu_1 = R(Theta)^T v^n   # Fossen 2021, Eq. 2.18."""
    given = [c for c in SOURCES if c in out]
    if not given:
        return None
    body = [c for c in ("u", "v") if c in out]
    if body:
        raise DatasetError(f"{where}: both body velocities {[settings.source(c) for c in body]} and "
                           f"{[settings.source(c) for c in given]} ({'/'.join(given)}) are given; map "
                           "one velocity source in importer.columns")
    earth, sog = [c for c in given if c in EARTH_VELOCITY], [c for c in given if c in SOG_COG]
    if earth and sog:
        raise DatasetError(f"{where}: both vn/ve/vd and sog/cog are mapped; map one of them")
    need = ("vn", "ve") if earth else SOG_COG
    lacking = [c for c in need if c not in out]
    if lacking:
        raise DatasetError(f"{where}: importer.columns maps {given} but not {lacking}: "
                           f"{' and '.join(need)} go together")
    if "psi" not in out:
        raise DatasetError(f"{where}: velocities {given} are in the earth frame; the heading "
                           f"{settings.source('psi')!r} (psi) is needed to rotate them to body u, v")
    from auvid.vehicle.kinematics import Rzyx

    if earth:
        vn, ve = out.pop("vn"), out.pop("ve")
        vd = out.pop("vd", None)
        label = "vn, ve" + (", vd" if vd is not None else "")
    else:
        sog_, cog = out.pop("sog"), out.pop("cog")
        vn, ve, vd = sog_ * np.cos(cog), sog_ * np.sin(cog), None
        label = "sog, cog"
    zeros = np.zeros_like(vn)
    R = Rzyx(out.get("phi", zeros), out.get("theta", zeros), out["psi"])
    nu1 = np.einsum("kji,kj->ki", R, np.stack([vn, ve, zeros if vd is None else vd], axis=1))
    out["u"], out["v"] = nu1[:, 0], nu1[:, 1]
    if vd is not None:
        out["w"] = nu1[:, 2]
    return (f"{where}: body u, v{', w' if vd is not None else ''} from the earth-frame velocity "
            f"({label}) rotated by the attitude" + ("" if vd is not None else " (vertical velocity 0)")
            + ": velocities over ground (a current is included)")


def _time_axis(out: dict[str, np.ndarray], rows: int, where: str,
               settings: ImportSettings) -> str | None:
    """With ``time_step_s``: t = t_0 + k * step, checked against the logged stamps (which may be
    rounded, e.g. to 3 significant digits) within one step plus half their rounding quantum."""
    step = settings.time_step_s
    name = settings.source("t")
    if step is None:
        if "t" not in out:
            raise DatasetError(f"{where}: missing required column {name!r} (time t); map it in "
                               "importer.columns or give importer.time_step_s")
        return None
    logged = out.get("t")
    t = (0.0 if logged is None else float(logged[0])) + np.arange(rows) * step
    out["t"] = t
    if logged is None:
        return f"{where}: no time column; t = row x importer.time_step_s = {step:g} s"
    dev = np.abs(logged - t)
    # a rounded stamp is off by at most half its rounding quantum, the gap to the next value
    values = np.unique(logged)
    gaps = np.diff(values)
    quantum = np.append(gaps, gaps[-1] if gaps.size else step)[np.searchsorted(values, logged)]
    bad = np.flatnonzero(dev > step + 0.5 * quantum)
    if bad.size:
        k = int(bad[0])
        raise DatasetError(f"{where}: importer.time_step_s = {step:g} s disagrees with column "
                           f"{name!r} at row {k} (logged t = {logged[k]:g}, rebuilt {t[k]:g}): "
                           "the step is wrong or rows are missing")
    return (f"{where}: time rebuilt as row x importer.time_step_s = {step:g} s (column {name!r} "
            f"agrees within its rounding; largest difference {dev.max():.3g} s)")


def _check_time(t: np.ndarray, where: str, settings: ImportSettings) -> None:
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        kind = "duplicated" if dt[bad[0]] == 0 else "decreasing"
        hint = ("; if the stamps are rounded, give the sampling step as importer.time_step_s"
                if kind == "duplicated" else "")
        raise DatasetError(f"{where}: time {settings.source('t')!r} is {kind} at row "
                           f"{int(bad[0]) + 1} (t = {t[bad[0]]:g} then {t[bad[0] + 1]:g}){hint}")


def _check_plausible(values: dict[str, np.ndarray], where: str, settings: ImportSettings) -> None:
    for col, data in values.items():
        q = QUANTITY[col]
        limit = PLAUSIBLE_SI.get(col, PLAUSIBLE_SI.get(q))
        if limit is None or col in SOURCES:
            continue
        bad = np.flatnonzero(np.abs(data) > limit)
        if bad.size:
            unit = settings.units.get(col) or next(iter(UNIT_FACTORS[q]))
            row = int(bad[0])
            raw = data[row] / unit_factor(col, settings.units.get(col))
            raise DatasetError(
                f"{where}: column {settings.source(col)!r} ({col}) = {raw:g} {unit} at row {row} is "
                f"implausible (|{col}| > {limit:.3g} SI); is the unit {_HINT.get(q, 'wrong')}? "
                f"set importer.units.{col}")


def _check_heading_wraps(out, where: str, settings: ImportSettings) -> None:
    """A heading declared in rad that jumps by about 360 between two rows is wrapped in degrees."""
    factor = unit_factor("psi", settings.units.get("psi"))
    if abs(factor) != 1.0:
        return
    jumps = np.flatnonzero(np.abs(np.abs(np.diff(out["psi"])) - 360.0) < 20.0)
    if jumps.size:
        k = int(jumps[0])
        raise DatasetError(f"{where}: column {settings.source('psi')!r} (psi, declared rad) jumps "
                           f"from {out['psi'][k]:g} to {out['psi'][k + 1]:g} at row {k + 1}: a "
                           "heading wrapped in degrees; set importer.units.psi: deg")


# ---- consistency of the declared units with the signals ------------------------------------------

def _cumtrapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def _slope(change: np.ndarray, predictor: np.ndarray, min_corr: float) -> tuple[float, float] | None:
    """Least-squares factor s with change ~ s * predictor (both start at 0), and their correlation;
    None when the pair carries no information (constant, or correlation below ``min_corr``)."""
    if np.ptp(change) <= 0 or np.ptp(predictor) <= 0:
        return None
    corr = float(np.corrcoef(predictor, change)[0, 1])
    if not abs(corr) >= min_corr:
        return None
    return float(predictor @ change / (predictor @ predictor)), corr


def _unit_fixes(ratio: float, fixes: list[tuple[str, bool]], settings: ImportSettings):
    """The single unit changes that bring ``ratio`` nearest 1, as [(column, new unit)].

    ``fixes`` lists (column, in_numerator): changing a numerator column's unit scales the ratio by
    new/declared, a denominator column's by declared/new. Changes that fit equally well (psi in
    deg, or r in rad/s) are all returned: the signals cannot tell them apart.
    """
    found = []
    for col, numerator in fixes:
        declared = settings.units.get(col)
        sign, name = _normalise_unit(declared) if declared else (1.0, None)
        table = UNIT_FACTORS[QUANTITY[col]]
        old = table[name] if name else 1.0
        for unit, new in table.items():
            if new == old:
                continue
            fixed = ratio * (new / old if numerator else old / new)
            found.append((abs(np.log(fixed)), col, ("-" if sign < 0 else "") + unit))
    if not found:
        return []
    best = min(f[0] for f in found)
    if best > np.log(settings.consistency.max_ratio):
        return []
    return [(col, unit) for err, col, unit in found if err <= best + 0.02]


def _declared(settings: ImportSettings, col: str) -> str:
    return settings.units.get(col) or next(iter(UNIT_FACTORS[QUANTITY[col]]))


def _unit_error(where: str, settings: ImportSettings, col: str, ratio: float, what: str,
                against: str, fixes: list[tuple[str, bool]]) -> DatasetError:
    head = (f"{where}: column {settings.source(col)!r} ({col}, declared {_declared(settings, col)}) "
            f"{what} {ratio:.3g} times as much as {against}")
    if ratio < 0:
        return DatasetError(f"{head}: opposite signs; flip one with a '-' before its unit, e.g. "
                            f"importer.units.{col}: -{_declared(settings, col)}")
    found = _unit_fixes(ratio, fixes, settings)
    if not found:
        return DatasetError(f"{head}: the units disagree; check "
                            + " and ".join(f"importer.units.{c}" for c, _ in fixes))
    return DatasetError(f"{head}: the units disagree; is "
                        + ", or ".join(f"{c} in {u.lstrip('-')}" for c, u in found) + "? set "
                        + " or ".join(f"importer.units.{c}: {u}" for c, u in found))


def _rate_source(settings: ImportSettings, col: str) -> str:
    return f"the integral of {settings.source(col)!r} ({col}, declared {_declared(settings, col)})"


def check_consistency(values: dict[str, np.ndarray], logged: set[str], where: str,
                      settings: ImportSettings) -> dict[str, float]:
    """Judge the declared units by the signals; return the measured factors (1 = consistent).

    * psi against the course over ground of the x, y track (course = psi + beta, beta = atan2(v, u)
      for a vehicle in still water) - independent of every angle unit;
    * phi, theta, psi against the integrals of their rates, Theta_dot = T(Theta) omega
      (Fossen 2021, Eq. 2.28-2.29; absent rates count as 0);
    * the length of the track (x, y, and z when logged) against the integral of the speed
      |(u, v, w)|.

    A pair is judged only when it carries information (enough turning, ``min_course_change_deg``
    or ``min_angle_change_deg``, and a correlation of at least ``min_correlation``). Raises ``DatasetError`` naming the column and the unit that
    would reconcile it when a factor is beyond ``consistency.max_ratio`` (``max_speed_ratio``).
    """
    from auvid.vehicle.kinematics import Tzyx

    c = settings.consistency
    t = values["t"]
    checks: dict[str, float] = {}
    confirmed: set[str] = set()
    track = _track(values, logged)
    if track is not None and "psi" in logged and {"u", "v"} <= set(values):
        idx, course = track
        mid = (idx[1:] + idx[:-1]) // 2
        drift = np.arctan2(values["v"][mid], values["u"][mid])
        turned = np.ptp(course) >= np.deg2rad(c.min_course_change_deg)
        if turned and {"u", "v"} <= logged:
            _check_velocity_frame(drift, course, values["psi"][mid], where, settings)
        pred = values["psi"][mid] + np.unwrap(drift)
        if turned:
            fit = _slope(course - course[0], pred - pred[0], c.min_correlation)
            if fit is not None:
                checks["psi~track"] = ratio = 1.0 / fit[0]
                if not 1 / c.max_ratio <= ratio <= c.max_ratio:
                    raise _unit_error(where, settings, "psi", ratio, "turns",
                                      "the course over ground of the x, y track", [("psi", True)])
                confirmed.add("psi")  # its unit is settled: a disagreeing rate is the rate's
    zeros = np.zeros_like(t)
    omega = np.stack([values.get(k, zeros) for k in ("p", "q", "r")], axis=1)
    rates = np.einsum("kij,kj->ki", Tzyx(values["phi"], values["theta"]), omega)
    for i, (angle, rate) in enumerate((("phi", "p"), ("theta", "q"), ("psi", "r"))):
        if angle not in logged or rate not in logged:
            continue
        change, integral = values[angle] - values[angle][0], _cumtrapz(rates[:, i], t)
        if max(np.ptp(change), np.ptp(integral)) < np.deg2rad(c.min_angle_change_deg):
            continue  # too little motion to judge against the sensor noise and drift
        fit = _slope(change, integral, c.min_correlation)
        if fit is None:
            continue
        checks[f"{angle}~{rate}"] = fit[0]
        if not 1 / c.max_ratio <= fit[0] <= c.max_ratio:
            fixes = [(angle, True), (rate, False)]
            raise _unit_error(where, settings, angle, fit[0], "changes",
                              _rate_source(settings, rate), [f for f in fixes if f[0] not in confirmed])
    if track is not None and "u" in values:
        idx, _ = track
        axes = ("x", "y", "z") if "z" in logged else ("x", "y")
        length = float(np.sum(np.sqrt(sum(np.diff(values[a][idx]) ** 2 for a in axes))))
        speed = np.sqrt(sum(values[k] ** 2 for k in ("u", "v", "w") if k in values))
        distance = _cumtrapz(speed, t)
        travelled = float(distance[idx[-1]] - distance[idx[0]])
        if travelled > 0 and length > 0:
            checks["track~speed"] = ratio = length / travelled
            if not 1 / c.max_speed_ratio <= ratio <= c.max_speed_ratio:
                src = "u" if "u" in logged else ("vn" if settings.columns.get("vn") else "sog")
                raise _unit_error(where, settings, "x", ratio, "travels",
                                  f"the integral of the speed from {settings.source(src)!r} "
                                  f"({src}, declared {_declared(settings, src)})",
                                  [("x", True), (src, False)])
    return checks


def _check_velocity_frame(angle, course, psi, where: str, settings: ImportSettings) -> None:
    """Body u, v point at the drift angle beta = course - psi; earth-frame velocities point along
    the course itself. Velocities that follow the course, not the heading, are in the earth frame."""
    def rms(a):
        return float(np.sqrt(np.mean(np.angle(np.exp(1j * a)) ** 2)))

    body, earth = rms(angle - (course - psi)), rms(angle - course)
    # earth-frame velocities follow the course's turning (a wrong heading unit makes the body
    # hypothesis fail too, but then the velocities' direction does not follow the course)
    if earth < 0.5 * body and earth < 0.5 * float(np.std(course)):
        u, v = settings.source("u"), settings.source("v")
        raise DatasetError(
            f"{where}: columns {u!r}, {v!r} (u, v) point along the course over ground of the x, y "
            f"track (RMS {np.rad2deg(earth):.3g} deg off it) instead of relative to the heading "
            f"(RMS {np.rad2deg(body):.3g} deg off the drift angle): they are earth-frame velocities; "
            f"map them as importer.columns.vn: {u} and importer.columns.ve: {v} (north, east) "
            "and set importer.columns.u and .v to null")


def _track(values: dict[str, np.ndarray], logged: set[str]):
    """Rows picked at even arc-length steps along the logged x, y track and the course over ground
    between them (unwrapped, rad); None without a usable track. Steps of 1/100 of the track keep
    rounded positions (e.g. 3 significant digits) from dominating the course."""
    if not {"x", "y"} <= logged:
        return None
    x, y = values["x"], values["y"]
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    if arc[-1] <= 0:
        return None
    steps = min(100, len(x) // 5)
    if steps < 10:
        return None
    idx = np.unique(np.searchsorted(arc, np.linspace(0.0, arc[-1], steps + 1)).clip(0, len(x) - 1))
    if idx.size < 10:
        return None
    course = np.unwrap(np.arctan2(np.diff(y[idx]), np.diff(x[idx])))
    return idx, course


def _regularise(values: dict[str, np.ndarray], where: str, settings: ImportSettings):
    t = values["t"]
    dt = np.diff(t)
    median = float(np.median(dt))
    target = 1.0 / settings.sample_rate_hz if settings.sample_rate_hz else median
    irregular = np.flatnonzero(np.abs(dt - median) > settings.irregular_tolerance * median)
    if not irregular.size and abs(target - median) <= 1e-9 * median:
        return values, None
    if irregular.size and settings.irregular == "refuse" and not settings.sample_rate_hz:
        k = int(irregular[0])
        raise DatasetError(f"{where}: irregular sampling at row {k + 1} (dt = {dt[k]:g} s, median "
                           f"{median:g} s; {irregular.size} steps off by > "
                           f"{settings.irregular_tolerance:.0%}); set importer.irregular: resample")
    grid = t[0] + np.arange(int(np.floor((t[-1] - t[0]) / target + 1e-9)) + 1) * target
    out = {c: np.interp(grid, t, v) for c, v in values.items() if c != "t"}
    out["t"] = grid
    note = (f"{where}: resampled to {1.0 / target:g} Hz"
            + (f" ({irregular.size} irregular steps, first at row {int(irregular[0]) + 1})"
               if irregular.size else ""))
    warnings.warn(note, stacklevel=3)
    return out, note


def import_logs(input_dir: Path, settings: ImportSettings, vehicle: str = "imported"):
    """Read and convert every log under ``input_dir``; return (manifest, tables, notes).

    Nothing is written; the caller hands the result to ``write_dataset``.
    """
    input_dir = Path(input_dir)
    if not input_dir.is_dir():
        raise FileNotFoundError(f"importer.input_dir {input_dir} does not exist or is not a folder")
    files = sorted(p for p in input_dir.iterdir() if p.is_file()
                   and p.suffix.lower() in LOG_SUFFIXES and fnmatch.fnmatch(p.name, settings.pattern))
    if not files:
        raise FileNotFoundError(f"{input_dir}: no logs ({', '.join(LOG_SUFFIXES)}) matching "
                                f"importer.pattern {settings.pattern!r}")
    tables, infos, notes, all_dofs = {}, [], [], []
    for path in files:
        frame = read_log(path, settings.text)
        check_rows(len(frame), str(path), settings)
        frame, cut = trim_cut_last_row(frame, path, settings)
        table, dofs, log_notes, checks = convert_log(frame, path, settings)
        log_notes = ([cut] if cut else []) + log_notes
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", path.stem)
        if name in tables:
            raise DatasetError(f"{path}: two logs map to the test name {name!r}")
        override = dict(settings.tests.get(path.stem, settings.tests.get(name, {})) or {})
        kind, split = infer_kind_split(path.stem, settings.default_split)
        kind, split = override.pop("kind", kind), override.pop("split", split)
        if kind not in ("hzz", "vzz", "turning", "custom") or split not in ("train", "validation"):
            raise DatasetError(f"{path}: kind {kind!r} / split {split!r} not allowed "
                               "(kinds hzz, vzz, turning, custom; splits train, validation)")
        dt = float(np.median(np.diff(table["t"].to_numpy())))
        infos.append(TestInfo(
            name=name, kind=kind, split=split, rudder_deg=override.pop("rudder_deg", None),
            check_deg=override.pop("check_deg", None), duration_s=float(table["t"].iloc[-1]),
            sample_rate_hz=1.0 / dt, rows=len(table), source=str(path),
            extra={"dofs": dofs, "consistency": {k: round(v, 4) for k, v in checks.items()},
                   **override}))
        tables[name] = table
        notes += log_notes
        all_dofs.append(dofs)
    common = [c for c in NU if all(c in d for d in all_dofs)]
    if not common:
        raise DatasetError(f"{input_dir}: the logs share no velocity DOF ({dict(zip(tables, all_dofs, strict=True))})")
    rates = sorted({round(i.sample_rate_hz, 6) for i in infos})
    manifest = Manifest(tests=infos, vehicle=vehicle, sample_rate_hz=rates[0] if len(rates) == 1
                        else float(np.median([i.sample_rate_hz for i in infos])),
                        dofs=common, seed=None, noise={"unknown": "measured logs"}, source="import",
                        extra={"input_dir": str(input_dir), "notes": notes,
                               "sample_rates_hz": rates})
    return manifest, tables, notes
