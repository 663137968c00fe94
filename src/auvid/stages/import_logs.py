"""``auvid import``: your manoeuvring logs -> a dataset (default ``data/imported``).

All logs are read, mapped (columns, units, velocity frames), validated and, where needed,
resampled before the dataset folder is written in one atomic step; a figure per test goes to
``<paths.figures>/import/``.
"""

from __future__ import annotations

from pathlib import Path


def run(cfg, *subcommands: str) -> None:
    from auvid import tracking
    from auvid.config import PathSettings
    from auvid.data.importer import ImportSettings, import_logs
    from auvid.data.schema import write_dataset
    from auvid.settings import from_section

    if subcommands:
        raise ValueError(f"auvid import takes no sub-command, got {list(subcommands)}")
    settings = from_section(ImportSettings, cfg.importer, "importer")
    paths = from_section(PathSettings, cfg.paths, "paths")
    manifest, tables, notes = import_logs(Path(settings.input_dir), settings, settings.vehicle)
    with tracking.stage_run(cfg, "import", tags={"vehicle": settings.vehicle}):
        tracking.log_config(cfg, ["importer"])
        out = write_dataset(Path(settings.output_dir), manifest, tables)
        wrote = f"{len(tables)} tests from {settings.input_dir} -> {out} (DOFs {manifest.dofs})"
        for note in notes:  # what the import changed or left out: shown at every verbosity
            print(f"[import] {note}")
        if settings.vehicle != str(cfg.vehicle.name):
            print(f"[import] recorded for vehicle {settings.vehicle!r}, the composed one is "
                  f"{cfg.vehicle.name!r}: compose the study with paths.raw={out} and vehicle=<the "
                  f"vessel's description in conf/vehicle/> (`auvid compose` checks the two)")
        figures = []
        if settings.figures:
            from auvid.data.figures import plot_test

            folder = Path(paths.figures) / "import"
            for info in manifest.tests:
                figures.append(plot_test(tables[info.name], f"{info.name} ({info.kind}, {info.split})",
                                         folder / f"{info.name}.png", dofs=info.extra.get("dofs")))
            wrote += f"; {len(figures)} figures in {folder}/"
        tracking.log_metrics({"tests": len(tables), "rows": sum(len(t) for t in tables.values())})
        tracking.log_param("dofs", ",".join(manifest.dofs))
        tracking.log_files([Path(out) / "manifest.json"], "import")
        tracking.log_files(figures, "import/figures")
    from auvid.progress import summary

    summary("import", wrote)
