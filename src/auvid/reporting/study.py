"""Assemble ``study.md`` / ``study.html`` from the tables, figures and provenance of a run.

Nothing here computes a result: every number comes from a CSV a stage wrote, from the paper's
published tables (``paper.py``) or from provenance records (git, ``dvc.lock``, MLflow). The
findings come first (one row per claim of the paper, verdicts by the rules of ``claims.py``), then
one section per part of the study with the few rows that carry its finding; the full CSVs are
linked.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from auvid.reporting import claims as cl
from auvid.reporting import paper
from auvid.reporting.document import DASH, Cell, Document, Link
from auvid.reporting.provenance import Provenance

VERDICT_CSS = {cl.HOLDS: "holds", cl.FAILS: "fails", cl.NO_MODEL_SIMULATES: "na",
               cl.NOT_COMPARABLE: "na"}
# The display order of methods, tier by tier: the paper's rows, ours, the baselines. A variant
# (``name+variant``, e.g. ``dtcn+mirror``) follows its tier's plain rows; a method named nowhere
# here comes after them all, alphabetically, and the references (``cl.REFERENCE_METHODS``) last.
METHOD_TIERS = (("dtcn", "dbo-dtcn"), ("hybrid", "subnet", "sindy"),
                ("mechanistic", "arx", "svr", "rf", "persistence"))
SECTIONS = {  # claims' section key -> heading
    "denoising": "Denoising: threshold and basis (Table 1)",
    "tuning": "Tuning the DTCN (Table 5, Figure 11)",
    "benchmark": "Optimisers on benchmark functions (Figure 9)",
    "identification": "Identification accuracy (Tables 6 and 7)",
    "planning": "Route planning (Tables 8 and 9)",
    "following": "Path following through currents (Figures 24-26)",
}


@dataclass
class Inputs:
    tables_dir: Path
    figures_dir: Path
    tables: Mapping[str, pd.DataFrame]
    extra_figures: Mapping[str, Path]  # figures the report stage drew from the tables


def build(inputs: Inputs, prov: Provenance, title: str, max_figures: int = 8
          ) -> tuple[Document, pd.DataFrame]:
    """The report and its summary table (one row per claim)."""
    found = cl.check_all(inputs.tables)
    summary = cl.claims_frame(found)
    doc = Document(title)
    doc.text(*_opening(prov, inputs.tables))
    _findings(doc, found, prov, inputs.tables)
    _data_section(doc, prov)
    for key, heading in SECTIONS.items():
        doc.heading(heading)
        try:
            SECTION_BODIES[key](doc, inputs, max_figures)
        except KeyError as exc:  # a table from another version of a stage: say so, show it as is
            doc.text(f"This section cannot show its summary: a table lacks column {exc}. "
                     "Its tables as written (first rows):")
            for name in dict.fromkeys(cl.TABLES[k][0] for k in cl.TABLES
                                      if SECTION_OF_TABLE.get(k) == key):
                if name in inputs.tables:
                    doc.table(inputs.tables[name].head(20), caption=f"{name}.csv")
    _rules(doc, found)
    _provenance(doc, prov, inputs.tables)
    return doc, summary


# -- opening and findings ------------------------------------------------------------------------
def _opening(prov: Provenance, tables: Mapping[str, pd.DataFrame]) -> list:
    data = prov.data_description()
    dofs = _dofs(prov, tables)
    model = f"a {len(dofs)}-DOF motion model ({' '.join(dofs)})" if dofs else "a motion model"
    return [f"What this study did: identified {model} from {data}, with the method of Mei et al. "
            f"2024 (wavelet denoising, DBO-tuned DTCN networks){_route_part(tables)} The paper's "
            "vehicle is a 70.2 m hull tested at MARIN, so its numbers are context for the shape "
            "of the results, not targets. ",
            f"Profile `{prov.profile}`, commit `{prov.commit}` ({prov.source_state()}). "
            "Every number below is read from the run's tables; see ",
            Link("Provenance", "#provenance"), "."]


DOF_TABLES = (cl.TABLES["accuracy"][0], "train_summary", "table5_hyperparameters")


def _dofs(prov: Provenance, tables: Mapping[str, pd.DataFrame]) -> list[str]:
    """The DOFs identified: those of the first table that has a ``dof`` column, else the
    dataset's (manifest), in the paper's order; empty where neither says."""
    for name in DOF_TABLES:
        frame = tables.get(name)
        if frame is not None and "dof" in frame.columns and frame["dof"].notna().any():
            return _order(frame["dof"].dropna().astype(str), paper.DOFS_TABLE_ORDER)
    return _order((prov.manifest or {}).get("dofs", []), paper.DOFS_TABLE_ORDER)


def _route_part(tables: Mapping[str, pd.DataFrame]) -> str:
    """The end of the opening sentence: planning and following where their tables exist."""
    planned = cl.TABLES["planning"][0] in tables
    followed = cl.TABLES["following"][0] in tables
    if planned and followed:
        return ", then planned a 3D route and followed it through currents with the identified model."
    if planned:
        return ", then planned a 3D route (path following did not run)."
    if followed:
        return ", then followed a route through currents with the identified model."
    return "; route planning and path following were not part of this run."


def _findings(doc: Document, found: list[cl.Claim], prov: Provenance,
              tables: Mapping[str, pd.DataFrame]) -> None:
    doc.heading("Findings: the paper's claims, checked")
    rows = [{"the paper's claim": f"**{c.where}**: {c.claim}", "paper's value": c.paper, "ours": c.ours,
             "verdict": Cell(c.verdict, css=VERDICT_CSS[c.verdict]), "why": c.reason}
            for c in found]
    doc.table(pd.DataFrame(rows))
    counts = pd.Series([c.verdict for c in found]).value_counts()
    tally = ", ".join(f"{counts.get(v, 0)} {v}" for v in cl.VERDICTS
                      if v != cl.NO_MODEL_SIMULATES or counts.get(v, 0))
    doc.text(f"{len(found)} claims: {tally}. Each verdict is computed from the tables by the rule "
             "stated in ", Link("How the verdicts are computed", "#how-the-verdicts-are-computed"),
             "; where a table has one row per seed, ours is the median with its range over seeds. "
             f"This table is logged to MLflow as `report/claims.json` (run `{prov.report_run_id}`).")
    notes = [f"Stage `{s}` did not run: {why}." for s, why in prov.switched_off.items()]
    for name, stage in dict.fromkeys(cl.TABLES.values()):
        if name not in tables and stage not in prov.switched_off:
            notes.append(f"Stage `{stage}` wrote no `{name}.csv` (not run in this study, or failed).")
    if notes:
        doc.bullets(notes)


def _data_section(doc: Document, prov: Provenance) -> None:
    doc.heading("Data")
    doc.text(prov.data_details())


def _rules(doc: Document, found: list[cl.Claim]) -> None:
    doc.heading("How the verdicts are computed")
    doc.bullets([[f"**{c.where}** ({c.claim}): {c.rule}"] for c in found])
    doc.text("A rule that lacks a table or column gives `not comparable` and names what is "
             f"missing; a rule that ranks models by their free runs gives `{cl.NO_MODEL_SIMULATES}` "
             "where none of the compared models beats the data's mean (R2 below 0) in any cell it "
             "reads. The rules live in `auvid.reporting.claims` (one function per claim).")


# -- helpers -------------------------------------------------------------------------------------
def _csv_link(inputs: Inputs, *names: str) -> list:
    parts: list = ["Full tables: "]
    for i, name in enumerate(names):
        path = inputs.tables_dir / f"{name}.csv"
        parts += ([", "] if i else []) + ([Link(f"{name}.csv", path)] if path.is_file()
                                          else [f"`{name}.csv` (not written)"])
    return parts + ["."]


def _missing(doc: Document, inputs: Inputs, key: str) -> bool:
    name, stage = cl.TABLES[key]
    if name in inputs.tables:
        return False
    doc.text(f"Not produced in this run: `{name}.csv` is missing (stage `{stage}` did not run).")
    return True


def _figures(doc: Document, inputs: Inputs, wanted: list[tuple[str, str]], max_figures: int) -> None:
    """``wanted``: (glob under the figures folder, caption) pairs; missing ones are skipped."""
    shown = 0
    for pattern, caption in wanted:
        for fig in sorted(inputs.figures_dir.glob(pattern), key=_figure_order):
            if shown == max_figures:
                doc.text(f"More figures under `{inputs.figures_dir}` ({pattern}).")
                return
            doc.image(fig, caption.format(stem=fig.stem.split("_")[-1]))
            shown += 1


def _figure_order(path: Path) -> tuple:
    """DOF figures in the paper's order (u v r p q w), the others by name."""
    last = path.stem.rsplit("_", 1)[-1]
    dofs = paper.DOFS_TABLE_ORDER
    return (path.stem.rsplit("_", 1)[0], dofs.index(last) if last in dofs else len(dofs), path.stem)


