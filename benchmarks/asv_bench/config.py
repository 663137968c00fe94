"""What every stage pays when it starts: reading ``params.yaml`` and building every section's
settings (``auvid.config.load_params``), in a fresh interpreter."""

from __future__ import annotations

from .common import REPO

PARAMS = REPO / "params.yaml"


class LoadParams:
    """``load_params(params.yaml)``: OmegaConf reads the composed config, then each section is
    validated into its settings class (``auvid.settings.validate``)."""

    def timeraw_load_params(self):
        # the repository's params.yaml for every commit benchmarked, so only the code differs
        return f"from auvid.config import load_params\nload_params({str(PARAMS)!r})"

    def peakmem_load_params(self):
        from auvid.config import load_params

        load_params(PARAMS)
