"""``auvid launch <stage> [sub] [hydra args]``: run a stage as a real Hydra application.

``auvid <stage>`` composes ``conf/`` through Hydra's compose API, which is all one process needs.
To fan a stage out over processes or a cluster, Hydra's launchers need its own app runner; this is it:

    # four local tuning workers on one shared study (joblib launcher)
    auvid launch tune worker -m hydra/launcher=joblib hydra.launcher.n_jobs=4 \\
        tune.storage=postgresql+psycopg2://user@db/auvid +worker_index=0,1,2,3
    # the same on SLURM (pip install hydra-submitit-launcher)
    auvid launch tune worker -m hydra/launcher=submitit_slurm +worker_index='range(16)' ...

Each job receives the composed config and calls the stage's ``run(cfg, *subcommands)``. The
stage table comes from the caller (``auvid.cli`` passes its ``STAGES``): this module imports no
other auvid entry point.
"""

from __future__ import annotations

import sys

_FLAGS_WITH_VALUE = {"--cfg", "-c", "--info", "-i", "--package", "-p", "--experimental-rerun"}


def main(argv: list[str], stages: dict[str, tuple[str, str]]) -> int:
    """Run ``argv`` = ``<stage> [sub ...] [hydra args]``; ``stages``: name -> (module under
    ``auvid.stages``, help), as ``auvid.cli.STAGES``."""
    from auvid.config import conf_dir

    if not argv or argv[0] not in stages:
        print(f"usage: auvid launch <stage> [subcommand ...] [hydra args]; stages: {', '.join(stages)}",
              file=sys.stderr)
        return 2
    stage, rest = argv[0], argv[1:]
    subcommands = []
    while rest and not rest[0].startswith("-") and "=" not in rest[0]:
        subcommands.append(rest.pop(0))
    import hydra

    module_name = stages[stage][0]

    @hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="config")
    def app(cfg) -> None:
        import importlib

        from omegaconf import OmegaConf

        from auvid import progress

        OmegaConf.resolve(cfg)
        progress.configure_from(cfg)
        importlib.import_module(f"auvid.stages.{module_name}").run(cfg, *subcommands)

    # Hydra reads sys.argv; keep its outputs out of the repository's tracked folders.
    defaults = ["hydra.run.dir=outputs/${now:%Y-%m-%d_%H-%M-%S}",
                "hydra.sweep.dir=multirun/${now:%Y-%m-%d_%H-%M-%S}"]
    # argparse wants Hydra's flags (-m, --cfg ...) before the positional overrides.
    flags, overrides = [], []
    it = iter(rest)
    for arg in it:
        if arg in _FLAGS_WITH_VALUE:
            flags += [arg, next(it, "")]
        elif arg.startswith("-"):
            flags.append(arg)
        else:
            overrides.append(arg)
    sys.argv = [f"auvid launch {stage}", *flags, *defaults, *overrides]
    app()
    return 0

