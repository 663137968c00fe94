"""The paper's claims, checked one by one against the study's result tables.

Each claim is one small function ``claim(tables) -> Claim``: ``tables`` maps a CSV name (without
``.csv``) to its DataFrame, as :func:`load_tables` reads them. The function states the paper's
value, computes ours from the tables and gives a verdict by the rule written in its ``rule`` text:

- ``holds`` / ``does not hold``: the rule was applied to our data;
- ``no model simulates``: a rule that ranks models by their free runs found every compared model
  worse than the data's mean (free-running R2 below 0) in every cell it reads, so a ranking would
  rank failures (the reason says what the rule alone would give);
- ``not comparable``: a table or column the rule needs is missing (the reason names it).

Replicated runs: where a table has a ``seed`` column, a rule computes its statistic per seed and
reports the median with the min-max range over seeds; the verdict applies the rule to the median.
A row without a seed (a method trained once, such as the physics model) is one run: it stands in
every seed's comparison (:func:`every_seed`), so its value is its own median over seeds. A table
without ``seed`` is one run. Which tables and columns the rules read is written once, in
``TABLES`` and ``COLUMNS`` below, so a renamed column is changed in one place.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from auvid.artifacts import is_placeholder
from auvid.reporting import paper

HOLDS, FAILS, NOT_COMPARABLE = "holds", "does not hold", "not comparable"
NO_MODEL_SIMULATES = "no model simulates"
VERDICTS = (HOLDS, FAILS, NO_MODEL_SIMULATES, NOT_COMPARABLE)
SEED = "seed"

# The CSV (under paths.tables, without .csv) each rule reads, and the stage that writes it.
TABLES: dict[str, tuple[str, str]] = {
    "threshold": ("table_denoise_threshold_verdict", "denoise"),
    "basis": ("table1_denoise_by_basis", "denoise"),
    "hpo": ("sampler_hpo", "tune"),
    "benchmark": ("sampler_benchmark", "benchmark-samplers"),
    "accuracy": ("table6_accuracy", "evaluate"),
    "overshoot": ("table7_overshoot", "evaluate"),
    "planning": ("table8_planning", "plan"),
    "following": ("following_errors", "follow"),
}

# Column names per table (role -> column), and the values that select rows.
COLUMNS: dict[str, dict[str, str]] = {
    "threshold": {"where": "where", "channel": "channel", "against": "against",
                  "hard": "snr_hard", "soft": "snr_soft", "improved": "snr_improved"},
    "basis": {"channel": "channel", "basis": "basis", "level": "level", "snr_truth": "snr_truth",
              "snr_noisy": "snr"},
    "hpo": {"sampler": "sampler", "dof": "dof", "value": "best_value", "untuned": "untuned_value"},
    "benchmark": {"function": "function", "optimiser": "optimiser", "value": "median_final",
                  "shifted": "shifted", "dim": "dim"},
    "accuracy": {"method": "method", "mode": "mode", "test": "test", "dof": "dof",
                 "metric": "rmse", "r2": "r2", "moves": "moves", "reference": "reference",
                 "diverged": "stop_step"},
    "overshoot": {"method": "method", "test": "test", "first": "first_osa_error_pct",
                  "second": "second_osa_error_pct"},
    "planning": {"planner": "planner", "distance": "total_distance_m", "waypoints": "waypoints",
                 "los_checks": "los_checks", "time": "planning_time_s"},
    "following": {"plant": "plant", "guidance": "guidance", "current": "current_kn",
                  "reached": "reached", "e_y": "rms_e_y_m", "e_z": "rms_e_z_m"},
}

DBO_DTCN, DTCN = "dbo-dtcn", "dtcn"
HYBRID, MECHANISTIC = "hybrid", "mechanistic"  # our grey-box model; the physics model it extends
REFERENCE_METHODS = ("truth-ceiling",)  # Table 6 rows that score the truth, not a model
PAPER_BASELINES = {"dtcn": "DTCN", "svr": "SVM", "rf": "RF"}  # our method name -> the paper's
FREE_RUNNING = "free-running"
REFERENCES = ("truth", "denoised")  # headline reference first: free-running against the truth
NOT_MODELS = ("data", "truth")  # Table 7 rows that are references, not identified models
PAPER_OPTIMISERS = ("dbo", "pso", "woa", "rime", "ssa", "gwo", "hho", "bwo")  # Figure 9
PAPER_FUNCTIONS = ("F1", "F2", "F3", "F4", "F5", "F6")
LEARNED_PLANT, PAPER_GUIDANCE = "learned", "los"
# Two runs of one commit gave tuning objectives 2 % apart (2.788e-4 vs 2.729e-4 for the same
# hyperparameters of DOF u, parallel trials): a smaller effect is not told apart from noise.
MIN_EFFECT = 0.02
SAME_DISTANCE = 0.01  # Lazy Theta* "as short as" Theta*: within 1 %


class NoData(LookupError):
    """A table, column or row a rule needs is missing; the message says which."""


@dataclass(frozen=True)
class Claim:
    key: str
    where: str  # the paper's table or figure
    claim: str  # what the paper says, in a few words
    paper: str  # the paper's number
    ours: str
    verdict: str
    reason: str
    rule: str  # how the verdict is computed
    section: str  # the report section that shows the data

    def row(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Spread:
    """A statistic over seeds (one value for an unreplicated table)."""

    values: tuple[float, ...]

    @property
    def median(self) -> float:
        finite = [v for v in self.values if not math.isnan(v)]
        return float(np.median(finite)) if finite else math.nan

    def text(self, fmt: Callable[[float], str]) -> str:
        if len(self.values) == 1:
            return fmt(self.values[0])
        return (f"{fmt(self.median)} (median; {fmt(min(self.values))} to {fmt(max(self.values))} "
                f"over {len(self.values)} seeds)")


def seeded(frame: pd.DataFrame) -> bool:
    """Whether any row of ``frame`` carries a seed."""
    return SEED in frame.columns and bool(frame[SEED].notna().any())


def every_seed(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with each row that has no seed (a method trained once) repeated under every seed
    of the table, so that each seed's rows compare every method; as is where no row has a seed."""
    if not seeded(frame) or frame[SEED].notna().all():
        return frame
    once = frame[frame[SEED].isna()]
    copies = [once.assign(**{SEED: s}) for s in sorted(frame[SEED].dropna().unique())]
    return pd.concat([frame[frame[SEED].notna()], *copies], ignore_index=True)


