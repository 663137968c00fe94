"""Shapes of every DTCN block, causality, the stacked ensemble module, and a loss that falls."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from auvid.models.dtcn import (
    DTCN,
    TCN,
    BiTCN,
    CausalConv1d,
    DTCNConfig,
    ResidualBlock,
    SelfAttention,
)
from auvid.models.stack import StackedDTCN

CFG = DTCNConfig(n_inputs=10, window=12, filters=16, neurons=8, keys=4)


def test_causal_conv_shape_and_no_future_leak():
    conv = CausalConv1d(3, 5, kernel_size=5, dilation=2)
    x = torch.randn(2, 3, 20)
    y = conv(x)
    assert y.shape == (2, 5, 20)
    x2 = x.clone()
    x2[..., 15:] += 10.0  # change the future only
    assert torch.allclose(conv(x2)[..., :15], y[..., :15])
    assert not torch.allclose(conv(x2)[..., 15:], y[..., 15:])


def test_residual_block_tcn_bitcn_shapes():
    x = torch.randn(4, 10, 12)
    assert ResidualBlock(10, 16, 5, 1, 2, 0.1)(x).shape == (4, 16, 12)
    tcn = TCN(10, CFG)
    assert len(tcn.blocks) == CFG.blocks
    assert [b.net[0].dilation[0] for b in tcn.blocks] == [1, 2]  # Table 2: 2^(n-1)
    assert tcn(x).shape == (4, 16, 12)
    assert BiTCN(CFG)(torch.randn(4, 12, 10)).shape == (4, 12, 32)


def test_bitcn_backward_branch_sees_the_future():
    m = BiTCN(CFG).eval()
    x = torch.randn(1, 12, 10)
    x2 = x.clone()
    x2[:, -1] += 5.0
    y, y2 = m(x), m(x2)
    # forward half at t=0 ignores the last sample, the backward half does not
    assert torch.allclose(y[:, 0, :16], y2[:, 0, :16])
    assert not torch.allclose(y[:, 0, 16:], y2[:, 0, 16:])


def test_attention_and_dtcn_shapes():
    h = torch.randn(3, 12, 16)
    assert SelfAttention(16, 4)(h).shape == (3, 12, 16)
    model = DTCN(CFG)
    assert model(torch.randn(3, 12, 10)).shape == (3,)
    assert model.bigru.hidden_size == CFG.neurons and model.bigru.bidirectional
    assert model.attention.query.out_features == CFG.keys


def test_stacked_dtcn_equals_the_models_one_by_one():
    torch.manual_seed(1)
    sizes = [(5, 3), (9, 7), (4, 2)]
    models = [DTCN(DTCNConfig(10, 12, filters=16, neurons=n, keys=k)).eval() for n, k in sizes]
    stacked = StackedDTCN(models).eval()
    x = torch.randn(6, 12, 10)
    with torch.no_grad():
        ref = torch.stack([m(x) for m in models], dim=1)
        got = stacked(x)
    assert got.shape == (6, 3)
    assert torch.allclose(ref, got, atol=1e-5)


ENGINE_CASES = [
    ({"filters": 16}, [(6, 3), (8, 5), (3, 2)]),  # 1x1 skip on the first block
    ({"filters": 10, "kernel_size": 3, "blocks": 3, "conv_layers": 1}, [(4, 2), (6, 6)]),  # no skip
    ({"filters": 16}, [(7, 4)]),  # one model
]


@pytest.mark.parametrize("batch", [1, 4])
@pytest.mark.parametrize(("settings", "sizes"), ENGINE_CASES)
def test_numpy_engine_equals_the_models_one_by_one(settings, sizes, batch):
    from auvid.models.engine import NumpyDTCN
    from auvid.models.stack import stack_weights

    torch.manual_seed(2)
    models = [DTCN(DTCNConfig(10, 10, **settings, neurons=n, keys=k)).eval() for n, k in sizes]
    engine = NumpyDTCN(stack_weights(models), [m.cfg for m in models])
    shared = torch.randn(batch, 10, 10)
    own = torch.randn(batch, len(models), 10, 10)  # model m reads own[:, m]
    with torch.no_grad():
        ref_shared = torch.stack([m(shared) for m in models], dim=1).numpy()
        ref_own = torch.stack([m(own[:, i]) for i, m in enumerate(models)], dim=1).numpy()
    got = engine(shared.numpy())
    assert got.shape == (batch, len(models)) and got.dtype == np.float32
    np.testing.assert_allclose(got, ref_shared, atol=1e-5)
    np.testing.assert_allclose(engine(own.numpy()), ref_own, atol=1e-5)
    # a row's output depends on that row only
    np.testing.assert_allclose(engine(shared.numpy()[:1]), got[:1], atol=1e-6)


def test_engine_runs_each_gru_over_its_own_units_and_its_gates_stay_within_float32():
    from auvid.models.engine import NumpyDTCN, _sigmoid, _tanh
    from auvid.models.stack import stack_weights

    torch.manual_seed(4)
    sizes = [(5, 2), (12, 3), (9, 4)]
    models = [DTCN(DTCNConfig(10, 10, filters=8, neurons=n, keys=k)).eval() for n, k in sizes]
    engine = NumpyDTCN(stack_weights(models), [m.cfg for m in models])
    assert engine.hp == 12
    # the recurrent weights of each GRU without the padding: 3 H^2 per GRU, two GRUs per model
    assert engine.w_hh.size == 2 * sum(3 * n * n for n, _ in sizes)
    x_in = torch.randn(3, 10, 10)
    with torch.no_grad():
        ref = torch.stack([m(x_in) for m in models], dim=1).numpy()
    np.testing.assert_allclose(engine(x_in.numpy()), ref, atol=1e-5)
    # configs that are not the weights' (order swapped) are refused, not run
    with pytest.raises(ValueError, match=r"configs \(neurons \[12, 5, 9\]"):
        NumpyDTCN(stack_weights(models), [models[1].cfg, models[0].cfg, models[2].cfg])
    x = np.linspace(-12, 12, 4801, dtype=np.float32)
    tanh = np.array([_tanh(v) for v in x])
    sigmoid = np.array([_sigmoid(v) for v in x])
    assert np.abs(tanh - np.tanh(x.astype(np.float64))).max() < 5e-7
    assert np.abs(sigmoid - 1 / (1 + np.exp(-x.astype(np.float64)))).max() < 5e-7
    assert tanh[0] == -1 and tanh[-1] == 1  # saturated beyond |x| = 9


def test_predictor_uses_the_engine_for_small_batches_and_the_module_for_large_ones():
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.features import Scaler

    torch.manual_seed(3)
    models = [DTCN(DTCNConfig(10, 10, filters=16, neurons=n, keys=k)).eval()
              for n, k in [(6, 3), (8, 5)]]
    scaler = Scaler(np.zeros(10), np.ones(10), np.zeros(2), np.full(2, 0.1))
    fast = DTCNPredictor("dtcn", models, ["u", "r"], scaler, "increment")
    module = DTCNPredictor("dtcn", models, ["u", "r"], scaler, "increment", engine=False)

    class Counting:  # the real engine, recording the batch sizes it is given
        def __init__(self, engine):
            self.engine, self.rows = engine, []

        def __call__(self, x):
            self.rows.append(len(x))
            return self.engine(x)

    fast.engine = Counting(fast.engine)
    rng = np.random.default_rng(0)
    for batch in (1, 3, DTCNPredictor.numpy_max_batch, 20):
        x, state = rng.normal(size=(batch, 10, 10)), rng.normal(size=(batch, 12))
        np.testing.assert_allclose(fast.predict(x, state, None), module.predict(x, state, None),
                                   atol=1e-6)
    assert fast.engine.rows == [1, 3, DTCNPredictor.numpy_max_batch]  # 20: the module


def test_stacked_refuses_mismatched_models():
    a = DTCN(DTCNConfig(10, 12, filters=16))
    b = DTCN(DTCNConfig(10, 8, filters=16))
    with pytest.raises(ValueError, match="differ"):
        StackedDTCN([a, b])


def test_stacked_training_loss_falls_on_a_synthetic_series():
    import lightning.pytorch as pl

    from auvid.models.lightning import KeepBest, OneStepLoss, StackDataModule, StackModule

    torch.manual_seed(0)
    t = np.arange(400) * 0.04
    u = np.stack([np.sin(0.7 * t), np.cos(1.3 * t)], axis=1)
    W = 8
    idx = np.arange(W - 1, len(t) - 1)
    x = np.stack([u[i - W + 1:i + 1] for i in idx]).astype(np.float32)
    y = (u[idx + 1] - u[idx]).astype(np.float32)  # both columns' increments: one model each
    y = (y - y.mean(0)) / y.std(0)
    models = [DTCN(DTCNConfig(n_inputs=2, window=W, filters=8, neurons=n, keys=k, dropout=0.0))
              for n, k in [(6, 3), (4, 2)]]
    module = StackModule(models, lrs=[3e-3, 3e-3], weight_decays=[0.0, 0.0], loss=OneStepLoss())
    es = np.arange(len(x)) % 4 == 3  # every 4th window for early stopping
    dm = StackDataModule((x[~es], y[~es]), (x[es], y[es]), batch_size=32, seed=0)
    keep = KeepBest(2, patience=10)
    trainer = pl.Trainer(max_epochs=8, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False,
                         callbacks=[keep], num_sanity_val_steps=0)
    trainer.fit(module, datamodule=dm)
    history = np.array(keep.history)  # (epochs, models): early-stopping MSE per model
    assert history.shape == (8, 2)
    assert np.all(history[-1] < 0.5 * history[0])
    assert np.array_equal(keep.best, history.min(0))
    assert list(keep.best_epoch) == list(history.argmin(0))
