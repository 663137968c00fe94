"""``auvid denoise``: wavelet denoising of the raw tests, basis/level sweep (Table 1) -> data/denoised.

Reads ``paths.raw`` (and ``paths.truth`` when it exists, for the truth-based scores only), sweeps
bases x levels on the ``denoise.split`` tests, picks one basis and level per channel with a rule
that never sees the truth, denoises every test (:mod:`auvid.denoise.dataset`) and writes the
dataset, Table 1, the metrics, the figures and one MLflow run.
"""

from __future__ import annotations

from pathlib import Path

from auvid import tracking
from auvid.artifacts import dir_hash, figure_dir, write_csv, write_json
from auvid.config import ConfigError, PathSettings
from auvid.data.schema import write_dataset
from auvid.denoise.dataset import denoise_dataset, load_inputs
from auvid.denoise.settings import DenoiseSettings
from auvid.denoise.sweep import per_basis_view
from auvid.progress import say, summary
from auvid.settings import from_section

STAGE = "denoise"


def run(cfg, *subcommands: str) -> None:
    if subcommands:
        raise ConfigError(f"auvid denoise takes no sub-command, got {list(subcommands)}")
    d = from_section(DenoiseSettings, cfg.denoise, "denoise")
    paths = from_section(PathSettings, cfg.paths, "paths")
    inputs = load_inputs(paths.raw, paths.truth, d)  # every test checked before any work
    input_hash = dir_hash(Path(paths.raw))
    with tracking.stage_run(cfg, STAGE, tags={"input_hash": input_hash}):
        tracking.log_config(cfg, ["denoise", "paths"])
        out = denoise_dataset(inputs, d, input_hash)
        study = out.study
        write_dataset(Path(paths.denoised), out.manifest, out.tables)
        tables = Path(paths.tables)
        table_path = write_csv(tables / "table1_denoise.csv", study.table)
        view = (per_basis_view(study.table, d.selection if d.selection != "fixed" else "sure")
                if d.risk else study.table.iloc[0:0])
        view_path = write_csv(tables / "table1_denoise_by_basis.csv", view)
        thr_path = write_csv(tables / "table_denoise_thresholds.csv", study.thresholds)
        verdict_path = write_csv(tables / "table_denoise_threshold_verdict.csv", study.verdict)
        metrics_path = write_json(Path(paths.metrics) / "denoise.json", out.metrics)
        folder = figure_dir(paths, STAGE)
        if d.figures:
            from auvid.denoise.figures import study_figures

            fig_paths = study_figures(inputs, out, d, view, folder)
        else:
            fig_paths = []
        tracking.log_table(study.table, "table1_denoise.csv")
        tracking.log_table(study.thresholds, "table_denoise_thresholds.csv")
        tracking.log_table(study.verdict, "table_denoise_threshold_verdict.csv")
        tracking.log_files([view_path, metrics_path])
        tracking.log_files(fig_paths, "figures")
        tracking.log_metrics({"sweep_wall_s": out.sweep_s} | out.metrics["channels"])
        tracking.log_params({f"pick.{ch}": f"{c.basis}/L{c.level}/{c.threshold}"
                             for ch, c in study.choices.items()})
    _summary(out, d)
    summary("denoise", f"wrote {paths.denoised} ({len(out.tables)} tests), {table_path}, "
            f"{thr_path}, {verdict_path}, {metrics_path}, {len(fig_paths)} figures under {folder}")


def _summary(out, d: DenoiseSettings) -> None:
    """The pick per channel and the threshold functions' verdicts, one line each."""
    for ch, c in out.study.choices.items():
        m = out.metrics["channels"][ch]
        gap = f", best by truth {m['best_basis']}/L{m['best_level']}, gap {m['gap_db']:.2f} dB" \
            if "gap_db" in m else ""
        say(f"[denoise] {ch}: {c.basis} level {c.level} ({d.selection}){gap}")
    for _, v in out.study.verdict.iterrows():
        scores = ", ".join(f"{name} {v[f'snr_{name}']:.2f}" for name in d.compare_thresholds
                           if f"snr_{name}" in v)
        margin = f", improved - best other {v.improved_margin_db:+.2f} dB" \
            if "improved_margin_db" in v else ""
        say(f"[denoise] thresholds at {v['where']} ({v.basis} L{v.levels_used}, {v.n_tests} tests) "
            f"{v.channel}, SNR vs {v.against}: {scores} dB -> {v.winner} wins{margin}")