def per_seed(frame: pd.DataFrame, stat: Callable[[pd.DataFrame], float]) -> Spread:
    """``stat`` of each seed's rows, the rows without a seed joining every seed's (the whole table
    as one run where no row has a seed)."""
    if seeded(frame):
        return Spread(tuple(float(stat(g)) for _, g in every_seed(frame).groupby(SEED, sort=True)))
    return Spread((float(stat(frame)),))


def n_seeds(frame: pd.DataFrame) -> int:
    return int(frame[SEED].nunique()) if seeded(frame) else 1


def load_tables(folder: Path) -> dict[str, pd.DataFrame]:
    """Every ``*.csv`` under ``folder`` by file stem, less the placeholders of switched-off
    stages (``auvid.artifacts.write_placeholders``)."""
    frames = {p.stem: pd.read_csv(p) for p in sorted(Path(folder).glob("*.csv"))}
    return {k: f for k, f in frames.items() if not is_placeholder(f)}


def table(tables: Mapping[str, pd.DataFrame], key: str, roles: tuple[str, ...]) -> pd.DataFrame:
    """The table of ``key`` with the columns of ``roles``, renamed to the role names."""
    name, stage = TABLES[key]
    frame = tables.get(name)
    if frame is None:
        raise NoData(f"{name}.csv is missing: stage {stage} did not write it")
    cols = COLUMNS[key]
    lacking = [cols[r] for r in roles if cols[r] not in frame.columns]
    if lacking:
        raise NoData(f"{name}.csv has no column {', '.join(lacking)}")
    keep = {cols[r]: r for r in cols if cols[r] in frame.columns}
    out = frame.rename(columns=keep)
    return out[[*keep.values(), *([SEED] if SEED in frame.columns else [])]]


def _truthy(series: pd.Series) -> pd.Series:
    return series.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0", "yes"))


def _below(x: float, whose: str) -> str:
    """A relative reduction as words: 0.2 -> '20 % below DTCN's'."""
    if not math.isfinite(x):
        return f"{'far below' if x > 0 else 'far above'} {whose}"
    size = f"{abs(x):.1%}" if abs(x) < 0.1 else f"{abs(x):.0%}"
    return f"{size} {'below' if x >= 0 else 'above'} {whose}"


RULES: list[Callable[[Mapping[str, pd.DataFrame]], Claim]] = []