def _seed_median(frame: pd.DataFrame, keys: list[str], values: list[str]) -> pd.DataFrame:
    """One row per ``keys``: the median of ``values`` over seeds (the table as is without seeds)."""
    if cl.SEED not in frame.columns:
        return frame
    return frame.groupby(keys, sort=False, dropna=False)[values].median().reset_index()


def _seed_note(frame: pd.DataFrame) -> str:
    n = cl.n_seeds(frame)
    return f" Median over {n} seeds." if n > 1 else ""


def _bold_best(frame: pd.DataFrame, cols: list[str], best: str = "min", by: str = "column"
               ) -> pd.DataFrame:
    """Wrap the best numeric value of each column (or row) in a bold ``Cell``."""
    out = frame.copy().astype(object)
    numeric = frame[cols].apply(pd.to_numeric, errors="coerce")
    if by == "column":
        for c in cols:
            col = numeric[c].replace([np.inf, -np.inf], np.nan)
            if col.notna().any():
                i = col.idxmin() if best == "min" else col.idxmax()
                out.at[i, c] = Cell(frame.at[i, c], bold=True)
    else:
        for i in frame.index:
            row = numeric.loc[i].replace([np.inf, -np.inf], np.nan)
            if row.notna().any():
                c = row.idxmin() if best == "min" else row.idxmax()
                out.at[i, c] = Cell(frame.at[i, c], bold=True)
    return out


def _order(values, order) -> list:
    present = list(dict.fromkeys(values))
    return [v for v in order if v in present] + [v for v in present if v not in order]


def _method_key(method) -> tuple:
    """Sort key of a method in the display order (``METHOD_TIERS``)."""
    name = str(method)
    base, plus, variant = name.partition("+")
    for tier, names in enumerate(METHOD_TIERS):
        if base in names:
            return tier, bool(plus), names.index(base), variant, ""
    return len(METHOD_TIERS) + (name in cl.REFERENCE_METHODS), False, 0, "", name


