"""The dataset contract shared by every stage.

A dataset is a folder with ``manifest.json`` and one Parquet table per test (``<name>.parquet``).
Columns, SI units, NED earth frame (z down), body frame (x forward, y starboard, z down), angles in rad:

====================  =======  =====================================================
column                unit     meaning
====================  =======  =====================================================
``t``                 s        time from the start of the test, strictly increasing
``u v w``             m/s      surge, sway, heave velocity (body)
``p q r``             rad/s    roll, pitch, yaw rate (body)
``x y z``             m        north, east, down position (earth)
``phi theta psi``     rad      roll, pitch, yaw (Euler zyx)
``delta1 delta2``     rad      vertical rudder (heading), horizontal rudder (depth)
``n``                 rps      propeller speed (optional)
====================  =======  =====================================================

The manifest records, per test: name, kind, split (train/validation), rudder and check angles,
sampling rate, and for the dataset: vehicle, seed, noise settings, the DOFs present, and provenance.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

NU = ("u", "v", "w", "p", "q", "r")  # body velocities, the six identified DOFs
POSITION = ("x", "y", "z")
ATTITUDE = ("phi", "theta", "psi")
ETA = POSITION + ATTITUDE
RUDDERS = ("delta1", "delta2")
STATE = NU + ETA  # the 12-vector every plant steps: [u v w p q r x y z phi theta psi]
COLUMNS = ("t",) + NU + ETA + RUDDERS
OPTIONAL_COLUMNS = ("n",)
UNITS = {"t": "s", "u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s",
         "x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad",
         "delta1": "rad", "delta2": "rad", "n": "rps"}
KINDS = ("hzz", "vzz", "turning", "custom")
SPLITS = ("train", "validation")
MANIFEST = "manifest.json"
SCHEMA_VERSION = 1


AUTO = "auto"  # a setting (denoise.channels, model.inputs) read from the manifest's DOFs
# the earth-frame coordinate each body velocity drives: eta_i is integrated iff its DOF is modelled
# (x and y by surge and sway together; a surge-sway-yaw(-roll) vehicle integrates x, y, psi, phi)
ETA_DOF = {"x": ("u", "v"), "y": ("u", "v"), "z": ("w",), "phi": ("p",), "theta": ("q",),
           "psi": ("r",)}


def auto_channels(dofs) -> list[str]:
    """``denoise.channels: auto``: the linear velocities among ``dofs`` (the DVL's u, v, w)."""
    return [d for d in ("u", "v", "w") if d in dofs]


def auto_inputs(dofs, actuators=()) -> list[str]:
    """``model.inputs: auto``: the DOFs, the attitude angles of their restoring terms (phi with
    roll p, theta with pitch q), the rudders that act on them (delta1 on sway/yaw, delta2 on
    heave/pitch) and the optional ``actuators`` named (the propeller speed n, where the training
    tests vary it: ``varying_actuators``); for all six DOFs and a constant propeller
    ``[u, v, w, p, q, r, phi, theta, delta1, delta2]``."""
    present = set(dofs)
    return ([d for d in NU if d in present]
            + [a for a, d in (("phi", "p"), ("theta", "q")) if d in present]
            + [r for r, on in (("delta1", {"v", "r"}), ("delta2", {"w", "q"})) if on & present]
            + [a for a in OPTIONAL_COLUMNS if a in actuators])


def varying_actuators(frames) -> list[str]:
    """The optional actuator columns (the propeller speed n) that every table of ``frames`` has
    and whose value is not the same throughout them: a constant one tells a model nothing."""
    frames = list(frames)
    out = []
    for c in OPTIONAL_COLUMNS:
        if not frames or not all(c in f.columns for f in frames):
            continue
        values = np.concatenate([f[c].to_numpy(dtype=float) for f in frames])
        if values.size and np.ptp(values) > 0:
            out.append(c)
    return out


def integrated_eta(dofs) -> np.ndarray:
    """(6,) bool: which of ``ETA`` the kinematics integrate for a vehicle modelling ``dofs``."""
    present = set(dofs)
    return np.array([set(ETA_DOF[e]) <= present for e in ETA])


class DatasetError(ValueError):
    """A dataset or log that breaks the contract; the message names file, column and row."""


@dataclass
class TestInfo:
    name: str
    kind: str  # hzz | vzz | turning | custom
    split: str  # train | validation
    rudder_deg: float | None = None  # commanded rudder amplitude (signed for turning tests)
    check_deg: float | None = None  # heading (hzz) or pitch (vzz) check angle
    duration_s: float | None = None
    sample_rate_hz: float | None = None
    rows: int | None = None
    source: str | None = None  # file a test was imported from
    extra: dict[str, Any] = field(default_factory=dict)

    __test__ = False  # not a pytest test class


@dataclass
class Manifest:
    tests: list[TestInfo]
    vehicle: str = "unknown"
    sample_rate_hz: float = 25.0
    dofs: list[str] = field(default_factory=lambda: list(NU))
    seed: int | None = None
    noise: dict[str, Any] = field(default_factory=dict)
    source: str = "simulate"  # simulate | import | denoise
    extra: dict[str, Any] = field(default_factory=dict)
    schema_version: int = SCHEMA_VERSION

    def names(self, split: str | None = None) -> list[str]:
        return [t.name for t in self.tests if split is None or t.split == split]

    def test(self, name: str) -> TestInfo:
        for t in self.tests:
            if t.name == name:
                return t
        raise KeyError(f"no test {name!r} in manifest (have {self.names()})")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Manifest:
        data = dict(data)
        data["tests"] = [TestInfo(**t) for t in data.get("tests", [])]
        return cls(**data)


def check_table(frame, name: str, dofs: list[str] | None = None) -> None:
    """Raise ``DatasetError`` unless ``frame`` follows the schema (columns, finite values, time)."""
    required = [c for c in COLUMNS if c not in NU or dofs is None or c in dofs]
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise DatasetError(f"{name}: missing column(s) {missing}")
    for col in required + [c for c in OPTIONAL_COLUMNS if c in frame.columns]:
        values = frame[col].to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise DatasetError(f"{name}: column {col!r} has NaN/inf at row {int(bad[0])} "
                               f"({bad.size} rows in all)")
    dt = np.diff(frame["t"].to_numpy(dtype=float))
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        raise DatasetError(f"{name}: time 't' is not strictly increasing at row {int(bad[0]) + 1}")


def write_dataset(folder: Path, manifest: Manifest, tables: dict[str, Any]) -> Path:
    """Write a whole dataset atomically: the folder appears complete or not at all."""
    from auvid.artifacts import atomic_dir

    if set(tables) != set(manifest.names()):
        raise DatasetError(f"tables {sorted(tables)} do not match manifest tests {manifest.names()}")
    with atomic_dir(Path(folder)) as staging:
        for name, frame in tables.items():
            check_table(frame, f"{folder}/{name}", manifest.dofs)
            frame.to_parquet(staging / f"{name}.parquet", index=False)
        (staging / MANIFEST).write_text(json.dumps(manifest.to_dict(), indent=2) + "\n")
    return Path(folder)


def read_manifest(folder: Path) -> Manifest:
    path = Path(folder) / MANIFEST
    placeholder = Path(folder) / "NOT_RUN.txt"  # auvid.artifacts.write_placeholders
    if not path.is_file() and placeholder.is_file():
        raise DatasetError(f"{folder} holds no dataset: {placeholder.read_text().strip()} (point "
                           "paths.raw at your imported logs, or switch the stage on)")
    if not path.is_file():
        raise DatasetError(f"{folder}: no {MANIFEST} - not a dataset folder (run `auvid simulate` "
                           "or `auvid import` first)")
    try:
        return Manifest.from_dict(json.loads(path.read_text()))
    except (json.JSONDecodeError, TypeError) as exc:
        raise DatasetError(f"{path}: malformed manifest: {exc}") from exc


def read_dataset(folder: Path, split: str | None = None):
    """Return ``(manifest, {name: DataFrame})``, optionally only one split."""
    import pandas as pd

    folder = Path(folder)
    manifest = read_manifest(folder)
    tables = {}
    for name in manifest.names(split):
        path = folder / f"{name}.parquet"
        if not path.is_file():
            raise DatasetError(f"{path}: listed in the manifest but missing")
        tables[name] = pd.read_parquet(path)
    return manifest, tables


def column_array(frame, col: str) -> np.ndarray:
    """A writable float64 copy of one column (pandas 3 hands out read-only views)."""
    return frame[col].to_numpy(dtype=float, copy=True)
