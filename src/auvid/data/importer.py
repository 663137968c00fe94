"""Import a user's CSV/Parquet manoeuvring logs into the dataset format of ``auvid.data.schema``.

Every log is read, mapped (column names, units -> SI), checked and, if its sampling is irregular,
resampled (or refused) before anything is written; ``write_dataset`` then writes all tests at once.
Errors name the file, the column and the data row (0-based, header excluded).
"""

from __future__ import annotations

import fnmatch
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvid.data.schema import COLUMNS, ETA, NU, RUDDERS, DatasetError, Manifest, TestInfo

# unit -> factor to SI, per quantity
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0},
    "speed": {"m/s": 1.0, "kn": 0.514444, "km/h": 1 / 3.6, "cm/s": 0.01, "ft/s": 0.3048},
    "rate": {"rad/s": 1.0, "deg/s": np.pi / 180.0},
    "length": {"m": 1.0, "cm": 0.01, "mm": 0.001, "ft": 0.3048},
    "angle": {"rad": 1.0, "deg": np.pi / 180.0},
    "shaft": {"rps": 1.0, "rpm": 1 / 60.0, "rad/s": 1 / (2 * np.pi), "hz": 1.0},
}
QUANTITY = {"t": "time", "u": "speed", "v": "speed", "w": "speed", "p": "rate", "q": "rate",
            "r": "rate", "x": "length", "y": "length", "z": "length", "phi": "angle",
            "theta": "angle", "psi": "angle", "delta1": "angle", "delta2": "angle", "n": "shaft"}
# Largest plausible magnitude in SI for a manoeuvring log; beyond it the declared unit is suspect.
PLAUSIBLE_SI = {"speed": 20.0, "rate": 3.5, "phi": np.pi / 2, "theta": np.pi / 2 + 0.1,
                "delta1": 1.0, "delta2": 1.0}
_HINT = {"angle": "deg", "rate": "deg/s", "speed": "cm/s or km/h"}


@dataclass
class ImportSettings:
    columns: dict[str, str] = field(default_factory=dict)  # schema column -> log column
    units: dict[str, str] = field(default_factory=dict)  # schema column -> unit of the log column
    fill: dict[str, float] = field(default_factory=dict)  # constant for an absent non-DOF column
    sample_rate_hz: float | None = None  # resample every log to this rate (None: keep)
    irregular: str = "resample"  # resample | refuse
    irregular_tolerance: float = 0.05  # relative dt deviation that counts as irregular
    min_rows: int = 100
    default_split: str = "train"
    tests: dict[str, dict[str, Any]] = field(default_factory=dict)  # per-file overrides by stem
    pattern: str = "*"

    @classmethod
    def from_config(cls, node) -> ImportSettings:
        from omegaconf import DictConfig, OmegaConf

        data = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)
        known = set(cls.__dataclass_fields__)
        settings = cls(**{k: v for k, v in data.items() if k in known and v is not None})
        settings.validate()
        return settings

    def validate(self) -> None:
        from auvid.config import ConfigError

        for col in list(self.columns) + list(self.units) + list(self.fill):
            if col not in QUANTITY:
                raise ConfigError(f"importer: unknown schema column {col!r} (have {list(QUANTITY)})")
        for col, unit in self.units.items():
            table = UNIT_FACTORS[QUANTITY[col]]
            if str(unit).lower() not in {k.lower() for k in table}:
                raise ConfigError(f"importer.units.{col} = {unit!r}: not one of {list(table)}")
        if self.irregular not in ("resample", "refuse"):
            raise ConfigError(f"importer.irregular = {self.irregular!r}: 'resample' or 'refuse'")
        if self.sample_rate_hz is not None and not self.sample_rate_hz > 0:
            raise ConfigError(f"importer.sample_rate_hz = {self.sample_rate_hz}: must be positive")
        if int(self.min_rows) < 2:
            raise ConfigError(f"importer.min_rows = {self.min_rows}: must be >= 2")
        if self.default_split not in ("train", "validation"):
            raise ConfigError(f"importer.default_split = {self.default_split!r}")