def rule(*, key: str, where: str, claim: str, paper: str, rule: str, section: str):
    """Register a claim: the body returns ``(ours, verdict, reason)`` or raises ``NoData``."""

    def wrap(body):
        @functools.wraps(body)
        def check(tables: Mapping[str, pd.DataFrame]) -> Claim:
            try:
                ours, verdict, reason = body(tables)
            except NoData as exc:
                ours, verdict, reason = "-", NOT_COMPARABLE, f"no data: {exc}"
            return Claim(key, where, claim, paper, ours, verdict, reason, rule, section)

        RULES.append(check)
        return check

    return wrap


def check_all(tables: Mapping[str, pd.DataFrame]) -> list[Claim]:
    """Every registered claim, in the paper's order."""
    return [check(tables) for check in RULES]


def claims_frame(claims: list[Claim]) -> pd.DataFrame:
    return pd.DataFrame([c.row() for c in claims])


# -- Table 1 -------------------------------------------------------------------------------------
@rule(key="threshold", where="Table 1, Fig. 1",
      claim="The improved threshold function denoises better than the hard and soft ones",
      paper="no number (Fig. 1: hard oscillates, soft is biased)",
      rule="At the study's chosen basis and level, the improved function's SNR minus the better "
           "of hard and soft, in every denoised channel, scored against the clean truth (against "
           "the noisy record where there is no truth); holds if that margin is positive in every "
           "channel.",
      section="denoising")
def improved_threshold(tables):
    t = table(tables, "threshold", ("where", "channel", "against", "hard", "soft", "improved"))
    picked = t[t["where"] == "pick"]
    if picked.empty:
        raise NoData("no rows for the chosen basis and level (where = pick)")
    against = "truth" if (picked["against"] == "truth").any() else "noisy"
    rows = picked[picked["against"] == against].copy()
    rows["margin"] = rows["improved"] - rows[["hard", "soft"]].max(axis=1)
    worst = per_seed(rows, lambda g: g.groupby("channel")["margin"].median().min())
    by_channel = rows.groupby("channel", sort=False)["margin"].median()
    ours = ", ".join(f"{c} {m:+.2f} dB" for c, m in by_channel.items())
    ours += f" (improved minus the better of hard/soft, against the {against})"
    wins = int((by_channel > 0).sum())
    reason = f"improved wins in {wins} of {len(by_channel)} channels"
    paper_rows = t[(t["where"] == "paper") & (t["against"] == against)]
    if not paper_rows.empty:
        margin = paper_rows["improved"] - paper_rows[["hard", "soft"]].max(axis=1)
        reason += (f"; at the paper's own basis and level it wins in {int((margin > 0).sum())} "
                   f"of {len(margin)}")
    return ours, HOLDS if worst.median > 0 else FAILS, reason


@rule(key="basis", where="Table 1",
      claim="dmey is the best wavelet basis (surge velocity u)",
      paper=f"dmey, 10 levels: SNR {paper.TABLE1[5][2]} dB, the highest of 7 bases",
      rule="On surge velocity u, each basis at its chosen level; holds if dmey has the highest SNR "
           "against the clean truth (against the noisy record, the paper's score, where there is "
           "no truth).",
      section="denoising")
def best_basis(tables):
    t = table(tables, "basis", ("channel", "basis", "snr_noisy"))
    u = t[t["channel"] == "u"]
    if u.empty:
        raise NoData("no rows for channel u")
    score = "snr_truth" if "snr_truth" in u.columns and u["snr_truth"].notna().any() else "snr_noisy"
    best = per_seed(u, lambda g: float(g.groupby("basis")[score].median().idxmax() == "dmey"))
    med = u.groupby("basis")[score].median().sort_values(ascending=False)
    if "dmey" not in med.index:
        raise NoData("basis dmey was not swept")
    rank = list(med.index).index("dmey") + 1
    against = "the truth" if score == "snr_truth" else "the noisy record"
    ours = (f"best {med.index[0]} {med.iloc[0]:.1f} dB; dmey {med['dmey']:.1f} dB, {rank} of "
            f"{len(med)} (against {against})")
    reason = f"dmey ranks {rank} of {len(med)} against {against}"
    if score == "snr_truth":
        noisy = u.groupby("basis")["snr_noisy"].median().sort_values(ascending=False)
        reason += f"; scored the paper's way (against the noisy record) the best is {noisy.index[0]}"
    return ours, HOLDS if best.median >= 0.5 else FAILS, reason


# -- free-running comparisons -------------------------------------------------------------------
FLOOR = (f" Floor: where every run of every compared model has a free-running R2 below 0 (worse "
         f"than the data's mean) in every cell the rule reads, the verdict is `{NO_MODEL_SIMULATES}`.")