def _methods(values, first=()) -> list:
    """The methods among ``values`` in display order, ``first`` (table rows that are data, not
    models) ahead, the references (``truth-ceiling``) left out."""
    present = [v for v in dict.fromkeys(values) if v not in cl.REFERENCE_METHODS]
    return ([v for v in first if v in present]
            + sorted((v for v in present if v not in first), key=_method_key))


# -- sections ------------------------------------------------------------------------------------
def _denoising(doc: Document, inputs: Inputs, max_figures: int) -> None:
    t = inputs.tables
    if _missing(doc, inputs, "threshold"):
        return
    v = t[cl.TABLES["threshold"][0]]
    against = "truth" if (v["against"] == "truth").any() else "noisy"
    rows = []
    shown = v[(v["against"] == against) & v["where"].isin(["pick", "paper"])]
    for (where, channel), g in shown.groupby(["where", "channel"], sort=False):
        r = g.iloc[0]
        rows.append({"where": {"pick": "our pick", "paper": "paper's basis/level"}.get(where, where),
                     "basis / level": f"{r['basis']} / {r['level']} (used {r['levels_used']})",
                     "channel": channel, "hard": g["snr_hard"].median(),
                     "soft": g["snr_soft"].median(), "improved": g["snr_improved"].median()})
    view = pd.DataFrame(rows)
    view = _bold_best(view, ["hard", "soft", "improved"], best="max", by="row")
    doc.table(view, caption=f"SNR [dB] of the three threshold functions against the {against}; "
              "best of each row in bold", digits=4)
    if not _missing(doc, inputs, "basis"):
        b = t[cl.TABLES["basis"][0]]
        u = b[b["channel"] == "u"].set_index("basis")
        p = pd.DataFrame(paper.TABLE1, columns=paper.TABLE1_COLUMNS).set_index("basis")
        view = pd.DataFrame({"basis": u.index,
                             "paper: level": [p["level"].get(x, np.nan) for x in u.index],
                             "paper: SNR vs noisy": [p["snr"].get(x, np.nan) for x in u.index],
                             "ours: level": u["levels_used"].astype(str).to_numpy(),
                             "ours: SNR vs noisy": u["snr"].to_numpy(),
                             "ours: SNR vs truth": u.get("snr_truth", pd.Series(np.nan, u.index)
                                                         ).to_numpy()})
        view = _bold_best(view, ["paper: SNR vs noisy", "ours: SNR vs noisy", "ours: SNR vs truth"],
                          best="max")
        doc.table(view, caption="Surge velocity u, each basis at its chosen level (the paper's "
                  "Table 1 beside ours); best of each column in bold", digits=4,
                  notes=[("", "SNR against the noisy record (the paper's score) rewards removing "
                               "little; against the clean truth it measures what denoising is for.")])
    doc.text(*_csv_link(inputs, "table_denoise_threshold_verdict", "table1_denoise_by_basis",
                        "table1_denoise", "table_denoise_thresholds"))
    _figures(doc, inputs, [
        ("denoise/threshold_compare.png", "The three threshold functions on one test: look for "
         "the hard threshold's oscillations and the soft threshold's offset."),
        ("denoise/bases_compare.png", "Each basis at its chosen level against the data: the "
         "bases differ little once the level is chosen."),
        ("denoise/selection.png", "How the basis and level were chosen per channel (estimated "
         "risk, no truth used): the marked point is the pick.")], max_figures)


def _tuning(doc: Document, inputs: Inputs, max_figures: int) -> None:
    t = inputs.tables
    if not _missing(doc, inputs, "hpo"):
        h = t[cl.TABLES["hpo"][0]]
        value = cl.COLUMNS["hpo"]["value"]
        h = _seed_median(h, ["sampler", "dof"], [value])
        wide = h.pivot_table(index="dof", columns="sampler", values=value, aggfunc="median")
        wide = wide.reindex(_order(wide.index, paper.DOFS_TABLE_ORDER))
        wide = wide[_order(wide.columns, ("dbo", "tpe", "cmaes", "random"))]
        view = _bold_best(wide.reset_index(), list(wide.columns), best="min", by="row")
        doc.table(view, caption="Best tuning objective per DOF and sampler at equal trial budgets "
                  "(lower is better); lowest of each row in bold."
                  + _seed_note(t[cl.TABLES["hpo"][0]]))
    hpo = t.get(cl.TABLES["hpo"][0])
    untuned = cl.COLUMNS["hpo"]["untuned"]
    if hpo is not None and untuned in hpo.columns:
        value = cl.COLUMNS["hpo"]["value"]
        dbo = _seed_median(hpo[hpo["sampler"] == "dbo"], ["dof"], [value, untuned])
        dbo = dbo.set_index("dof").reindex(_order(dbo["dof"], paper.DOFS_TABLE_ORDER))
        view = pd.DataFrame({"dof": dbo.index, "untuned hyperparameters": dbo[untuned].to_numpy(),
                             "best DBO trial": dbo[value].to_numpy(),
                             "change": [f"{x:+.1%}" for x in dbo[value] / dbo[untuned] - 1]})
        doc.table(view, caption="The tuning objective of the untuned hyperparameters against the "
                  "best DBO trial, same objective and budget (negative change: tuning found better)."
                  + _seed_note(hpo))
    _schedule(doc, hpo)
    ranks = t.get("sampler_hpo_ranks")
    if ranks is not None and not ranks.empty:
        doc.table(ranks, caption="Samplers ranked by their final best value per (DOF, seed): mean "
                  "rank, DBO's wins against each, Wilcoxon signed-rank p of DBO against each "
                  "(paired by DOF and seed) and the Friedman test across all.")
    h5 = t.get("table5_hyperparameters")
    if h5 is not None:
        params = [c for c in ("lr", "weight_decay", "neurons", "keys") if c in h5.columns]
        h5 = _seed_median(h5, ["dof"], params)
        rows = []
        for dof in _order(h5["dof"], paper.DOFS_TABLE_ORDER):
            r = h5[h5["dof"] == dof].iloc[0]
            pp = paper.TABLE5.get(dof, {})
            rows.append({"dof": dof, **{f"{c} (ours / paper)": f"{_short(r[c])} / {_short(pp.get(c))}"
                                        for c in params}})
        doc.table(pd.DataFrame(rows), caption="Table 5: the DBO-tuned hyperparameters beside the "
                  "paper's (another vehicle and data: compare ranges, not values)."
                  + _seed_note(t["table5_hyperparameters"]))
    _tuning_variance(doc, inputs)
    doc.text(*_csv_link(inputs, "sampler_hpo", "sampler_hpo_summary", "sampler_hpo_ranks",
                        "tuning_curves", "train_summary", "table5_hyperparameters"))
    _figures(doc, inputs, [("tuning/hpo_convergence_*.png", "DOF {stem}: the proposals of each "
                            "sampler per trial and, right, the best objective so far: the lower "
                            "and earlier the curve ends, the better the sampler.")], max_figures)


