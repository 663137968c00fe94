"""Table 6 (accuracy per method, seed, mode, validation test, DOF) and Table 7 (zigzag overshoots).

A free run that the plant stopped early (it left the training envelope, or went NaN) is scored
on the simulated part only and marked ``complete = False`` with its ``stop_step`` and
``stop_reason``; summaries average complete runs only and count the stopped ones beside them.
Every plant is given the logged rudders (and the logged propeller speed, where its models take
it); those beyond the range a method was trained on are reported per run (``rudder_excess_deg``,
``n_excess_rps``) and, only with ``saturate_rudders``, saturated there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from auvid.data.schema import RUDDERS, STATE
from auvid.evaluation.freerun import free_run, one_step, test_arrays
from auvid.evaluation.metrics import improvement_rate, scores

# A DOF "moves" in a test when its standard deviation there is at least this fraction of its
# largest standard deviation over the validation tests (w in a horizontal zigzag does not move).
MOVES_FRACTION = 0.1
KEYS = ["reference", "method", "seed", "mode", "test", "dof"]


@dataclass
class Prediction:
    method: str
    test: str
    seed: int | None = None
    one_step_rows: np.ndarray | None = None
    one_step: np.ndarray | None = None  # (N, D)
    free: np.ndarray | None = None  # (T, 12)
    stop_step: int | None = None
    stop_reason: str = ""
    rudder_excess_deg: np.ndarray = field(default_factory=lambda: np.zeros(2))
    n_excess: float | None = None  # rps beyond the trained range; None: the model has no n input


def moving_dofs(tables: dict, dofs: list[str]) -> dict[tuple[str, str], bool]:
    std = {(n, d): float(np.std(f[d].to_numpy(dtype=float))) for n, f in tables.items()
           for d in dofs}
    top = {d: max(std[(n, d)] for n in tables) for d in dofs}
    return {k: v >= MOVES_FRACTION * top[k[1]] and v > 0 for k, v in std.items()}


def predict_all(predictors: dict, meta: dict, tables: dict, modes: list[str],
                saturate_rudders: bool = False):
    """Predictions of every (method, seed) on every test: {(method, seed): {test: Prediction}}.
    ``predictors``: {(method, seed): (predictor, envelope)}."""
    from auvid.models.ensemble import EnsemblePlant
    from auvid.progress import Progress

    out: dict[tuple, dict[str, Prediction]] = {}
    names = list(tables)
    bar = Progress("evaluate", f"models over {len(names)} validation tests", len(predictors),
                   unit="model")
    for (method, seed), (pred, envelope) in predictors.items():
        preds = {n: Prediction(method, n, seed) for n in names}
        out[(method, seed)] = preds
        if "one-step" in modes:
            for n in names:
                rows, y_hat, _ = one_step(pred, tables[n], meta["inputs"], meta["dofs"],
                                          meta["window"])
                preds[n].one_step_rows, preds[n].one_step = rows, y_hat
        if "free-running" in modes and method != "persistence":  # a one-step floor only
            plant = EnsemblePlant(pred, meta["inputs"], meta["window"], meta["dt"], envelope,
                                  meta["dofs"], method, saturate_rudders)
            arrays = [test_arrays(tables[n], plant.actuators) for n in names]
            run = free_run(plant, [a[0] for a in arrays], [a[1] for a in arrays])
            for i, n in enumerate(names):
                p = preds[n]
                p.free, p.stop_step, p.stop_reason = run.trajectories[i], run.stop_step[i], \
                    run.stop_reason[i]
                p.rudder_excess_deg = run.rudder_excess_deg[i]
                if len(plant.actuators) > len(RUDDERS):  # the propeller speed, an input like a rudder
                    p.n_excess = run.n_excess[i]
        bar.update(1, note=f"{method}" + ("" if seed is None else f" s{seed}"))
    bar.close()
    return out


def accuracy_table(preds: dict, tables: dict, dofs: list[str], window: int,
                   reference: str) -> pd.DataFrame:
    moves = moving_dofs(tables, dofs)
    rows = []
    for (method, seed), per_test in preds.items():
        for n, p in per_test.items():
            frame = tables[n]
            base = {"reference": reference, "method": method, "seed": seed, "test": n}
            if p.one_step is not None:
                for j, d in enumerate(dofs):
                    y = frame[d].to_numpy(dtype=float)[p.one_step_rows]
                    rows.append(base | {"mode": "one-step", "dof": d,
                                        **scores(y, p.one_step[:, j]), "moves": moves[(n, d)],
                                        "complete": True, "stop_step": None, "stop_reason": "",
                                        "rudder_excess_deg": 0.0})
            if p.free is not None:
                sl = slice(window, len(frame))  # rows after the given initial window
                for d in dofs:
                    y = frame[d].to_numpy(dtype=float)[sl]
                    y_hat = p.free[sl, STATE.index(d)]
                    ok = np.isfinite(y_hat)  # a stopped run: its simulated prefix only
                    sc = scores(y[ok], y_hat[ok]) if ok.sum() >= 2 else {
                        "rmse": np.nan, "r2": np.nan, "smape": np.nan}
                    rows.append(base | {"mode": "free-running", "dof": d, **sc,
                                        "moves": moves[(n, d)],
                                        "complete": p.stop_step is None,
                                        "stop_step": p.stop_step, "stop_reason": p.stop_reason,
                                        "rudder_excess_deg": float(np.max(p.rudder_excess_deg)),
                                        **({} if p.n_excess is None
                                           else {"n_excess_rps": float(p.n_excess)})})
    return pd.DataFrame(rows)


def summary_table(acc: pd.DataFrame) -> pd.DataFrame:
    """Table 6's layout: per reference, method, mode and DOF, the mean over the validation tests
    of each seed (complete runs only), then the median and range over the seeds; ``stopped``
    counts the (seed, test) runs left out because the plant stopped them."""
    if acc.empty:
        return pd.DataFrame()
    keys = ["reference", "method", "mode", "dof"]
    done = acc[acc["complete"]]
    per_seed = done.groupby(keys + ["seed"], sort=False, dropna=False)[["rmse", "r2", "smape"]] \
        .mean().reset_index()
    g = per_seed.groupby(keys, sort=False)
    out = g[["rmse", "r2", "smape"]].median()
    for m in ("rmse", "r2", "smape"):
        out[f"{m}_min"] = g[m].min()
        out[f"{m}_max"] = g[m].max()
    out["seeds"] = g["seed"].nunique(dropna=False)
    stopped = acc[~acc["complete"]].groupby(keys, sort=False)["test"].count()
    out = out.join(stopped.rename("stopped"), how="outer").reset_index()
    out["stopped"] = out["stopped"].fillna(0).astype(int)
    out["seeds"] = out["seeds"].fillna(0).astype(int)  # 0: every run of that key stopped
    return out


def improvement_table(acc: pd.DataFrame, pairs) -> pd.DataFrame:
    """Improvement rates (%) of method a over b: per seed the metric mean over DOFs that move and
    tests (complete runs), then the median over seeds; unpaired seeds are compared as given."""
    rows = []
    moving = acc[acc["moves"] & acc["complete"]]
    for a, b in pairs:
        for mode in moving["mode"].unique():
            ma = moving[(moving.method == a) & (moving["mode"] == mode)]
            mb = moving[(moving.method == b) & (moving["mode"] == mode)]
            if ma.empty or mb.empty:
                continue
            row = {"a": a, "b": b, "mode": mode}
            for metric in ("rmse", "r2", "smape"):
                va = ma.groupby("seed", dropna=False)[metric].mean().median()
                vb = mb.groupby("seed", dropna=False)[metric].mean().median()
                row[f"{metric}_improvement_pct"] = 100.0 * improvement_rate(metric, float(va),
                                                                            float(vb))
            rows.append(row)
    return pd.DataFrame(rows, columns=["a", "b", "mode", "rmse_improvement_pct",
                                       "r2_improvement_pct", "smape_improvement_pct"])


def free_frame(frame: pd.DataFrame, p) -> pd.DataFrame:
    """The test's ``frame`` with the free run's states of ``p`` in place of the recorded ones (the
    data's columns only: a DOF the data lack is not added), cut after the step the plant stopped
    at."""
    sim = frame.copy()
    for j, c in enumerate(STATE):
        if c in sim.columns:
            sim[c] = p.free[:, j]
    return sim if p.stop_step is None else sim.iloc[:p.stop_step + 1]


def overshoot_table(preds: dict, tables: dict, manifest, reference: str,
                    truth_tables: dict | None = None) -> pd.DataFrame:
    """Table 7: first and second overshoot angles of the zigzags, free-running vs the data, per
    (method, seed). A run the plant stopped is measured on its simulated part: an overshoot it
    reached before stopping counts, one it did not reach is missing (the note says why)."""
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
            rows.append(_osa_row(label, None, n, info.kind, m, ref))
        for (method, seed), per_test in preds.items():
            p = per_test[n]
            if p.free is None:
                continue
            row = _osa_row(method, seed, n, info.kind,
                           maneuver_metrics(free_frame(frame, p), info.kind, info.check_deg), ref)
            angle = "heading" if info.kind == "hzz" else "pitch"
            if p.stop_step is not None:
                row["note"] = (f"stopped at step {p.stop_step} ({p.stop_reason.split(':')[0]}); "
                               "overshoots reached before that are measured")
            elif not np.isfinite(row["first_osa_deg"]):
                row["note"] = (f"no overshoot: the simulated {angle} change never passed the "
                               f"{info.check_deg:g} deg check angle, or never turned back, under the "
                               "recorded rudders")
            rows.append(row)
    return pd.DataFrame(rows, columns=["method", "seed", "test", "kind", "first_osa_deg",
                                       "first_osa_error_pct", "second_osa_deg",
                                       "second_osa_error_pct", "note"])


def _osa_row(method, seed, test, kind, m, ref) -> dict:
    row = {"method": method, "seed": seed, "test": test, "kind": kind, "note": ""}
    for key, name in (("first_overshoot_deg", "first"), ("second_overshoot_deg", "second")):
        v, r = m.get(key), ref.get(key)
        row[f"{name}_osa_deg"] = np.nan if v is None else v
        row[f"{name}_osa_error_pct"] = (100.0 * (v - r) / abs(r)) if (
            v is not None and r not in (None, 0)) else np.nan
    return row


TURNING = ("advance_m", "transfer_m", "tactical_diameter_m", "steady_turn_rate_deg_s")


def turning_table(preds: dict, tables: dict, manifest, reference: str) -> pd.DataFrame:
    """Turning-circle metrics (advance, transfer, tactical diameter, steady turn rate; ITTC, see
    ``auvid.vehicle.maneuvers.turning_metrics``) of the free runs against the data, per turning
    test and (method, seed), with the error in % of the data's. A stopped run is measured on its
    simulated part: a metric it did not reach is missing, and its steady turn rate too (the note
    says so)."""
    from auvid.vehicle.maneuvers import turning_metrics

    def metrics(frame) -> dict:
        col = {c: frame[c].to_numpy(dtype=float) for c in ("t", "x", "y", "u", "v", "delta1")}
        return turning_metrics(col["t"], col["x"], col["y"], np.unwrap(frame["psi"].to_numpy(float)),
                               col["u"], col["v"], col["delta1"])

    rows = []
    for n, frame in tables.items():
        if manifest.test(n).kind != "turning":
            continue
        ref = metrics(frame)
        rows.append(_turning_row(f"data ({reference})", None, n, ref, ref, ""))
        for (method, seed), per_test in preds.items():
            p = per_test[n]
            if p.free is None:
                continue
            sim = free_frame(frame, p)
            note = ""
            if p.stop_step is not None:
                note = (f"stopped at step {p.stop_step} ({p.stop_reason.split(':')[0]}); metrics "
                        "reached before that are measured, no steady turn rate")
            m = metrics(sim) if len(sim) > 2 else dict.fromkeys(TURNING)
            if p.stop_step is not None:
                m["steady_turn_rate_deg_s"] = None
            rows.append(_turning_row(method, seed, n, m, ref, note))
    return pd.DataFrame(rows, columns=["method", "seed", "test", *[c for k in TURNING for c in
                                                                   (k, f"{k}_error_pct")], "note"])


def _turning_row(method, seed, test, m, ref, note) -> dict:
    row = {"method": method, "seed": seed, "test": test, "note": note}
    for key in TURNING:
        v, r = m.get(key), ref.get(key)
        row[key] = np.nan if v is None else v
        row[f"{key}_error_pct"] = (100.0 * (v - r) / abs(r)) if (
            v is not None and r not in (None, 0)) else np.nan
    return row


def free_running_score(acc: pd.DataFrame, reference: str) -> pd.DataFrame:
    """Per (method, seed, DOF): the free-running RMSE against ``reference`` divided by the
    reference's spread, averaged over the tests where the DOF moves; a stopped run scores inf.
    Lower is better; what the registry's champion is chosen by."""
    fr = acc[(acc["mode"] == "free-running") & (acc["reference"] == reference) & acc["moves"]]
    if fr.empty:
        return pd.DataFrame(columns=["method", "seed", "dof", "score"])
    fr = fr.assign(score=np.where(fr["complete"], np.sqrt(np.clip(1.0 - fr["r2"], 0, None)), np.inf))
    return fr.groupby(["method", "seed", "dof"], dropna=False)["score"].mean().reset_index()
