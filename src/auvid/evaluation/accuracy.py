"""Table 6 (accuracy per method, mode, validation test, DOF) and Table 7 (zigzag overshoots)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from auvid.data.schema import STATE
from auvid.evaluation.freerun import free_run, one_step, test_arrays
from auvid.evaluation.metrics import improvement_rate, scores

# A DOF "moves" in a test when its standard deviation there is at least this fraction of its
# largest standard deviation over the validation tests (w in a horizontal zigzag does not move).
MOVES_FRACTION = 0.1


@dataclass
class Prediction:
    method: str
    test: str
    one_step_rows: np.ndarray | None = None
    one_step: np.ndarray | None = None  # (N, D)
    free: np.ndarray | None = None  # (T, 12)
    diverged_step: int | None = None
    extra: dict = field(default_factory=dict)


def moving_dofs(tables: dict, dofs: list[str]) -> dict[tuple[str, str], bool]:
    std = {(n, d): float(np.std(f[d].to_numpy(dtype=float))) for n, f in tables.items()
           for d in dofs}
    top = {d: max(std[(n, d)] for n in tables) for d in dofs}
    return {k: v >= MOVES_FRACTION * top[k[1]] and v > 0 for k, v in std.items()}


def predict_all(predictors: dict, meta: dict, tables: dict, modes: list[str]):
    """Predictions of every method on every test: {method: {test: Prediction}}."""
    from auvid.models.ensemble import EnsemblePlant
    from auvid.models.features import Envelope

    out: dict[str, dict[str, Prediction]] = {}
    env = Envelope.from_dict(meta["envelope"])
    names = list(tables)
    for method, pred in predictors.items():
        out[method] = {n: Prediction(method, n) for n in names}
        if "one-step" in modes:
            for n in names:
                rows, y_hat, _ = one_step(pred, tables[n], meta["inputs"], meta["dofs"],
                                          meta["window"])
                out[method][n].one_step_rows, out[method][n].one_step = rows, y_hat
        if "free-running" in modes and method != "persistence":  # a one-step floor only
            plant = EnsemblePlant(pred, meta["inputs"], meta["window"], meta["dt"], env,
                                  meta["dofs"], method)
            arrays = [test_arrays(tables[n]) for n in names]
            trajs, div = free_run(plant, [a[0] for a in arrays], [a[1] for a in arrays])
            for n, tr, d in zip(names, trajs, div, strict=True):
                out[method][n].free, out[method][n].diverged_step = tr, d
    return out


def accuracy_table(preds: dict, tables: dict, dofs: list[str], window: int,
                   reference: str) -> pd.DataFrame:
    moves = moving_dofs(tables, dofs)
    rows = []
    for method, per_test in preds.items():
        for n, p in per_test.items():
            frame = tables[n]
            if p.one_step is not None:
                for j, d in enumerate(dofs):
                    y = frame[d].to_numpy(dtype=float)[p.one_step_rows]
                    rows.append({"method": method, "mode": "one-step", "test": n, "dof": d,
                                 **scores(y, p.one_step[:, j]), "moves": moves[(n, d)],
                                 "reference": reference, "diverged_step": None})
            if p.free is not None:
                sl = slice(window, len(frame))  # rows after the given initial window
                for d in dofs:
                    y = frame[d].to_numpy(dtype=float)[sl]
                    y_hat = p.free[sl, STATE.index(d)]
                    # after a divergence only the simulated prefix is scored (diverged_step
                    # says where it ended)
                    ok = np.isfinite(y_hat)
                    sc = scores(y[ok], y_hat[ok]) if ok.sum() >= 2 else {
                        "rmse": np.nan, "r2": np.nan, "smape": np.nan}
                    rows.append({"method": method, "mode": "free-running", "test": n, "dof": d,
                                 **sc, "moves": moves[(n, d)], "reference": reference,
                                 "diverged_step": p.diverged_step})
    return pd.DataFrame(rows)


def summary_table(acc: pd.DataFrame) -> pd.DataFrame:
    """Mean over the validation tests per reference, method, mode and DOF (Table 6's layout)."""
    keys = [k for k in ("reference", "method", "mode", "dof") if k in acc.columns]
    return acc.groupby(keys, sort=False)[["rmse", "r2", "smape"]].mean().reset_index()


def improvement_table(acc: pd.DataFrame, pairs) -> pd.DataFrame:
    """Improvement rates (%) of method a over b: metric means over DOFs that move and tests."""
    rows = []
    moving = acc[acc["moves"]]
    for a, b in pairs:
        for mode in moving["mode"].unique():
            ma = moving[(moving.method == a) & (moving["mode"] == mode)]
            mb = moving[(moving.method == b) & (moving["mode"] == mode)]
            if ma.empty or mb.empty:
                continue
            row = {"a": a, "b": b, "mode": mode}
            for metric in ("rmse", "r2", "smape"):
                row[f"{metric}_improvement_pct"] = 100.0 * improvement_rate(
                    metric, float(ma[metric].mean()), float(mb[metric].mean()))
            rows.append(row)
    return pd.DataFrame(rows, columns=["a", "b", "mode", "rmse_improvement_pct",
                                       "r2_improvement_pct", "smape_improvement_pct"])


def overshoot_table(preds: dict, tables: dict, manifest, reference: str,
                    truth_tables: dict | None = None) -> pd.DataFrame:
    """Table 7: first and second overshoot angles of the zigzags, free-running vs the data."""
    from auvid.data.schema import COLUMNS
    from auvid.vehicle.maneuvers import maneuver_metrics

    rows = []
    for n, frame in tables.items():
        info = manifest.test(n)
        if info.kind not in ("hzz", "vzz") or info.check_deg is None:
            continue
        ref = maneuver_metrics(frame, info.kind, info.check_deg)
        refs = [(f"data ({reference})", ref)]
        if truth_tables and n in truth_tables:
            refs.append(("truth", maneuver_metrics(truth_tables[n], info.kind, info.check_deg)))
        for label, m in refs:
            rows.append(_osa_row(label, n, info.kind, m, ref))
        for method, per_test in preds.items():
            p = per_test[n]
            if p.free is None:
                continue
            if p.diverged_step is not None:
                rows.append({"method": method, "test": n, "kind": info.kind,
                             "first_osa_deg": np.nan, "first_osa_error_pct": np.nan,
                             "second_osa_deg": np.nan, "second_osa_error_pct": np.nan,
                             "note": f"diverged at step {p.diverged_step}"})
                continue
            sim = frame.copy()
            for j, c in enumerate(STATE):
                sim[c] = p.free[:, j]
            assert set(COLUMNS) <= set(sim.columns)
            row = _osa_row(method, n, info.kind, maneuver_metrics(sim, info.kind, info.check_deg),
                           ref)
            if not np.isfinite(row["first_osa_deg"]):
                angle = "heading" if info.kind == "hzz" else "pitch"
                row["note"] = (f"no overshoot: the simulated {angle} change never passed the "
                               f"{info.check_deg:g} deg check angle, or never turned back, under the "
                               "recorded rudders")
            rows.append(row)
    return pd.DataFrame(rows, columns=["method", "test", "kind", "first_osa_deg",
                                       "first_osa_error_pct", "second_osa_deg",
                                       "second_osa_error_pct", "note"])


def _osa_row(method, test, kind, m, ref) -> dict:
    row = {"method": method, "test": test, "kind": kind, "note": ""}
    for key, name in (("first_overshoot_deg", "first"), ("second_overshoot_deg", "second")):
        v, r = m.get(key), ref.get(key)
        row[f"{name}_osa_deg"] = np.nan if v is None else v
        row[f"{name}_osa_error_pct"] = (100.0 * (v - r) / abs(r)) if (
            v is not None and r not in (None, 0)) else np.nan
    return row