def _schedule(doc: Document, hpo: pd.DataFrame | None) -> None:
    """Under a multi-fidelity schedule (``tune.rungs``): how many trials each rung trained and
    what a study spent, per sampler, and that the best values are the last rung's."""
    rungs = sorted((c for c in (hpo.columns if hpo is not None else ())
                    if c.startswith("trials_rung")), key=lambda c: int(c.removeprefix("trials_rung")))
    if not rungs or "budget" not in hpo.columns:
        return
    g = hpo.groupby("sampler", sort=False)[rungs + ["budget"]].median()
    g = g.reindex(_order(g.index, ("dbo", "tpe", "cmaes", "random")))
    view = g.rename(columns={c: f"trials at rung {c.removeprefix('trials_rung')}" for c in rungs}
                    | {"budget": "budget (final trainings)"}).reset_index()
    doc.table(view, caption=f"Successive halving over {len(rungs)} rungs (`tune.rungs`): trials per "
              "study that trained at each rung, and what a study trained in all, in trainings of "
              "the last rung's budget (median over each sampler's studies). The best values above "
              "are last-rung scores, of models trained at that budget; the proxy rungs' bests are "
              "the `best_rung<k>` columns of `sampler_hpo.csv`." + _seed_note(hpo))


VARIANCE = "tuning_variance"  # experiments/tuning_variance.py


def _study_keys(hpo: pd.DataFrame | None) -> set[str]:
    """The tune studies' settings-and-dataset keys (the last part of each study's name)."""
    if hpo is None or "study" not in hpo.columns:
        return set()
    return set(hpo["study"].astype(str).str.rsplit("-", n=1).str[-1])


def _tuning_variance(doc: Document, inputs: Inputs) -> None:
    """How much the hyperparameters matter next to the seed, and which training budget ranks
    them as the final models simulate (``tuning_variance.csv``, when it is this study's)."""
    v = inputs.tables.get(VARIANCE)
    how = "`python experiments/tuning_variance.py` in the study folder measures it"
    if v is None:
        doc.text(f"How much the hyperparameters matter next to the seed is not measured here: {how}.")
        return
    ours = _study_keys(inputs.tables.get(cl.TABLES["hpo"][0]))
    theirs = set(v["study_key"].astype(str)) if "study_key" in v.columns else set()
    if ours and theirs != ours:
        doc.text(f"`{VARIANCE}.csv` was measured on other tuning studies (key "
                 f"{', '.join(sorted(theirs)) or 'unknown'}; this study's: "
                 f"{', '.join(sorted(ours))}), so it is not shown: {how} again.")
        return
    rungs = [c[4:] for c in v.columns if c.startswith("rho_") and not c.startswith("rho_full_")]
    full = rungs[-1]
    v = v.set_index("dof").reindex(_order(v["dof"], paper.DOFS_TABLE_ORDER)).reset_index()
    view = pd.DataFrame({
        "dof": v["dof"],
        "configuration share [95 % CI]": [f"{a:.2f} {b}" for a, b in zip(v["share_config"],
                                                                        v["interval"], strict=True)],
        "seed share": v["share_seed"].round(2),
        "configuration share, validation": v["share_config_val"].round(2),
        **{f"rho {r}": v[f"rho_{r}"].round(2) for r in rungs},
        **{f"pick by {r}": [f"{x:+.1%}" for x in v[f"pick_{r}"]] for r in ("trial", full)
           if f"pick_{r}" in v.columns},
    })
    n = f"{int(v['configs'].median())} configurations x {int(v['seeds'].median())} seeds per DOF"
    doc.table(view, caption=(
        f"Do the hyperparameters matter next to the seed? {n} (untuned, every tune study's best, "
        f"random draws), each trained at the train stage's budget ({full}) without the held-out "
        "training tests. Configuration share: the intra-class correlation of the log tuning "
        "objective on those tests (the variance between configurations over all of it; the rest "
        "is the seed's); the same for the free-running validation score. rho <rung>: median over "
        "seeds of Spearman's rho between the rung's objective (trial: the tune stage's trial "
        "budget; e<k>: k epochs on all windows) and the full-budget models' validation score. "
        "pick by <rung>: the validation score of the configuration that rung picks, against the "
        "untuned one's (negative: better)."))
    doc.text(*_csv_link(inputs, VARIANCE, f"{VARIANCE}_scores"))


