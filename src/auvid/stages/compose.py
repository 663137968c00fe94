"""``auvid compose [overrides] [+output=path]``: write the composed config that ``dvc repro`` reads.

Before writing, the dataset the study will read (``paths.raw``) is checked against the composed
vehicle: logs imported for a vehicle that ``conf/vehicle/`` describes, composed with another one,
are refused (the physics-based pieces, e.g. the mechanistic baseline, would silently use the wrong
vessel); logs recorded for a vehicle it does not describe get a note saying which one is used.
"""

from __future__ import annotations

from pathlib import Path

from auvid.config import ConfigError, PathSettings, conf_dir, write_params


def vehicle_check(cfg) -> str | None:
    """A note when ``paths.raw`` names a vehicle ``conf/vehicle/`` does not describe; raises
    ``ConfigError`` when it names a described vehicle other than the composed one; None when they
    agree or there is no dataset yet."""
    from auvid.data.schema import MANIFEST, DatasetError, read_manifest
    from auvid.settings import from_section

    manifest = Path(from_section(PathSettings, cfg.paths, "paths").raw) / MANIFEST
    try:
        recorded = read_manifest(manifest.parent).vehicle
    except DatasetError:  # no dataset there yet (or a placeholder): nothing to check
        return None
    chosen = str(cfg.vehicle.name)
    if not recorded or recorded == chosen:
        return None
    described = sorted(p.stem for p in (conf_dir() / "vehicle").glob("*.yaml"))
    if recorded in described:
        raise ConfigError(f"{manifest} records vehicle {recorded!r} but the composed vehicle is "
                          f"{chosen!r}: add vehicle={recorded} (conf/vehicle/{recorded}.yaml)")
    return (f"{manifest} records vehicle {recorded!r}, which conf/vehicle/ does not describe "
            f"({', '.join(described)}); the physics-based pieces use vehicle {chosen!r} "
            f"(describe yours in conf/vehicle/ and select it with vehicle=<name>)")


def run(cfg, *subcommands: str) -> None:
    out = subcommands[0] if subcommands else "params.yaml"
    note = vehicle_check(cfg)
    path = write_params(cfg, out)
    from auvid.progress import summary

    if note:
        print(f"[compose] note: {note}")
    summary("compose", f"wrote {path} (profile {cfg.study.profile})")
