"""``auvid simulate``: the manoeuvring tests on the physics model -> data/raw (noisy), data/truth (clean).

Writes both datasets (schema + manifest), zigzag/turning metrics as DVC metrics
(``<paths.metrics>/<simulate.metrics_file>``), one figure per test under ``<paths.figures>/simulate/``,
and logs one MLflow run. The campaign itself is :func:`auvid.vehicle.campaign.simulate_datasets`.
"""

from __future__ import annotations

import time
from pathlib import Path

from auvid import tracking
from auvid.artifacts import atomic_dir, figure_dir, write_json, write_placeholders
from auvid.config import ConfigError, PathSettings
from auvid.data.schema import write_dataset
from auvid.progress import summary
from auvid.settings import from_section
from auvid.vehicle.campaign import CampaignData, simulate_datasets
from auvid.vehicle.params import VehicleParams
from auvid.vehicle.settings import CampaignSettings, ManeuversSettings, SimulateSettings


def run(cfg, *subcommands: str) -> None:
    if subcommands:
        raise ConfigError(f"auvid simulate takes no sub-command, got {list(subcommands)}")
    sim = from_section(SimulateSettings, cfg.simulate, "simulate")
    paths = from_section(PathSettings, cfg.paths, "paths")
    if not sim.enabled:
        switched_off(paths, sim)
        return
    # a bad config fails here, before MLflow and before any output is touched
    params = VehicleParams.from_section(cfg.vehicle)
    maneuvers = from_section(ManeuversSettings, cfg.maneuvers, "maneuvers")
    campaign = CampaignSettings.of(maneuvers, sim)
    with tracking.stage_run(cfg, "simulate", tags={"vehicle": params.name}):
        tracking.log_config(cfg, ["vehicle", "maneuvers", "simulate"])
        start = time.perf_counter()
        data = simulate_datasets(params, maneuvers.specs(), campaign, sim.noise, int(cfg.seed),
                                 paths.raw, paths.truth)
        sim_wall = time.perf_counter() - start
        write_dataset(Path(paths.truth), data.truth_manifest, data.truth)
        write_dataset(Path(paths.raw), data.raw_manifest, data.raw)
        metrics_path = write_json(Path(paths.metrics) / sim.metrics_file, data.metrics)
        simulated = data.facts["simulated_s"]
        wrote = (f"{len(data.raw)} tests, {simulated:.0f} s simulated in {sim_wall:.1f} s "
                 f"-> {paths.raw} (noisy), {paths.truth} (clean); metrics {metrics_path}")
        if sim.csv_export:
            with atomic_dir(Path(f"{paths.raw}_csv")) as staging:
                for name, frame in data.raw.items():
                    frame.to_csv(staging / f"{name}.csv", index=False)
            wrote += f"; CSV copies in {paths.raw}_csv/"
        folder = figure_dir(paths, "simulate")
        figures = _figures(data, folder) if sim.figures else []
        tracking.log_params({"time_scale": f"{data.facts['time_scale']:.5f}",
                             "rudder_rate_deg_s": f"{data.facts['rudder_rate_deg_s']:.2f}",
                             "propeller_rps": f"{data.facts['propeller_rps']:.3f}"})
        tracking.log_metrics(data.metrics | {"simulated_s": simulated, "simulate_wall_s": sim_wall,
                                             "sim_s_per_wall_s": simulated / max(sim_wall, 1e-9)})
        tracking.log_files([metrics_path, Path(paths.raw) / "manifest.json"], "simulate")
        tracking.log_files(figures, "simulate/figures")
    summary("simulate", wrote + (f"; {len(figures)} figures in {folder}/" if figures else ""))


def switched_off(paths: PathSettings, sim: SimulateSettings) -> None:
    """``simulate.enabled: false`` (e.g. a study of imported logs): the declared outputs as
    placeholders that say why. A dataset folder that holds other data (an import) is refused,
    never overwritten."""
    from auvid.data.schema import MANIFEST, read_manifest

    for folder in (Path(paths.raw), Path(paths.truth)):
        if (folder / MANIFEST).is_file() and read_manifest(folder).source != "simulate":
            raise ConfigError(f"simulate.enabled is false but {folder} holds a "
                              f"{read_manifest(folder).source!r} dataset: the simulate stage "
                              "writes its placeholders only over its own outputs (data/raw, "
                              "data/truth in dvc.yaml)")
    why = "stage simulate did not run: switched off in the profile (simulate.enabled: false)"
    write_placeholders(why, files=[Path(paths.metrics) / sim.metrics_file],
                       dirs=[Path(paths.raw), Path(paths.truth), Path(paths.figures) / "simulate"])
    summary("simulate", f"{why}; wrote placeholders of its outputs")


def _figures(data: CampaignData, folder: Path) -> list[Path]:
    """One figure per test: the noisy table with the clean truth over it."""
    from auvid.data.figures import plot_test

    figures = []
    for info in data.raw_manifest.tests:
        title = (f"{info.name} ({info.kind}, {info.split}, rudder {info.rudder_deg:g} deg"
                 + (f", check {info.check_deg:g} deg" if info.check_deg else "") + ")")
        figures.append(plot_test(data.raw[info.name], title, folder / f"{info.name}.png",
                                 reference=data.truth[info.name]))
    return figures