def _short(v) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return DASH
    if isinstance(v, float) and (abs(v) < 0.1):
        return f"{v:.2e}"
    return f"{v:.0f}" if float(v).is_integer() else f"{v:.3g}"


def _benchmark(doc: Document, inputs: Inputs, max_figures: int) -> None:
    if _missing(doc, inputs, "benchmark"):
        return
    b = inputs.tables[cl.TABLES["benchmark"][0]]
    shifted = cl._truthy(b["shifted"]) if "shifted" in b.columns else pd.Series(False, b.index)
    if "dim" in b.columns:
        keep = b["dim"] == b["dim"].max()
        b, shifted = b[keep], shifted[keep]
    cols = {}
    for label, rows in (("plain", b[~shifted]), ("shifted", b[shifted])):
        if rows.empty:
            continue
        wide = rows.pivot_table(index="optimiser", columns="function", values="median_final",
                                aggfunc="median").rank(axis=0, method="average")
        for f in wide.columns:
            cols[f if label == "plain" else f"{f}s"] = wide[f]
        cols[f"mean rank ({label})"] = wide.mean(axis=1)
    view = pd.DataFrame(cols)
    paper = b["optimiser"].isin(cl.PAPER_OPTIMISERS) & b["function"].isin(cl.PAPER_FUNCTIONS)
    for label, rows in (("plain", b[paper & ~shifted]), ("shifted", b[paper & shifted])):
        if not rows.empty:
            ranks = cl._mean_ranks(rows.rename(columns={"median_final": "value"}))
            view[f"paper's 8, F1-F6 ({label})"] = ranks
    sort_by = "mean rank (plain)" if "mean rank (plain)" in view.columns else view.columns[-1]
    view = view.sort_values(sort_by)
    shown = [c for c in view.columns if not c.endswith("s")]
    view = view[shown].reset_index()
    view = _bold_best(view, [c for c in view.columns if c != "optimiser"], best="min")
    dims = f" at dimension {int(b['dim'].max())}" if "dim" in b.columns else ""
    doc.table(view, caption=f"Rank of each optimiser by median final value{dims} (1 = best; "
              "ties share a rank), among all optimisers run and, last columns, among the paper's "
              "eight on its F1-F6 (what the verdict reads); best of each column in bold", digits=3,
              notes=[("", "`shifted`: the same functions with the optimum moved away from the "
                          "centre of the box; optimisers that drift to the centre lose rank there.")])
    doc.text(*_csv_link(inputs, "sampler_benchmark"))
    _figures(doc, inputs, [("benchmark/*.png", "Best value so far against evaluations, median "
                            "and band over seeds ({stem}): DBO is the thick black line.")],
             max_figures)


def _identification(doc: Document, inputs: Inputs, max_figures: int) -> None:
    t = inputs.tables
    if not _missing(doc, inputs, "accuracy"):
        acc = t[cl.TABLES["accuracy"][0]]
        try:
            cells, ref = cl.free_running_cells(t)
        except cl.NoData as exc:
            doc.text(f"No free-running scores: {exc}.")
            cells, ref = None, None
        if cells is not None:
            _relative_rmse(doc, cells, ref)
            for test in _order(acc["test"], ()):
                _accuracy_view(doc, acc, test, ref)
        _one_step(doc, acc)
    if not _missing(doc, inputs, "overshoot"):
        _overshoots(doc, t[cl.TABLES["overshoot"][0]])
    if TURNING_TABLE in t:
        _turning(doc, t[TURNING_TABLE])
    doc.text(*_csv_link(inputs, "table6_accuracy", "table6_summary", "table7_overshoot",
                        *([TURNING_TABLE] if TURNING_TABLE in t else [])))
    _figures(doc, inputs, [
        ("identification/states_*.png", "Free-running simulation of each model against the data "
         "on a validation test (black): look at how long each model stays on the black line."),
        ("identification/trajectories.png", "The validation tests' paths, data against each "
         "model's free run."),
        ("identification/r2_radar_free-running.png", "Free-running R2 per DOF and method: the "
         "larger the polygon, the better.")], max_figures)


def _relative_rmse(doc: Document, cells: pd.DataFrame, ref: str) -> None:
    """Each method's free-running RMSE over DBO-DTCN's: per seed the median over the (test, DOF)
    cells, then the median over seeds; a method trained once (no seed) is its one run against each
    seed of DBO-DTCN, shown without a range."""
    if cl.DBO_DTCN not in set(cells["method"]):
        return
    wide = cl.seed_medians(cells)
    rows = []
    for m in _methods(cells["method"]):
        spread = cl.per_seed(cells[cells["method"].isin([m, cl.DBO_DTCN])],
                             functools.partial(_median_ratio, method=m))
        own_seeds = m != cl.DBO_DTCN and cl.seeded(cells[cells["method"] == m])
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = wide[m] / wide[cl.DBO_DTCN]
        rows.append({"method": m, "median RMSE / DBO-DTCN's": spread.median,
                     "range over seeds": _range(spread) if own_seeds else DASH,
                     "cells better than DBO-DTCN":
                         f"{int((ratio < 1).sum())} of {int(ratio.notna().sum())}"})
    view = _bold_best(pd.DataFrame(rows), ["median RMSE / DBO-DTCN's"], best="min")
    doc.table(view, caption=f"Free-running RMSE against the {ref}, relative to DBO-DTCN's, over "
              f"the (test, DOF) cells that move (below 1: better than DBO-DTCN); this is what the "
              f"Table 6 verdict reads", digits=3,
              notes=[("", "Per seed the median ratio over the cells, against DBO-DTCN's run of "
                          "that seed, then the median over seeds; a method trained once (no seed) "
                          "is its one run, without a range. Cells better: from each method's "
                          "median RMSE over its seeds.")])


