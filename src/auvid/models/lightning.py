"""Lightning wrappers: the per-DOF ``LightningDataModule`` and the DTCN ``LightningModule``."""

from __future__ import annotations

import math

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader, TensorDataset

from auvid.models.dtcn import DTCN, DTCNConfig


class TrainingDiverged(RuntimeError):
    """The loss became NaN/inf: the trial or the training run is failed, with the epoch named."""


class DofDataModule(pl.LightningDataModule):
    """Scaled windows of one DOF: fit samples (shuffled, seeded) and early-stopping samples."""

    def __init__(self, x_fit: np.ndarray, y_fit: np.ndarray, x_es: np.ndarray, y_es: np.ndarray,
                 batch_size: int = 128, seed: int = 0):
        super().__init__()
        self.fit_set = TensorDataset(torch.as_tensor(x_fit, dtype=torch.float32),
                                     torch.as_tensor(y_fit, dtype=torch.float32))
        self.es_set = TensorDataset(torch.as_tensor(x_es, dtype=torch.float32),
                                    torch.as_tensor(y_es, dtype=torch.float32))
        self.batch_size, self.seed = int(batch_size), int(seed)

    def train_dataloader(self) -> DataLoader:
        gen = torch.Generator().manual_seed(self.seed)
        return DataLoader(self.fit_set, batch_size=self.batch_size, shuffle=True, generator=gen)

    def val_dataloader(self) -> DataLoader:
        return DataLoader(self.es_set, batch_size=4096, shuffle=False)


class DTCNModule(pl.LightningModule):
    """Adam with learning rate and L2 regularisation (weight decay); MSE on the scaled target.

    Logs ``val_loss`` (scaled MSE, what early stopping, checkpointing and pruning watch) and
    ``val_rmse`` in physical units (``y_std`` converts).
    """

    def __init__(self, cfg: DTCNConfig, lr: float, weight_decay: float, y_std: float = 1.0):
        super().__init__()
        self.save_hyperparameters({"cfg": cfg.to_dict(), "lr": lr, "weight_decay": weight_decay,
                                   "y_std": y_std})
        self.model = DTCN(cfg)
        self.lr, self.weight_decay, self.y_std = float(lr), float(weight_decay), float(y_std)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)

    def training_step(self, batch, batch_idx):
        x, y = batch
        loss = torch.nn.functional.mse_loss(self.model(x), y)
        if not torch.isfinite(loss):
            raise TrainingDiverged(f"training loss is {loss.item()} at epoch {self.current_epoch} "
                                   f"(lr={self.lr:g}, weight_decay={self.weight_decay:g})")
        self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=len(x))
        return loss

    def validation_step(self, batch, batch_idx):
        x, y = batch
        mse = torch.nn.functional.mse_loss(self.model(x), y)
        self.log("val_loss", mse, on_step=False, on_epoch=True, batch_size=len(x))
        self.log("val_rmse", torch.sqrt(mse) * self.y_std, on_step=False, on_epoch=True,
                 batch_size=len(x))

    def on_validation_epoch_end(self):
        val = self.trainer.callback_metrics.get("val_loss")
        if val is not None and not math.isfinite(float(val)):
            raise TrainingDiverged(f"validation loss is {float(val)} at epoch {self.current_epoch} "
                                   f"(lr={self.lr:g}, weight_decay={self.weight_decay:g})")

    def configure_optimizers(self):
        return torch.optim.Adam(self.parameters(), lr=self.lr, weight_decay=self.weight_decay)


def rollout(model: torch.nn.Module, segments: torch.Tensor, window: int, column: int,
            gain: float, offset: float, increment: bool) -> torch.Tensor:
    """Self-fed H-step prediction of one DOF (the other inputs from the data, teacher-forced).

    ``segments`` (B, W + H, F) scaled inputs; the model's DOF sits in input ``column``. Each step
    the window's DOF column is the model's own past (data for the first W rows), and the next
    scaled value is ``own + gain * out + offset`` (increment target) or ``gain * out + offset``
    (next-value target), ``gain``/``offset`` mapping the scaled target to the scaled input.
    Returns (B, H): the predicted scaled DOF at rows W .. W + H - 1.
    """
    horizon = segments.shape[1] - window
    mask = torch.zeros(segments.shape[-1], dtype=segments.dtype, device=segments.device)
    mask[column] = 1.0
    own = segments[:, :window, column]
    preds = []
    for h in range(horizon):
        win = segments[:, h:h + window] * (1.0 - mask) + own[:, -window:, None] * mask
        nxt = gain * model(win) + offset + (own[:, -1] if increment else 0.0)
        preds.append(nxt)
        own = torch.cat([own, nxt[:, None]], dim=1)
    return torch.stack(preds, dim=1)


class RolloutDTCNModule(DTCNModule):
    """Fine-tuning on the multi-step simulation error of one DOF (beyond the paper).

    At 25 Hz a one-step increment is mostly sensor noise, so the one-step loss hardly sees the small
    bias that, fed back 25 times a second, makes a free-running simulation drift. The loss here is
    the mean squared error of an H-step self-fed rollout (``rollout``) in scaled state units; the
    validation RMSE is in the DOF's physical units.
    """

    def __init__(self, cfg: DTCNConfig, lr: float, weight_decay: float, window: int, column: int,
                 gain: float, offset: float, increment: bool, state_std: float):
        super().__init__(cfg, lr, weight_decay, state_std)
        self.rollout_args = dict(window=int(window), column=int(column), gain=float(gain),
                                 offset=float(offset), increment=bool(increment))

    def _loss(self, batch):
        seg, y = batch
        return torch.nn.functional.mse_loss(rollout(self.model, seg, **self.rollout_args), y)

    def training_step(self, batch, batch_idx):
        loss = self._loss(batch)
        if not torch.isfinite(loss):
            raise TrainingDiverged(f"rollout loss is {loss.item()} at epoch {self.current_epoch} "
                                   f"(lr={self.lr:g}, weight_decay={self.weight_decay:g})")
        self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        return loss

    def validation_step(self, batch, batch_idx):
        mse = self._loss(batch)
        self.log("val_loss", mse, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        self.log("val_rmse", torch.sqrt(mse) * self.y_std, on_step=False, on_epoch=True,
                 batch_size=len(batch[0]))
