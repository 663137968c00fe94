"""Lightning wrappers: batches drawn from precomputed tensors, and the stacked DTCN module.

``StackModule`` trains M DTCNs at once (``auvid.models.stack.DTCNBatch``): the loss is the sum of
the models' own losses, and Adam has one parameter group per model (its learning rate and L2
regularisation), so every model is trained as if alone. The loss is the one-step error of the
scaled targets (the paper's training) or the multiple-shooting error of H-step rollouts
(``auvid.models.rollout``). ``KeepBest`` keeps each model's best early-stopping weights.
"""

from __future__ import annotations

import math

import lightning.pytorch as pl
import numpy as np
import torch

from auvid.models.dtcn import DTCN
from auvid.models.rollout import RolloutPlan
from auvid.models.stack import DTCNBatch


class TrainingDiverged(RuntimeError):
    """The loss became NaN/inf: the trial or the training run is failed, with the epoch named."""


class Batches:
    """Mini-batches of aligned tensors, reshuffled every epoch by ``generator`` (None: in order).

    Indexing whole batches of precomputed tensors: nothing per sample in Python."""

    def __init__(self, tensors: tuple[torch.Tensor, ...], batch_size: int,
                 generator: torch.Generator | None = None):
        self.tensors, self.batch_size, self.generator = tensors, int(batch_size), generator
        self.n = len(tensors[0])

    def __len__(self) -> int:
        return math.ceil(self.n / self.batch_size)

    def __iter__(self):
        order = (torch.randperm(self.n, generator=self.generator) if self.generator is not None
                 else torch.arange(self.n))
        for i in range(0, self.n, self.batch_size):
            idx = order[i:i + self.batch_size]
            yield tuple(t[idx] for t in self.tensors)


class StackDataModule(pl.LightningDataModule):
    """Fit batches (shuffled, seeded once: successive epochs continue the random stream) and
    early-stopping batches (in order)."""

    def __init__(self, fit: tuple[np.ndarray, ...], es: tuple[np.ndarray, ...], batch_size: int,
                 seed: int, es_batch_size: int = 1024):
        super().__init__()
        as_t = lambda arrays: tuple(torch.as_tensor(np.ascontiguousarray(a)) for a in arrays)  # noqa: E731
        self.fit_set, self.es_set = as_t(fit), as_t(es)
        self.batch_size, self.es_batch_size = int(batch_size), int(es_batch_size)
        self.generator = torch.Generator().manual_seed(int(seed))

    def train_dataloader(self) -> Batches:
        return Batches(self.fit_set, self.batch_size, self.generator)

    def val_dataloader(self) -> Batches:
        return Batches(self.es_set, self.es_batch_size)


class OneStepLoss:
    """Per-model mean squared error of the scaled one-step targets: batch (x (B, W, F), y (B, M))."""

    def __call__(self, net, batch, epoch: int, training: bool) -> torch.Tensor:
        x, y = batch
        return ((net(x) - y) ** 2).mean(0)


class RolloutLoss:
    """Per-model mean squared error of H-step rollouts (scaled input units): batch (segments,).
    The training horizon follows ``horizon_at(epoch)`` (a curriculum); validation always uses the
    full ``horizon``."""

    def __init__(self, plan: RolloutPlan, window: int, horizon: int, horizon_at=None):
        self.plan, self.window, self.horizon = plan, int(window), int(horizon)
        self.horizon_at = horizon_at

    def __call__(self, net, batch, epoch: int, training: bool) -> torch.Tensor:
        (seg,) = batch
        h = self.horizon_at(epoch) if (training and self.horizon_at) else self.horizon
        pred = self.plan.run(net, seg, self.window, h)
        return ((pred - self.plan.targets(seg, self.window, h)) ** 2).mean(dim=(0, 2))