def _median_ratio(rows: pd.DataFrame, method: str) -> float:
    """Median over the (test, DOF) cells of ``method``'s RMSE over DBO-DTCN's."""
    wide = cl.seed_medians(rows)
    if not {method, cl.DBO_DTCN} <= set(wide.columns):
        return np.nan
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(np.nanmedian(wide[method] / wide[cl.DBO_DTCN]))


def _range(spread: cl.Spread) -> str:
    """Min to max of a statistic over seeds; a dash for fewer than two."""
    values = [v for v in spread.values if not np.isnan(v)]
    return f"{min(values):.3g} to {max(values):.3g}" if len(values) > 1 else DASH


def _accuracy_view(doc: Document, acc: pd.DataFrame, test: str, ref: str) -> None:
    rows = acc[(acc["test"] == test) & (acc["mode"] == cl.FREE_RUNNING)]
    if "reference" in rows.columns:
        rows = rows[rows["reference"] == ref]
    if rows.empty:
        return
    dofs = _order(rows["dof"], paper.DOFS_TABLE_ORDER)
    moves, stopped = {}, {}
    if cl.COLUMNS["accuracy"]["moves"] in rows.columns:
        moves = rows.groupby("dof")[cl.COLUMNS["accuracy"]["moves"]].agg(
            lambda s: bool(cl._truthy(s).any())).to_dict()
    stop, r2_col = cl.COLUMNS["accuracy"]["diverged"], cl.COLUMNS["accuracy"]["r2"]
    if stop in rows.columns:
        stopped = rows[rows[stop].notna()].groupby("method")[stop].min().to_dict()
    r2 = rows.pivot_table(index="method", columns="dof", values=r2_col, aggfunc="median")
    methods = _methods(r2.index)
    r2 = r2.reindex(index=methods, columns=dofs)
    live = [d for d in dofs if moves.get(d, True)]
    best = {d: r2[d].idxmax() for d in live if r2[d].notna().any()}
    out, notes = [], []
    for m in methods:
        row = {"method": Cell(m, mark="b" if m in stopped else "")}
        for d in dofs:
            if not moves.get(d, True):
                row[d] = Cell(DASH, mark="a")
            elif pd.isna(r2.at[m, d]):
                row[d] = Cell(DASH)
            else:
                row[d] = Cell(float(r2.at[m, d]), bold=best.get(d) == m)
        out.append(row)
    if any(not moves.get(d, True) for d in dofs):
        notes.append(("a", "this DOF hardly moves in this test: its variance is at noise level, so "
                           "R2 has no meaning there (the CSV keeps the value)."))
    if stopped:
        notes.append(("b", "the free run left the training envelope and stopped early (step "
                           + ", ".join(f"{m}: {int(s)}" for m, s in stopped.items())
                           + "); scored up to there."))
    doc.table(pd.DataFrame(out), caption=f"{test}: free-running R2 against the {ref} per DOF "
              "(1 is perfect, 0 is no better than the mean); best of each DOF in bold."
              + _seed_note(rows), digits=3, notes=notes)


def _one_step(doc: Document, acc: pd.DataFrame) -> None:
    rows = acc[acc["mode"] == "one-step"]
    if "reference" in rows.columns:
        rows = rows[rows["reference"] == "denoised"]
    moves, r2_col = cl.COLUMNS["accuracy"]["moves"], cl.COLUMNS["accuracy"]["r2"]
    if moves in rows.columns:
        rows = rows[cl._truthy(rows[moves])]
    if rows.empty:
        return
    r2 = rows.pivot_table(index="method", columns="dof", values=r2_col, aggfunc="median")
    methods = _methods(r2.index)
    r2 = r2.reindex(index=methods, columns=_order(r2.columns, paper.DOFS_TABLE_ORDER))
    lo = float(np.nanmin(r2.to_numpy())) if r2.notna().any().any() else np.nan
    spread = float(np.nanmedian((r2.max() - r2.min()).to_numpy()))
    doc.text(f"One step ahead (the paper's Table 6 mode), against the denoised data, on the DOFs "
             f"that move: R2 from {lo:.3f} up, and the methods differ by {spread:.3f} in R2 per DOF "
             "(median), persistence (next = now) included: one-step scores do not tell the models "
             "apart at 25 Hz, which is why the verdict reads the free run.")


