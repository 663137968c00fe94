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

This module reads and converts the logs; the units and the magnitude checks live in
``auvid.data.units``, the consistency checks in ``auvid.data.consistency``, and the settings in
``auvid.data.import_settings`` (``ImportSettings`` is re-exported here, where
``auvid.settings.SCHEMAS`` and the import stage name it).
"""

from __future__ import annotations

import fnmatch
import re
import warnings
from pathlib import Path

import numpy as np

from auvid.data.consistency import check_consistency
from auvid.data.import_settings import ImportSettings, TextFormat
from auvid.data.schema import COLUMNS, ETA, NU, RUDDERS, DatasetError, Manifest, TestInfo
from auvid.data.units import (
    EARTH_VELOCITY,
    QUANTITY,
    SOG_COG,
    SOURCES,
    check_heading_wraps,
    check_plausible,
    unit_factor,
)

TEXT_SUFFIXES = (".csv", ".txt", ".dat", ".tsv")
LOG_SUFFIXES = TEXT_SUFFIXES + (".parquet", ".pq")
CUT_NEIGHBOURS = 10  # rows before a text log's last row that it is compared with
CUT_Z = 10.0  # robust z-score of the last row's step beyond which its value counts as cut off
CUT_FLOOR = 1e-3  # ... and beyond this fraction of the column's magnitude (a constant column)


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
    check_plausible(out, where, settings)
    _check_time(out["t"], where, settings)
    if "psi" in logged:
        check_heading_wraps(out, where, settings)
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