def seed_medians(rows: pd.DataFrame, value: str = "metric") -> pd.DataFrame:
    """(test, DOF) x method: each method's median of ``value`` over its seeds (its one run where it
    has no seed)."""
    return rows.pivot_table(index=["test", "dof"], columns="method", values=value, aggfunc="median")


def median_reduction(rows: pd.DataFrame, model: str, rival: str) -> float:
    """Median over the (test, DOF) cells of ``1 - RMSE(model) / RMSE(rival)``: positive where
    ``model`` is better. A stopped run (infinite RMSE) loses against one that ran."""
    wide = seed_medians(rows)
    if model not in wide.columns or rival not in wide.columns:
        return math.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        red = 1 - wide[model] / wide[rival]
    red[np.isinf(wide[model]) & np.isfinite(wide[rival])] = -math.inf
    red[np.isinf(wide[rival]) & np.isfinite(wide[model])] = 1.0
    return float(red.dropna().median())


def no_model_simulates(rows: pd.DataFrame, methods) -> str | None:
    """Why comparing ``methods`` on these free-running rows ranks failures, or None.

    That is so where every run of every compared model has R2 below 0 (worse than the data's mean)
    in every cell of ``rows``; a run stopped early counts as below 0. Without an R2 column (or
    without one known R2) it cannot be told: None.
    """
    if "r2" not in rows.columns:
        return None
    used = rows[rows["method"].isin(list(methods))]
    r2 = pd.to_numeric(used["r2"], errors="coerce")
    if "diverged" in used.columns:
        r2 = r2.mask(used["diverged"].notna(), -math.inf)
    known = r2.dropna()
    if known.empty or (known >= 0).any():
        return None
    cells = used.groupby(["test", "dof"]).ngroups
    names = ", ".join(dict.fromkeys(used["method"]))
    return (f"{NO_MODEL_SIMULATES}: every free-running R2 of {names} is below 0 (worse than the "
            f"data's mean) in all {cells} (test, DOF) cells, the highest {known.max():.2f}")


def floor(verdict: str, reason: str, why: str | None) -> tuple[str, str]:
    """``(verdict, reason)``, or the floor's verdict with what the rule alone gives, where ``why``."""
    if why is None:
        return verdict, reason
    return NO_MODEL_SIMULATES, f"{why}; by the rule alone: {verdict} ({reason})"


# -- Table 5 / Figure 11 -------------------------------------------------------------------------
def _t6(a: str, b: str) -> str:
    """The paper's RMSE improvement of ``a`` over ``b`` (Table 6, bottom rows)."""
    return f"{paper.TABLE6_IMPROVEMENT[(a, b)][0]:.1f} %"


_DBO, _P8 = paper.TABLE7[0], paper.TABLE8


@rule(key="tuning", where="Table 5, Fig. 11",
      claim="DBO's tuning lowers the DTCN's error",
      paper=f"RMSE {_t6('DBO-DTCN', 'DTCN')} below the untuned DTCN's (Table 6, 1 over 2)",
      rule=f"Free-running simulation of the validation tests (as Table 6's rule): per seed, the "
           f"median over (test, DOF) cells of the relative RMSE reduction of the DBO-tuned DTCN "
           f"against the untuned one; median over seeds; holds if it is at least {MIN_EFFECT:.0%}. "
           f"Beside it, the tuning objective's reduction (best DBO trial against the untuned "
           f"hyperparameters, same objective and budget), median over DOFs and seeds.{FLOOR}",
      section="tuning")
def tuning_improves(tables):
    rows, ref = free_running_cells(tables)
    if DBO_DTCN not in set(rows["method"]) or DTCN not in set(rows["method"]):
        raise NoData(f"free-running rows of {DBO_DTCN} and {DTCN}")
    red = per_seed(rows[rows["method"].isin([DBO_DTCN, DTCN])],
                   functools.partial(median_reduction, model=DBO_DTCN, rival=DTCN))
    ours = f"free-running RMSE {red.text(lambda x: _below(x, 'the untuned'))} (against {ref})"
    reason = ""
    try:
        hpo = table(tables, "hpo", ("sampler", "dof", "value", "untuned"))
        dbo = hpo[hpo["sampler"] == "dbo"]
        obj = per_seed(dbo, lambda g: float((1 - g["value"] / g["untuned"]).median()))
        if not math.isnan(obj.median):
            reason = (f"the tuning objective is {_below(obj.median, 'the untuned')} in the "
                      f"median over DOFs and seeds; ")
    except NoData:
        pass
    reason += f"validation free-running RMSE {_below(red.median, 'the untuned')} in the median"
    verdict = HOLDS if red.median >= MIN_EFFECT else FAILS
    return ours, *floor(verdict, reason, no_model_simulates(rows, [DBO_DTCN, DTCN]))