def unit_factor(col: str, unit: str | None) -> float:
    if unit is None:
        return 1.0
    table = {k.lower(): v for k, v in UNIT_FACTORS[QUANTITY[col]].items()}
    return table[str(unit).lower()]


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


def read_log(path: Path):
    import pandas as pd

    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            return pd.read_csv(path)
        if suffix in (".parquet", ".pq"):
            return pd.read_parquet(path)
    except Exception as exc:  # parser errors vary by engine: report them with the file
        raise DatasetError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from exc
    raise DatasetError(f"{path}: unsupported file type {suffix!r} (CSV or Parquet)")


def convert_log(frame, path: Path, settings: ImportSettings):
    """Map one raw log to schema columns in SI; return (table, dofs, notes). Raises DatasetError."""
    import pandas as pd

    where = str(path)
    source = {col: settings.columns.get(col, col) for col in QUANTITY}
    out: dict[str, np.ndarray] = {}
    for col, name in source.items():
        if name not in frame.columns:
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
    if "t" not in out:
        raise DatasetError(f"{where}: missing required column {source['t']!r} (time t)")
    dofs = [c for c in NU if c in out]
    if not dofs:
        raise DatasetError(f"{where}: none of the velocity columns "
                           f"{[source[c] for c in NU]} is present: nothing to model")
    missing = []
    for col in ETA + RUDDERS:
        if col not in out:
            if col in settings.fill:
                out[col] = np.full(len(frame), float(settings.fill[col]))
            else:
                missing.append(source[col])
    if missing:
        raise DatasetError(f"{where}: missing required column(s) {missing}; map them in "
                           "importer.columns or give a constant in importer.fill")
    _check_plausible(out, where, source, settings)
    t = out["t"]
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        kind = "duplicated" if dt[bad[0]] == 0 else "decreasing"
        raise DatasetError(f"{where}: time {source['t']!r} is {kind} at row {int(bad[0]) + 1} "
                           f"(t = {t[bad[0]]:g} then {t[bad[0] + 1]:g})")
    notes: list[str] = []
    out["psi"] = np.unwrap(out["psi"])  # headings logged in [0, 360) jump; the schema's psi is continuous
    out, note = _regularise(out, where, settings)
    if note:
        notes.append(note)
    rows = len(out["t"])
    if rows < int(settings.min_rows):
        raise DatasetError(f"{where}: only {rows} rows after import, fewer than importer.min_rows = "
                           f"{settings.min_rows} (the model window needs more)")
    out["t"] = out["t"] - out["t"][0]
    order = [c for c in COLUMNS if c in out] + (["n"] if "n" in out else [])
    return pd.DataFrame({c: out[c] for c in order}), dofs, notes


def _check_plausible(values: dict[str, np.ndarray], where: str, source, settings) -> None:
    for col, data in values.items():
        q = QUANTITY[col]
        limit = PLAUSIBLE_SI.get(col, PLAUSIBLE_SI.get(q))
        if limit is None:
            continue
        bad = np.flatnonzero(np.abs(data) > limit)
        if bad.size:
            unit = settings.units.get(col) or next(iter(UNIT_FACTORS[q]))
            row = int(bad[0])
            raw = data[row] / unit_factor(col, settings.units.get(col))
            raise DatasetError(
                f"{where}: column {source[col]!r} ({col}) = {raw:g} {unit} at row {row} is implausible "
                f"(|{col}| > {limit:.3g} SI); is the unit {_HINT.get(q, 'wrong')}? "
                f"set importer.units.{col}")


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
                   and p.suffix.lower() in (".csv", ".parquet", ".pq")
                   and fnmatch.fnmatch(p.name, settings.pattern))
    if not files:
        raise FileNotFoundError(f"{input_dir}: no CSV/Parquet logs matching {settings.pattern!r}")
    tables, infos, notes, all_dofs = {}, [], [], []
    for path in files:
        frame = read_log(path)
        table, dofs, log_notes = convert_log(frame, path, settings)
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
            extra={"dofs": dofs, **override}))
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
