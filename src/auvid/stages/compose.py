"""``auvid compose [overrides] [+output=path]``: write the composed config that ``dvc repro`` reads."""

from __future__ import annotations

from auvid.config import write_params


def run(cfg, *subcommands: str) -> None:
    out = subcommands[0] if subcommands else "params.yaml"
    path = write_params(cfg, out)
    print(f"[compose] wrote {path} (profile {cfg.study.profile})")