@rule(key="samplers", where="Sec. 4.1, Fig. 11",
      claim="DBO tunes the network better than other optimisers",
      paper="no number (cited from [52,53])",
      rule="Each sampler's rank by best tuning objective per DOF at equal trial budgets, averaged "
           "over DOFs (and seeds); holds if DBO has the best (lowest) mean rank.",
      section="tuning")
def dbo_best_sampler(tables):
    t = table(tables, "hpo", ("sampler", "dof", "value"))
    if "dbo" not in set(t["sampler"]):
        raise NoData(f"{TABLES['hpo'][0]}.csv has no dbo rows")
    t = every_seed(t)
    keys = ["dof", *([SEED] if seeded(t) else [])]
    t = t.assign(rank=t.groupby(keys)["value"].rank(method="average"))
    mean_rank = t.groupby("sampler")["rank"].mean().sort_values()
    dbo_rank = per_seed(t, lambda g: g[g["sampler"] == "dbo"]["rank"].mean())
    firsts = int((t[t["sampler"] == "dbo"]["rank"] == 1).sum())
    studies = int(len(t[t["sampler"] == "dbo"]))
    spread = t.groupby(keys)["value"].agg(lambda v: v.max() / v.min() - 1).median()
    ours = (f"DBO mean rank {dbo_rank.text(lambda x: f'{x:.2f}')} of {t['sampler'].nunique()}; "
            f"best {mean_rank.index[0]} {mean_rank.iloc[0]:.2f}")
    reason = (f"DBO best in {firsts} of {studies} studies; per study the samplers' best values "
              f"lie within {spread:.1%} of each other (median)")
    best = mean_rank.index[0] == "dbo" or math.isclose(mean_rank["dbo"], mean_rank.iloc[0])
    return ours, HOLDS if best else FAILS, reason


# -- Figure 9 ------------------------------------------------------------------------------------
@rule(key="benchmark", where="Fig. 9",
      claim="DBO beats PSO, WOA, RIME, SSA, GWO, HHO and BWO on the benchmark functions",
      paper="no number (convergence curves on F1-F6)",
      rule="Rank of each of the paper's eight optimisers by median final value (over the "
           "benchmark's seeds) on each of F1-F6, unshifted, at the largest dimension run; holds "
           "if DBO has the best mean rank.",
      section="benchmark")
def dbo_best_optimiser(tables):
    t = table(tables, "benchmark", ("function", "optimiser", "value"))
    plain = t
    if "shifted" in t.columns:
        plain = t[~_truthy(t["shifted"])]
    if "dim" in t.columns and plain["dim"].notna().any():
        plain = plain[plain["dim"] == plain["dim"].max()]
    plain = plain[plain["function"].isin(PAPER_FUNCTIONS) & plain["optimiser"].isin(PAPER_OPTIMISERS)]
    if plain.empty or "dbo" not in set(plain["optimiser"]):
        raise NoData("no unshifted F1-F6 rows with dbo and the paper's optimisers")
    ranks = _mean_ranks(plain)
    firsts = int((_ranks(plain).loc["dbo"] == 1).sum())
    ours = (f"DBO mean rank {ranks['dbo']:.1f} of {len(ranks)} (first on {firsts} of "
            f"{plain['function'].nunique()}); best {ranks.index[0]} {ranks.iloc[0]:.1f}")
    reason = f"{ranks.index[0]} ranks best"
    if "shifted" in t.columns:
        shifted = t[_truthy(t["shifted"]) & t["function"].isin(PAPER_FUNCTIONS)
                    & t["optimiser"].isin(PAPER_OPTIMISERS)]
        if "dim" in t.columns and not shifted.empty:
            shifted = shifted[shifted["dim"] == shifted["dim"].max()]
        if not shifted.empty and "dbo" in set(shifted["optimiser"]):
            reason += f"; on the shifted functions DBO ranks {_mean_ranks(shifted)['dbo']:.1f}"
    return ours, HOLDS if ranks.index[0] == "dbo" else FAILS, reason


def _ranks(frame: pd.DataFrame) -> pd.DataFrame:
    wide = frame.pivot_table(index="optimiser", columns="function", values="value", aggfunc="median")
    return wide.rank(axis=0, method="average")


def _mean_ranks(frame: pd.DataFrame) -> pd.Series:
    return _ranks(frame).mean(axis=1).sort_values()