class StackModule(pl.LightningModule):
    """M DTCNs trained together; logs ``train_loss`` and ``val_loss`` (means over the models) and
    keeps the per-model early-stopping losses of the last validation in ``val_losses``. The
    early-stopping loss is ``val_loss`` when given (e.g. rollouts that choose the epoch a one-step
    training keeps), else the training ``loss``."""

    def __init__(self, models: list[DTCN] | DTCNBatch, lrs: list[float],
                 weight_decays: list[float], loss, val_loss=None):
        super().__init__()
        self.net = models if isinstance(models, DTCNBatch) else DTCNBatch(models)
        self.lrs, self.weight_decays, self.loss = list(lrs), list(weight_decays), loss
        self.val_loss = loss if val_loss is None else val_loss  # the early-stopping loss
        self.val_losses: np.ndarray | None = None
        self.diverged = np.zeros(len(self.net), bool)  # models whose training loss went NaN/inf
        self._val_sum: torch.Tensor | None = None
        self._val_n = 0
        self._train_sum: torch.Tensor | None = None
        self._train_n = 0

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)

    def training_step(self, batch, batch_idx):
        per = self.loss(self.net, batch, self.current_epoch, True)
        finite = torch.isfinite(per.detach())
        if not bool(finite.all()):  # a diverged model drops out; the others train on
            self.diverged |= ~finite.cpu().numpy()
            if not bool(finite.any()):
                raise TrainingDiverged(f"the training loss of every model is NaN/inf at epoch "
                                       f"{self.current_epoch} (lr={self.lrs})")
        loss = per[finite].sum()
        n = len(batch[0])
        self._train_sum = per.detach() * n if self._train_sum is None else \
            self._train_sum + per.detach() * n
        self._train_n += n
        self.log("train_loss", loss / len(per), on_step=False, on_epoch=True,
                 batch_size=len(batch[0]))
        return loss

    def on_train_epoch_start(self):
        self._train_sum, self._train_n = None, 0

    def train_losses(self) -> np.ndarray | None:
        """Per model, the mean training loss of the epoch so far (None before its first batch)."""
        if self._train_sum is None:
            return None
        return (self._train_sum / max(self._train_n, 1)).cpu().numpy().astype(float)

    def on_validation_epoch_start(self):
        self._val_sum, self._val_n = None, 0

    def validation_step(self, batch, batch_idx):
        per = self.val_loss(self.net, batch, self.current_epoch, False).detach()
        n = len(batch[0])
        self._val_sum = per * n if self._val_sum is None else self._val_sum + per * n
        self._val_n += n
        self.log("val_loss", per.mean(), on_step=False, on_epoch=True, batch_size=n)

    def on_validation_epoch_end(self):
        val = (self._val_sum / max(self._val_n, 1)).cpu().numpy().astype(float)
        self.val_losses = np.where(self.diverged | ~np.isfinite(val), np.inf, val)

    def configure_optimizers(self):
        return self.net.optimizer(self.lrs, self.weight_decays)


class Snapshots(pl.Callback):
    """After each one-step epoch listed in ``at`` (counted from 1): every model's kept weights so
    far, as ``keep`` (a ``KeepBest`` listed before this callback) holds them. These are the
    weights a training of that many epochs keeps, since nothing in an epoch depends on how many
    follow (constant learning rates, one data-order and dropout stream): the rungs of a
    multi-fidelity schedule from one run."""

    def __init__(self, keep: KeepBest, at):
        self.keep, self.at = keep, {int(e) for e in at}
        self.taken: dict[int, list[dict]] = {}

    def on_validation_end(self, trainer, pl_module):
        if trainer.sanity_checking or pl_module.val_losses is None:
            return
        epoch = int(trainer.current_epoch) + 1
        if epoch in self.at:
            self.taken[epoch] = [s if s is not None else pl_module.net.member_state(m)
                                 for m, s in enumerate(self.keep.states)]


class EpochHook(pl.Callback):
    """After each validation (and after ``KeepBest``, listed before it): ``fn(epoch, val_losses,
    train_losses)``, per-model arrays of the epoch just ended; for progress and live logging."""

    def __init__(self, fn):
        self.fn = fn

    def on_validation_end(self, trainer, pl_module):
        if trainer.sanity_checking or pl_module.val_losses is None:
            return
        self.fn(int(trainer.current_epoch), pl_module.val_losses.copy(), pl_module.train_losses())


class KeepBest(pl.Callback):
    """Per model: the best early-stopping loss, its epoch and weights, and the loss history; stops
    training once every model has gone ``patience`` epochs without improving."""

    def __init__(self, n_models: int, patience: int):
        self.patience = int(patience)
        self.best = np.full(n_models, np.inf)
        self.best_epoch = np.zeros(n_models, int)
        self.stale = np.zeros(n_models, int)
        self.history: list[np.ndarray] = []
        self.states: list[dict | None] = [None] * n_models

    def on_validation_end(self, trainer, pl_module):  # after the module's epoch-end hook
        val = pl_module.val_losses
        if val is None or trainer.sanity_checking:
            return
        self.history.append(val.copy())
        for m, v in enumerate(val):
            if v < self.best[m]:
                self.best[m], self.best_epoch[m], self.stale[m] = v, trainer.current_epoch, 0
                self.states[m] = pl_module.net.member_state(m)
            else:
                self.stale[m] += 1
        if np.all(self.stale >= self.patience):
            trainer.should_stop = True

    def restore(self, net: DTCNBatch) -> None:
        """Load every model's best weights (models that never validated keep theirs)."""
        for m, state in enumerate(self.states):
            if state is not None:
                net.load_member_state(m, state)
