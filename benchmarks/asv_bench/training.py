"""DTCN training: the stacked networks through the Lightning Trainer, as the train and tune stages
fit them (``benchmarks/train.py speed`` prints the same path against a plain loop)."""

from __future__ import annotations

from .common import THREADS, table5_configs, windows

WINDOWS, EPOCHS, BATCH = 1024, 2, 128


def fit(n_models: int, x, y, epochs: int) -> None:
    import lightning.pytorch as pl
    import torch

    from auvid.models.dtcn import DTCN
    from auvid.models.lightning import KeepBest, OneStepLoss, StackDataModule, StackModule

    torch.manual_seed(0)
    cfgs = table5_configs(n_models)
    module = StackModule([DTCN(c) for c in cfgs], [1e-3] * n_models, [1e-4] * n_models,
                         OneStepLoss())
    dm = StackDataModule((x, y), (x[:256], y[:256]), BATCH, 0)
    trainer = pl.Trainer(max_epochs=epochs, accelerator="cpu", devices=1, logger=False,
                         enable_checkpointing=False, enable_progress_bar=False,
                         enable_model_summary=False, num_sanity_val_steps=0,
                         callbacks=[KeepBest(n_models, epochs)])
    trainer.fit(module, datamodule=dm)


class StackedTraining:
    """``EPOCHS`` epochs of ``WINDOWS`` generated windows (batch 128, window 10, 2 threads) for a
    stack of the first ``n_models`` Table 5 DTCNs (1: one DTCN; 6: the six DOFs' ensemble).
    Model-windows per second = n_models x 2,048 / the time."""

    params = [1, 6]
    param_names = ["n_models"]
    number = 1
    repeat = (2, 5, 60.0)
    warmup_time = 0.0
    timeout = 300

    def setup(self, n_models):
        import logging
        import warnings

        import lightning.pytorch  # noqa: F401  (sets its loggers' level on import)
        import torch

        warnings.filterwarnings("ignore")
        for name in ("lightning.pytorch", "lightning.fabric"):  # as auvid.models.training does
            logging.getLogger(name).setLevel(logging.WARNING)
        torch.set_num_threads(THREADS)
        self.x, self.y = windows(WINDOWS, n_models)
        fit(n_models, self.x[:2 * BATCH], self.y[:2 * BATCH], 1)  # a process's first steps

    def time_fit(self, n_models):
        fit(n_models, self.x, self.y, EPOCHS)

    def peakmem_fit(self, n_models):
        fit(n_models, self.x, self.y, EPOCHS)