# -- Table 6 -------------------------------------------------------------------------------------
def free_running_cells(tables) -> tuple[pd.DataFrame, str]:
    """Free-running rows of Table 6 for the DOFs that move, against the headline reference.

    A run stopped early (``stop_step`` set) scores ``inf``: it did not simulate the test.
    """
    t = table(tables, "accuracy", ("method", "mode", "test", "dof", "metric"))
    rows = t[t["mode"] == FREE_RUNNING]
    ref = "all"
    if "reference" in rows.columns:
        present = [r for r in REFERENCES if (rows["reference"] == r).any()]
        if not present:
            raise NoData(f"no free-running rows against {' or '.join(REFERENCES)}")
        ref = present[0]
        rows = rows[rows["reference"] == ref]
    if "moves" in rows.columns:
        rows = rows[_truthy(rows["moves"])]
    rows = rows.copy()
    if "diverged" in rows.columns:
        rows.loc[rows["diverged"].notna(), "metric"] = math.inf
    if rows.empty:
        raise NoData("no free-running rows for DOFs that move")
    return rows, ref


@rule(key="accuracy", where="Table 6",
      claim="DBO-DTCN is more accurate than DTCN, SVM and RF",
      paper=f"RMSE {_t6('DBO-DTCN', 'DTCN')}, {_t6('DBO-DTCN', 'SVM')} and "
            f"{_t6('DBO-DTCN', 'RF')} below DTCN, SVM and RF (one-step prediction set)",
      rule="Free-running simulation of the validation tests, against the clean truth where there "
           "is one, DOFs that move only; per (test, DOF) the relative RMSE reduction of DBO-DTCN "
           "against each of the paper's baselines, median over the cells; holds if it is "
           "positive against every baseline. A run stopped early scores infinite RMSE." + FLOOR,
      section="identification")
def beats_baselines(tables):
    rows, ref = free_running_cells(tables)
    baselines = [b for b in PAPER_BASELINES if b in set(rows["method"])]
    if DBO_DTCN not in set(rows["method"]) or not baselines:
        raise NoData(f"free-running rows of {DBO_DTCN} and of {', '.join(PAPER_BASELINES)}")
    reds = {b: per_seed(rows, functools.partial(median_reduction, model=DBO_DTCN, rival=b))
            for b in baselines}
    cells = rows.groupby(["test", "dof"]).ngroups
    ours = "; ".join(f"{r.text(lambda x, b=b: _below(x, PAPER_BASELINES[b] + chr(39) + 's'))}"
                     for b, r in reds.items())
    ours += f" (median over {cells} test x DOF cells, against {ref})"
    wide = seed_medians(rows)
    wide = wide.drop(columns=[c for c in wide.columns if c in REFERENCE_METHODS])
    winners = wide.idxmin(axis=1).value_counts()
    reason = (f"lowest free-running RMSE in most cells: {winners.index[0]} "
              f"({winners.iloc[0]} of {len(wide)})")
    if DBO_DTCN in winners.index and winners.index[0] != DBO_DTCN:
        reason += f", {DBO_DTCN} in {winners[DBO_DTCN]}"
    ok = all(r.median > 0 for r in reds.values())
    why = no_model_simulates(rows, [DBO_DTCN, *baselines])
    return ours, *floor(HOLDS if ok else FAILS, reason, why)


# -- Table 7 -------------------------------------------------------------------------------------
@rule(key="overshoot", where="Table 7",
      claim="DBO-DTCN predicts the zigzag overshoot angles best",
      paper=f"first / second OSA error {_DBO[2]:+.2f} % / {_DBO[4]:+.2f} % (10/10 VZZ), the "
            f"smallest of {len(paper.TABLE7)} methods",
      rule="Per zigzag test, each identified model's mean absolute error of the first and second "
           "overshoot angle of its free run against the data (a missing overshoot counts as an "
           "infinite error); holds if DBO-DTCN's is the smallest on every test. Floor: where "
           "every run of every compared model has a free-running R2 below 0 (Table 6, the moving "
           f"DOFs of the zigzag tests), the verdict is `{NO_MODEL_SIMULATES}`.",
      section="identification")