def _overshoots(doc: Document, osa: pd.DataFrame) -> None:
    osa = _seed_median(osa, ["method", "test"], [c for c in ("first_osa_deg", "first_osa_error_pct",
                                                              "second_osa_deg", "second_osa_error_pct")
                                                  if c in osa.columns])
    rows = []
    for m in _methods(osa["method"], first=("data (denoised)", "truth")):
        row = {"method": m}
        for test in _order(osa["test"], ()):
            r = osa[(osa["method"] == m) & (osa["test"] == test)]
            for k in ("first", "second"):
                if r.empty or pd.isna(r.iloc[0].get(f"{k}_osa_deg")):
                    row[f"{test} {k}"] = Cell(DASH, mark="a")
                else:
                    deg, err = r.iloc[0][f"{k}_osa_deg"], r.iloc[0][f"{k}_osa_error_pct"]
                    row[f"{test} {k}"] = (f"{deg:.2f} deg" if str(m).startswith(cl.NOT_MODELS)
                                          else f"{deg:.2f} deg ({err:+.0f} %)")
        rows.append(row)
    view = pd.DataFrame(rows, dtype=object)  # cells become bold Cells below, whatever they hold
    for col in view.columns[1:]:
        errs = osa.set_index(["method", "test"])
        test, k = col.rsplit(" ", 1)
        models = [m for m in view["method"] if not str(m).startswith(cl.NOT_MODELS)]
        vals = {m: abs(errs.at[(m, test), f"{k}_osa_error_pct"]) for m in models
                if (m, test) in errs.index and pd.notna(errs.at[(m, test), f"{k}_osa_error_pct"])}
        if vals:
            i = view.index[view["method"] == min(vals, key=vals.get)][0]
            view.at[i, col] = Cell(view.at[i, col], bold=True)
    doc.table(view, caption="Table 7: first and second overshoot angles of the free runs (error "
              "against the data in brackets); closest model in bold",
              notes=[("a", "no such overshoot: the simulated heading or pitch never passed the "
                           "check angle, or never turned back, in this run.")])


TURNING_TABLE = "turning_circle"
TURNING_COLUMNS = {"advance_m": ("advance", "m"), "transfer_m": ("transfer", "m"),
                   "tactical_diameter_m": ("tactical diameter", "m"),
                   "steady_turn_rate_deg_s": ("steady turn rate", "deg/s")}


def _turning(doc: Document, tc: pd.DataFrame) -> None:
    """The turning-circle metrics of the free runs against the data, one table per test."""
    keys = [k for k in TURNING_COLUMNS if k in tc.columns]
    tc = _seed_median(tc, ["method", "test"], keys + [f"{k}_error_pct" for k in keys
                                                      if f"{k}_error_pct" in tc.columns])
    for test in _order(tc["test"], ()):
        rows = []
        for m in _methods(tc.loc[tc["test"] == test, "method"], first=("data (denoised)",)):
            r = tc[(tc["method"] == m) & (tc["test"] == test)].iloc[0]
            row = {"method": m}
            for k in keys:
                name, unit = TURNING_COLUMNS[k]
                if pd.isna(r[k]):
                    row[name] = Cell(DASH, mark="a")
                elif str(m).startswith(cl.NOT_MODELS) or pd.isna(r.get(f"{k}_error_pct")):
                    row[name] = f"{r[k]:.3g} {unit}"
                else:
                    row[name] = f"{r[k]:.3g} {unit} ({r[f'{k}_error_pct']:+.0f} %)"
            rows.append(row)
        doc.table(pd.DataFrame(rows), caption=f"{test}: turning-circle metrics of the free runs "
                  "(ITTC; error against the data in brackets)",
                  notes=[("a", "not reached: the run stopped, or the heading never turned 90 / "
                               "180 deg; a stopped run has no steady turn rate.")])


def _planning(doc: Document, inputs: Inputs, max_figures: int) -> None:
    t = inputs.tables
    theirs = pd.DataFrame([{"planner": k, "distance [10 m]": v["distance_10m"],
                            "waypoints": v["waypoints"],
                            "depth min / max / mean [5 m]": f"{v['min_depth_5m']} / "
                                                           f"{v['max_depth_5m']} / "
                                                           f"{v['avg_depth_5m']}",
                            "time [s]": v["time_s"]} for k, v in paper.TABLE8.items()])
    doc.table(theirs, caption="Table 8, Mei et al. 2024, in its grid units (10 m horizontal, "
              "5 m vertical, depth negative down)", digits=4)
    if not _missing(doc, inputs, "planning"):
        p = t[cl.TABLES["planning"][0]]
        ours = pd.DataFrame({"planner": p.get("algorithm", p["planner"]),
                             "distance [m]": p["total_distance_m"], "waypoints": p["waypoints"],
                             "depth min-max [m]": [f"{a:.0f}-{b:.0f}" for a, b in
                                                   zip(p["min_depth_m"], p["max_depth_m"], strict=True)],
                             "time [s]": p["planning_time_s"],
                             "LOS checks": p.get("los_checks", pd.Series(np.nan, p.index))})
        ours = _bold_best(ours, ["distance [m]", "waypoints", "time [s]"], best="min")
        doc.table(ours, caption="Table 8, ours: the three planners from the study's start to its "
                  "goal; best of each column in bold", digits=4)
    w = t.get("table9_waypoints")
    if w is not None:
        view = w[[c for c in ("index", "x", "y", "z") if c in w.columns]]
        doc.table(view, caption="Table 9, ours: the Lazy Theta* waypoints handed to path "
                  "following (x north, y east, z depth, metres)", digits=4)
    doc.text(*_csv_link(inputs, "table8_planning", "table9_waypoints"))
    _figures(doc, inputs, [
        ("planning/route_3d.png", "The three planned routes in 3D over the sea model: the "
         "any-angle routes cut the A* staircase."),
        ("planning/route_chart.png", "The Lazy Theta* route on the chart, with the depth at each "
         "waypoint.")], max_figures)


