"""DTCNBatch: M DTCNs trained as one network behave like M separate models (forward, gradients,
RowAdam), export back exactly, and never leak into their zero padding."""

from __future__ import annotations

import copy

import pytest
import torch

from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.stack import DTCNBatch, stack_weights, stacked_forward

SIZES = [(5, 3), (9, 7), (4, 2)]  # (neurons, keys): different sizes, so the stack is padded
W, F = 12, 6


def members(seed=0, dropout=0.0):
    torch.manual_seed(seed)
    return [DTCN(DTCNConfig(F, W, filters=8, neurons=n, keys=k, dropout=dropout))
            for n, k in SIZES]


def data(seed=1, B=16):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(B, W, F, generator=g), torch.randn(B, len(SIZES), generator=g)


def padding_mask(models) -> dict[str, torch.Tensor]:
    """True where a stacked weight is a real entry of some member (not zero padding)."""
    ones = [copy.deepcopy(m) for m in models]
    with torch.no_grad():
        for m in ones:
            for p in m.parameters():
                p.fill_(1.0)
    return {n: t != 0 for n, t in stack_weights(ones).items() if n != "q_scale"}


def test_forward_equals_the_members_one_by_one_shared_and_per_model_inputs():
    models = [m.eval() for m in members()]
    batch = DTCNBatch(models).eval()
    x, _ = data()
    per_model = torch.randn(16, len(models), W, F)
    with torch.no_grad():
        shared = batch(x)
        ref = torch.stack([m(x) for m in models], dim=1)
        own = stacked_forward(batch.stacked(), batch.cfg, batch.M, per_model)
        own_ref = torch.stack([m(per_model[:, i]) for i, m in enumerate(models)], dim=1)
    assert shared.shape == (16, 3) and own.shape == (16, 3)
    torch.testing.assert_close(shared, ref, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(own, own_ref, atol=1e-5, rtol=1e-5)
    # per-model inputs that are all the same input give the shared result
    with torch.no_grad():
        same = stacked_forward(batch.stacked(), batch.cfg, batch.M, x[:, None].expand(-1, 3, -1, -1))
    torch.testing.assert_close(same, shared, atol=1e-5, rtol=1e-5)


def test_gradients_equal_the_separate_models_gradients():
    models = members()
    batch = DTCNBatch(models)
    x, y = data()
    ((batch(x) - y) ** 2).mean(0).sum().backward()
    grads = []
    for i, m in enumerate(models):
        m.zero_grad()
        ((m(x) - y[:, i]) ** 2).mean().backward()
        g = copy.deepcopy(m)
        with torch.no_grad():
            for pg, p in zip(g.parameters(), m.parameters(), strict=True):
                pg.copy_(p.grad)
        grads.append(g)
    expected = stack_weights(grads)  # the separate gradients in the stacked layout
    for name, tensor in expected.items():
        if name == "q_scale":
            continue
        got = batch.weights[name.replace(".", "_")].grad
        # the attention key bias has a zero gradient (softmax ignores a shift of all scores)
        atol = 1e-6 if name == "bk" else 1e-5
        torch.testing.assert_close(got, tensor, atol=atol, rtol=1e-4, msg=name)
    for name, real in padding_mask(models).items():  # padding gets exactly no gradient
        assert torch.all(batch.weights[name.replace(".", "_")].grad[~real] == 0), name


LRS, WDS, STEPS = [1e-3, 5e-3, 2e-3], [0.0, 1e-1, 1e-2], 5


def _train_alone(model, i, x, y, lr, wd):
    opt = torch.optim.Adam(model.parameters(), lr=lr, weight_decay=wd)
    for _ in range(STEPS):
        opt.zero_grad()
        ((model(x) - y[:, i]) ** 2).mean().backward()
        opt.step()
    return model


def _max_diffs(a: DTCN, b: DTCN) -> dict[str, float]:
    pb = dict(b.named_parameters())
    return {n: float((p - pb[n]).detach().abs().max()) for n, p in a.named_parameters()}


def test_row_adam_trains_each_member_as_torch_adam_trains_it_alone():
    models = members()
    batch = DTCNBatch(models)
    opt = batch.optimizer(LRS, WDS)
    x, y = data()
    for _ in range(STEPS):
        opt.zero_grad()
        ((batch(x) - y) ** 2).mean(0).sum().backward()
        opt.step()
    trained = batch.export()
    for i, m in enumerate(models):
        alone = _train_alone(copy.deepcopy(m), i, x, y, LRS[i], WDS[i])
        diffs = _max_diffs(trained[i], alone)
        moved = max(_max_diffs(alone, m).values())
        assert moved > 0.5 * STEPS * LRS[i]  # Adam moved the weights by about lr per step
        for name, d in diffs.items():
            # the key bias: rounding noise in a zero gradient, amplified by Adam up to ~lr a step
            tol = 2 * STEPS * LRS[i] if name == "attention.key.bias" else 1e-5
            assert d <= tol, (i, name, d)
        # the test can fail: the same member trained alone with another member's lr is far off
        other = _train_alone(copy.deepcopy(m), i, x, y, LRS[(i + 1) % 3], WDS[i])
        assert max(v for n, v in _max_diffs(trained[i], other).items()
                   if n != "attention.key.bias") > 100 * 1e-5


def test_weight_decay_is_per_member():
    models = members()
    x, y = data()
    no_wd, wd = DTCNBatch(models), DTCNBatch(models)
    for net, wds in ((no_wd, [0.0, 0.0, 0.0]), (wd, [0.0, 0.5, 0.0])):
        opt = net.optimizer(LRS, wds)
        for _ in range(3):
            opt.zero_grad()
            ((net(x) - y) ** 2).mean(0).sum().backward()
            opt.step()
    a, b = no_wd.export(), wd.export()
    for i in (0, 2):  # untouched members: bit for bit the same
        assert all(torch.equal(p, q) for p, q in zip(a[i].parameters(), b[i].parameters(),
                                                      strict=True))
    assert not all(torch.equal(p, q) for p, q in zip(a[1].parameters(), b[1].parameters(),
                                                      strict=True))


def test_export_round_trip_is_exact():
    models = members()
    batch = DTCNBatch(models)
    for m, e in zip(models, batch.export(), strict=True):
        assert e.cfg == m.cfg and not e.training
        for (n, p), (_, q) in zip(m.state_dict().items(), e.state_dict().items(), strict=True):
            assert torch.equal(p, q), n
    # trained weights too: stack -> export -> stack gives the same tensors bit for bit
    x, y = data()
    opt = batch.optimizer(LRS, WDS)
    for _ in range(2):
        opt.zero_grad()
        ((batch(x) - y) ** 2).mean(0).sum().backward()
        opt.step()
    again = DTCNBatch(batch.export())
    for n in batch.names:
        key = n.replace(".", "_")
        assert torch.equal(batch.weights[key], again.weights[key]), n


def test_member_state_and_load_member_state():
    models = members()
    a, b = DTCNBatch(models), DTCNBatch(members(seed=5))
    state = a.member_state(1)
    before = [copy.deepcopy(m.state_dict()) for m in b.export()]
    b.load_member_state(1, state)
    after = b.export()
    for n, t in after[1].state_dict().items():  # member 1 is a's member 1 now ...
        assert torch.equal(t, models[1].state_dict()[n]), n
    for i in (0, 2):  # ... the others are untouched
        for n, t in after[i].state_dict().items():
            assert torch.equal(t, before[i][n]), n
    # a copy: changing the batch later does not change the saved state
    with torch.no_grad():
        for p in a.parameters():
            p.add_(1.0)
    a.load_member_state(1, state)
    assert all(torch.equal(t, models[1].state_dict()[n]) for n, t in a.export()[1].state_dict().items())


def test_padding_stays_exactly_zero_while_training():
    models = members(dropout=0.1)  # dropout on: masks drawn for the stacked activations
    batch = DTCNBatch(models).train()
    mask = padding_mask(models)
    assert any((~m).any() for m in mask.values())  # the sizes differ: there is padding
    opt = batch.optimizer(LRS, [1e-2] * 3)
    x, y = data()
    for _ in range(5):
        opt.zero_grad()
        ((batch(x) - y) ** 2).mean(0).sum().backward()
        opt.step()
    for name, real in mask.items():
        w = batch.weights[name.replace(".", "_")]
        assert torch.all(w[~real] == 0), name
        assert torch.isfinite(w).all()


def test_batch_refuses_models_that_cannot_be_stacked():
    a = DTCN(DTCNConfig(F, W, filters=8))
    b = DTCN(DTCNConfig(F, W, filters=16))
    with pytest.raises(ValueError, match="differ"):
        DTCNBatch([a, b])
