"""The Lightning pieces of stacked training: seeded batches, the losses (one-step, rollout with a
horizon curriculum), early stopping per member."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from auvid.models.lightning import Batches, KeepBest, RolloutLoss, StackDataModule
from auvid.models.settings import SettingsValueError, SimulationTraining


def order(batches) -> list[int]:
    return [int(i) for (b,) in batches for i in b]


def test_batches_are_seeded_reshuffled_every_epoch_and_complete():
    ids = (torch.arange(10),)
    dm = StackDataModule((np.arange(10),), (np.arange(7),), batch_size=4, seed=3, es_batch_size=3)
    same = StackDataModule((np.arange(10),), (np.arange(7),), batch_size=4, seed=3)
    first, second = order(dm.train_dataloader()), order(dm.train_dataloader())
    assert sorted(first) == sorted(second) == list(range(10))  # every sample once per epoch
    assert first != second  # the stream goes on: another order in the next epoch
    assert [first, second] == [order(same.train_dataloader()), order(same.train_dataloader())]
    assert order(dm.val_dataloader()) == list(range(7))  # early stopping: in order
    assert [len(b[0]) for b in dm.val_dataloader()] == [3, 3, 1]
    assert len(Batches(ids, 4)) == 3 and order(Batches(ids, 4)) == list(range(10))


def test_horizon_curriculum_and_settings_checks():
    sim = SimulationTraining(mode="dof", epochs=4, horizon=25, horizon_start=5, stride=10,
                             batch_size=64, lr_factor=0.3, patience=4)
    assert [sim.horizon_at(e) for e in range(5)] == [5, 12, 18, 25, 25]
    assert SimulationTraining(**{**sim.__dict__, "epochs": 1}).horizon_at(0) == 25
    with pytest.raises(SettingsValueError, match="horizon_start <= horizon"):
        SimulationTraining(**{**sim.__dict__, "horizon_start": 30}).check()
    SimulationTraining(**{**sim.__dict__, "mode": "none", "horizon": 0}).check()  # unused: fine


def test_selection_settings_are_checked_through_the_composed_config():
    from synthetic import tiny_cfg

    from auvid.config import ConfigError

    assert tiny_cfg(["train.select.kind=rollout"]).train.select.kind == "rollout"
    for override, match in (("kind=best", r"train\.select.*best"),
                            ("horizon=0", r"train\.select\.horizon=0: .* greater than or equal to 1"),
                            ("stride=-1", r"train\.select\.stride=-1: .* greater than or equal to 1")):
        with pytest.raises(ConfigError, match=match):
            tiny_cfg([f"train.select.{override}"])


def test_rollout_loss_trains_on_the_curriculum_and_validates_on_the_full_horizon():
    from auvid.models.features import Scaler
    from auvid.models.rollout import RolloutPlan

    F, W = 3, 4
    scaler = Scaler(np.zeros(F), np.ones(F), np.zeros(2), np.ones(2))
    plan = RolloutPlan.build("dof", ["u", "r"], ["u", "r", "delta1"], ["u", "r"], scaler, "next",
                             0.04)
    calls = []

    def net(win):  # predicts 0 (the "next" target): one call per simulated step
        calls.append(win.shape)
        return torch.zeros(win.shape[0], 2)

    loss = RolloutLoss(plan, window=W, horizon=20, horizon_at=lambda e: 5 + e)
    seg = torch.ones(6, W + 20, F)
    per = loss(net, (seg,), 2, True)
    assert len(calls) == 7 and calls[0] == (6, 2, W, F)  # the curriculum's horizon at epoch 2
    calls.clear()
    val = loss(net, (seg,), 2, False)
    assert len(calls) == 20  # validation: the full horizon
    assert per.shape == val.shape == (2,)
    assert torch.equal(per, torch.ones(2))  # per-model mean squared error (0 against 1)


def test_keep_best_keeps_each_members_best_weights_and_stops_when_all_are_stale():
    import lightning.pytorch as pl

    from auvid.models.dtcn import DTCN, DTCNConfig
    from auvid.models.lightning import OneStepLoss, StackModule

    scripted = [[3.0, 2.0], [1.0, 4.0], [2.0, 5.0], [5.0, 6.0], [0.0, 0.0]]

    class Scripted(OneStepLoss):
        """The real one-step loss in training; scripted early-stopping losses per epoch."""

        def __call__(self, net, batch, epoch, training):
            real = super().__call__(net, batch, epoch, training)
            return real if training else torch.tensor(scripted[epoch]) + 0 * real

    snapshots = []

    class Snapshot(pl.Callback):
        def on_validation_end(self, trainer, module):
            snapshots.append([module.net.member_state(m) for m in range(2)])

    torch.manual_seed(0)
    models = [DTCN(DTCNConfig(2, 4, filters=4, neurons=3, keys=2)) for _ in range(2)]
    module = StackModule(models, [1e-2, 1e-2], [0.0, 0.0], Scripted())
    x, y = np.random.default_rng(0).normal(size=(2, 32, 4, 2)).astype(np.float32)
    dm = StackDataModule((x, y[:, -1]), (x, y[:, -1]), batch_size=8, seed=0)
    keep = KeepBest(2, patience=2)
    trainer = pl.Trainer(max_epochs=5, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False,
                         callbacks=[keep, Snapshot()], num_sanity_val_steps=0)
    trainer.fit(module, datamodule=dm)
    # member 0 stale at epochs 2, 3; member 1 at 1, 2, 3: stopped after epoch 3
    assert len(keep.history) == 4 and trainer.current_epoch == 4
    assert list(keep.best) == [1.0, 2.0] and list(keep.best_epoch) == [1, 0]
    keep.restore(module.net)
    for m, epoch in ((0, 1), (1, 0)):  # each member back at its own best epoch's weights
        now = module.net.member_state(m)
        assert all(torch.equal(now[n], t) for n, t in snapshots[epoch][m].items())
        assert not all(torch.equal(now[n], t) for n, t in snapshots[3][m].items())
