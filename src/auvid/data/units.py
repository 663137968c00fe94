"""The units an imported log may declare: their factors to SI, the spellings real logs use, and
the checks of a declared unit by the values' magnitudes (a rudder of 20 "rad", a heading wrapped in
degrees but declared radians).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvid.data.schema import DatasetError

if TYPE_CHECKING:
    from auvid.data.import_settings import ImportSettings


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
UNIT_HINT = {"angle": "deg", "rate": "deg/s", "speed": "cm/s or km/h"}


def normalise_unit(unit: str) -> tuple[float, str]:
    """(sign, canonical name) of a configured unit such as '-deg/s' or 'Knots'."""
    text = str(unit).strip()
    sign = -1.0 if text.startswith("-") else 1.0
    name = text.lstrip("+-").strip().lower().replace(" ", "")
    return sign, UNIT_ALIASES.get(name, name)


def unit_factor(col: str, unit: str | None) -> float:
    """Factor from ``unit`` of schema column ``col`` to SI (None: the column is in SI)."""
    if unit is None:
        return 1.0
    sign, name = normalise_unit(unit)
    return sign * UNIT_FACTORS[QUANTITY[col]][name]


def check_plausible(values: dict[str, np.ndarray], where: str, settings: ImportSettings) -> None:
    """Refuse a value beyond ``PLAUSIBLE_SI``: its declared unit is likely wrong."""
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
                f"implausible (|{col}| > {limit:.3g} SI); is the unit {UNIT_HINT.get(q, 'wrong')}? "
                f"set importer.units.{col}")


def check_heading_wraps(out, where: str, settings: ImportSettings) -> None:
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