def overshoot_best(tables):
    t = table(tables, "overshoot", ("method", "test", "first", "second"))
    models = t[~t["method"].astype(str).str.startswith(NOT_MODELS)].copy()
    if DBO_DTCN not in set(models["method"]):
        raise NoData(f"no {DBO_DTCN} row")
    models["score"] = (models[["first", "second"]].abs().fillna(math.inf)).mean(axis=1)

    def wins(g):
        scores = g.pivot_table(index="test", columns="method", values="score", aggfunc="median")
        return float((scores[DBO_DTCN] <= scores.min(axis=1)).all())

    ok = per_seed(models, wins)
    med = models.groupby(["test", "method"])[["first", "second"]].median()
    parts = []
    for test in med.index.get_level_values("test").unique():
        first, second = med.loc[(test, DBO_DTCN)]
        scores = models[models["test"] == test].groupby("method")["score"].median()
        parts.append(f"{test}: {_osa(first)} / {_osa(second)} (best {scores.idxmin()})")
    ours = "DBO-DTCN first / second OSA error " + "; ".join(parts)
    dbo = models[models["method"] == DBO_DTCN]
    missing = int(dbo.groupby("test")[["first", "second"]].median().isna().to_numpy().sum())
    reason = ("DBO-DTCN closest on every test" if ok.median >= 0.5
              else "another model is closer to the data's overshoots")
    if missing:
        reason += f"; {missing} of DBO-DTCN's overshoots never happen in its free run"
    why = _zigzags_unsimulated(tables, models)
    return ours, *floor(HOLDS if ok.median >= 0.5 else FAILS, reason, why)


def _zigzags_unsimulated(tables, models: pd.DataFrame) -> str | None:
    """The floor of the overshoot claim: Table 6's free runs of the zigzag tests, the models of
    Table 7 (None where Table 6 has no such rows: nothing to tell)."""
    try:
        rows, _ = free_running_cells(tables)
    except NoData:
        return None
    rows = rows[rows["test"].isin(set(models["test"]))]
    return no_model_simulates(rows, set(models["method"])) if not rows.empty else None


def _osa(pct: float) -> str:
    return "none" if pd.isna(pct) else f"{pct:+.0f} %"


# -- Tables 8-9 ----------------------------------------------------------------------------------
@rule(key="planning", where="Tables 8-9",
      claim="3D Lazy Theta* plans the shortest route, with few waypoints, in less time",
      paper=f"Lazy Theta* {_P8['Lazy Theta*']['distance_10m'] * 10:.1f} m, "
            f"{_P8['Lazy Theta*']['waypoints']} waypoints, {_P8['Lazy Theta*']['time_s']} s; Theta* "
            f"{_P8['Theta*']['distance_10m'] * 10:.1f} m, {_P8['Theta*']['time_s']} s; A* "
            f"{_P8['A*']['distance_10m'] * 10:.0f} m, {_P8['A*']['waypoints']} waypoints",
      rule=f"Holds if Lazy Theta*'s route is no longer than A*'s and within {SAME_DISTANCE:.0%} of "
           f"Theta*'s, has fewer waypoints than A*'s, and needs fewer line-of-sight checks than "
           f"Theta* (the deterministic part of the planning time).",
      section="planning")
def lazy_theta_route(tables):
    t = table(tables, "planning", ("planner", "distance", "waypoints"))
    by = t.set_index("planner")
    need = {"astar", "theta", "lazy_theta"}
    if not need <= set(by.index):
        raise NoData(f"planner(s) {', '.join(sorted(need - set(by.index)))}")
    lazy, theta, astar = by.loc["lazy_theta"], by.loc["theta"], by.loc["astar"]
    cost = "los_checks" if "los_checks" in by.columns else "time"
    if cost not in by.columns:
        raise NoData(f"{TABLES['planning'][0]}.csv has neither line-of-sight checks nor times")
    checks = {
        "no longer than A*": lazy["distance"] <= astar["distance"],
        f"within {SAME_DISTANCE:.0%} of Theta*": lazy["distance"] <= theta["distance"] * (1 + SAME_DISTANCE),
        "fewer waypoints than A*": lazy["waypoints"] < astar["waypoints"],
        f"fewer {cost.replace('_', '-')} than Theta*": lazy[cost] < theta[cost],
    }
    ours = (f"Lazy Theta* {lazy['distance']:.1f} m, {int(lazy['waypoints'])} waypoints; Theta* "
            f"{theta['distance']:.1f} m; A* {astar['distance']:.1f} m, {int(astar['waypoints'])}")
    if cost == "los_checks":
        ours += f"; LOS checks {int(lazy[cost]):,} vs Theta* {int(theta[cost]):,}"
    failed = [k for k, ok in checks.items() if not ok]
    reason = "all four conditions met" if not failed else "not " + ", not ".join(failed)
    return ours, FAILS if failed else HOLDS, reason


