"""The declared units judged by the signals themselves (``check_consistency``): each Euler angle
against the integral of its rates, the heading against the course over ground of the x, y track,
and the speed against the track's length; a contradiction names the column and the unit that fits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from auvid.data.schema import DatasetError
from auvid.data.units import QUANTITY, UNIT_FACTORS, normalise_unit

if TYPE_CHECKING:
    from auvid.data.import_settings import ImportSettings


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
        sign, name = normalise_unit(declared) if declared else (1.0, None)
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