def _following(doc: Document, inputs: Inputs, max_figures: int) -> None:
    t = inputs.tables
    if not _missing(doc, inputs, "following"):
        f = t[cl.TABLES["following"][0]].copy()
        f["reached"] = cl._truthy(f["reached"])
        keys = ["plant", "guidance", "current_kn"]
        agg = f.groupby(keys, sort=False).agg(reached=("reached", "mean"), e_y=("rms_e_y_m", "median"),
                                              e_z=("rms_e_z_m", "median")).reset_index()
        view = {}
        for (plant, guidance), g in agg.groupby(["plant", "guidance"], sort=False):
            view[f"{plant}, {guidance.upper()}"] = [
                Cell(f"{r.e_y:.2f} / {r.e_z:.2f}" + ("" if r.reached > 0.5 else " missed"),
                     css="" if r.reached > 0.5 else "fails")
                for r in g.itertuples()]
            view.setdefault("current [kn]", list(g["current_kn"]))
        frame = pd.DataFrame(view)
        frame = frame[["current [kn]", *[c for c in frame.columns if c != "current [kn]"]]]
        doc.table(frame, caption="RMS cross-track / vertical-track error e_y / e_z [m] per plant "
                  "and guidance; `missed`: the last waypoint was not reached."
                  + _seed_note(f), notes=[("", "`learned`: the DBO-DTCN ensemble as the vehicle; "
                                               "`learned-dtcn`: the untuned DTCN; `physics`: the "
                                               "simulator the data came from.")])
    gap = t.get("following_model_gap")
    if gap is not None and {"rms_position_diff_m", "max_position_diff_m"} <= set(gap.columns):
        g = gap.groupby(["plant", "guidance"], sort=False).agg(
            rms=("rms_position_diff_m", "median"), worst=("max_position_diff_m", "max")).reset_index()
        g.columns = ["plant", "guidance", "median RMS position gap [m]", "largest gap [m]"]
        doc.table(g, caption="Learned plant against the physics plant under the same controller "
                  "(over the current speeds)", digits=3)
    doc.text(*_csv_link(inputs, "following_errors", "following_model_gap", "following_waypoints"))
    for name, caption in (("following_vs_current", "Following errors against current speed "
                           "(hollow marker: the goal was missed): look at how the learned plants "
                           "depart from the physics plant as the current grows."),):
        if name in inputs.extra_figures:
            doc.image(inputs.extra_figures[name], caption)
    _figures(doc, inputs, [
        ("following/track_learned_los.png", "The learned DBO-DTCN vehicle along the route at "
         "each current speed, top and side view: look at the last, descending leg."),
        ("following/rudders_errors_learned_los.png", "Rudders and tracking errors over time "
         "(learned plant, LOS): where the fins saturate, the error grows."),
        ("following/track_physics_los.png", "The same controller on the physics plant, for "
         "comparison.")], max_figures)


SECTION_OF_TABLE = {"threshold": "denoising", "basis": "denoising",
                    "hpo": "tuning", "benchmark": "benchmark", "accuracy": "identification",
                    "overshoot": "identification", "planning": "planning",
                    "following": "following"}
SECTION_BODIES = {"denoising": _denoising, "tuning": _tuning, "benchmark": _benchmark,
                  "identification": _identification, "planning": _planning,
                  "following": _following}


# -- provenance ----------------------------------------------------------------------------------
def _provenance(doc: Document, prov: Provenance, tables: Mapping[str, pd.DataFrame]) -> None:
    doc.heading("Provenance")
    seeds = sorted({int(s) for f in tables.values() if cl.SEED in f.columns
                    for s in f[cl.SEED].dropna().unique()})
    items = [
        ("git_commit", f"{prov.commit} ({prov.source_state()})"),
        ("changed_outputs", ", ".join(prov.changed_outputs) or "none (pipeline outputs as committed)"),
        ("study / profile", f"{prov.study} / {prov.profile}"),
        ("seed", f"{prov.seed} (config)"),
        ("seeds in the tables", ", ".join(map(str, seeds)) if seeds else "none (one run)"),
        ("data", prov.data_description()),
        ("mlflow_tracking_uri", prov.tracking_uri),
        ("mlflow_experiment_id", prov.experiment_id or "-"),
        ("report_run_id", prov.report_run_id),
    ]
    doc.table(pd.DataFrame(items, columns=["item", "value"]),
              notes=[("", "`git_commit` ends in `-dirty` only when a tracked source file differs "
                          "from the commit; `changed_outputs` lists what `dvc repro` itself "
                          "rewrote (dvc.lock, reports/, params.yaml).")])
    if prov.hashes:
        doc.table(pd.DataFrame([{"version": f"dvc:{k}", "md5": v} for k, v in
                                prov.hashes.items()]),
                  caption="Dataset and model versions (dvc.lock)")
    stages = [s for s in prov.stages if s["stage"] != "report"]  # this run is report_run_id
    if stages:
        rows = [{"stage": s["stage"], "run": s["run_id"], "status": s["status"],
                 "wall [s]": s["wall_s"], **({"link": prov.run_url(s["run_id"])}
                                             if prov.ui_base() else {})} for s in stages]
        doc.table(pd.DataFrame(rows), caption="MLflow runs of the stages (latest per stage)")
    if prov.ui_base() is None:
        doc.text("No MLflow server is configured (`report.mlflow_ui`, or an http(s) tracking URI), "
                 "so the runs are not linked: browse them with `mlflow ui --backend-store-uri "
                 f"{prov.tracking_uri}`.")
    doc.text("Reproduce: `make study` (or `dvc repro`); the report alone: `auvid report`.")