# -- Figures 24-26 -------------------------------------------------------------------------------
@rule(key="following", where="Figs. 24-26",
      claim="The identified AUV follows the planned route through currents of 0-0.5 kn",
      paper="no number (tracks the route at every current speed)",
      rule="The learned DBO-DTCN plant under the paper's LOS + PID guidance, one run per current "
           "speed; holds if it reaches the last waypoint at every current speed (in the majority "
           "of seeds where there are seeds).",
      section="following")
def follows_through_currents(tables):
    t = table(tables, "following", ("plant", "guidance", "current", "reached"))
    rows = t[(t["plant"] == LEARNED_PLANT) & (t["guidance"] == PAPER_GUIDANCE)].copy()
    if rows.empty:
        raise NoData(f"no runs of plant {LEARNED_PLANT} with guidance {PAPER_GUIDANCE}")
    rows["reached"] = _truthy(rows["reached"])
    share = rows.groupby("current")["reached"].mean()
    reached = share[share > 0.5].index
    missed = [c for c in share.index if c not in reached]
    ours = f"reached at {len(reached)} of {len(share)} current speeds"
    if missed:
        ours += f"; missed at {', '.join(f'{c:g}' for c in missed)} kn"
    if n_seeds(rows) > 1:
        ours += f" (majority of {n_seeds(rows)} seeds)"
    if {"e_y", "e_z"} <= set(rows.columns):
        ours += (f"; RMS e_y {rows['e_y'].min():.2f}-{rows['e_y'].max():.2f} m, "
                 f"e_z {rows['e_z'].min():.2f}-{rows['e_z'].max():.2f} m")
    others = t[t["guidance"] == PAPER_GUIDANCE].copy()
    others["reached"] = _truthy(others["reached"])
    context = [f"{plant} {g['reached'].groupby(g['current']).mean().gt(0.5).sum()} of "
               f"{g['current'].nunique()}" for plant, g in others.groupby("plant", sort=False)
               if plant != LEARNED_PLANT]
    reason = "goal reached at every current" if not missed else "goal missed at some currents"
    if context:
        reason += "; other plants: " + ", ".join(context)
    return ours, FAILS if missed else HOLDS, reason


# -- ours ----------------------------------------------------------------------------------------
OURS = "(ours, not the paper's)"


@rule(key="hybrid", where="Table 6, ours",
      claim="The hybrid simulates better than the physics model and the paper's DBO-DTCN",
      paper=OURS,
      rule="Free-running simulation of the validation tests, against the clean truth where there "
           "is one, DOFs that move only (the cells of Table 6's rule); per (test, DOF) cell each "
           "model's median RMSE over its seeds (its one run where it has no seed); holds if the "
           "hybrid's is below both the mechanistic model's and DBO-DTCN's in a majority of the "
           "cells, and its relative RMSE reduction against each (per seed the median over the "
           "cells, then the median over seeds) is positive. A run stopped early scores infinite "
           "RMSE." + FLOOR,
      section="identification")
def hybrid_beats_physics_and_dbo(tables):
    rows, ref = free_running_cells(tables)
    present = set(rows["method"])
    if HYBRID not in present:
        return "-", NOT_COMPARABLE, f"no {HYBRID} model was trained"
    rivals = (MECHANISTIC, DBO_DTCN)
    if not set(rivals) <= present:
        raise NoData(f"free-running rows of {' and '.join(r for r in rivals if r not in present)}")
    reds = {r: per_seed(rows, functools.partial(median_reduction, model=HYBRID, rival=r))
            for r in rivals}
    wide = seed_medians(rows[rows["method"].isin([HYBRID, *rivals])])  # a missing cell is lost
    wins = int(np.logical_and.reduce([wide[HYBRID] < wide[r] for r in rivals]).sum())
    names = {MECHANISTIC: "the mechanistic model's", DBO_DTCN: "DBO-DTCN's"}
    ours = "; ".join(f"RMSE {red.text(lambda x, r=r: _below(x, names[r]))}"
                     for r, red in reds.items())
    ours += f" (median over {len(wide)} test x DOF cells, against {ref})"
    reason = f"the hybrid is below both in {wins} of {len(wide)} cells"
    lost = [names[r] for r, red in reds.items() if not red.median > 0]
    if lost:
        reason += f"; its median reduction is not positive against {' nor '.join(lost)}"
    ok = wins > len(wide) / 2 and not lost
    return ours, *floor(HOLDS if ok else FAILS, reason,
                        no_model_simulates(rows, [HYBRID, *rivals]))
