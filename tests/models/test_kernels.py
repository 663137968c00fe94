"""The fused ReLU + dropout of the DTCN training pass gives torch's separate operators' numbers bit
for bit: values, gradients, the mask's random stream, NaN and zero signs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from auvid._jit import HAVE_NUMBA
from auvid.models.dtcn import relu_dropout

P = 0.1


def reference(h: torch.Tensor, p: float, seed: int) -> torch.Tensor:
    """relu, then inverted dropout with the mask drawn as the fused operator draws it."""
    torch.manual_seed(seed)
    draw = int(torch.randint(0, 2**62, (1,)).item())
    keep = torch.from_numpy(np.random.default_rng(draw).random(h.shape, dtype=np.float32) >= p)
    return torch.relu(h).mul(keep).mul(1.0 / (1.0 - p))


def inputs(seed=0, shape=(16, 24, 10)):
    g = torch.Generator().manual_seed(seed)
    h = torch.randn(shape, generator=g)
    h.view(-1)[:40] = 0.0  # ties at zero: relu's gradient there is 0
    return h, torch.randn(shape, generator=g)


@pytest.mark.skipif(not HAVE_NUMBA, reason="the fused kernels need numba")
def test_values_and_gradients_equal_relu_then_dropout_bit_for_bit():
    h, w = inputs()
    a = h.clone().requires_grad_()
    torch.manual_seed(5)
    out = relu_dropout(a, P, training=True)
    (out * w).sum().backward()
    b = h.clone().requires_grad_()
    ref = reference(b, P, 5)
    (ref * w).sum().backward()
    assert torch.equal(out, ref)
    assert torch.equal(a.grad, b.grad)
    kept = (out != 0).float().mean().item()  # about (1 - p) of the positive half
    assert 0.40 < kept < 0.50
    # the same seed gives the same mask, another seed another one
    torch.manual_seed(5)
    assert torch.equal(relu_dropout(h, P, training=True), out)
    torch.manual_seed(6)
    assert not torch.equal(relu_dropout(h, P, training=True), out)


@pytest.mark.skipif(not HAVE_NUMBA, reason="the fused kernels need numba")
def test_nan_stays_nan_and_zeros_are_positive():
    h, _ = inputs(shape=(4, 8, 10))
    h[0, 0, :] = float("nan")
    torch.manual_seed(2)
    out = relu_dropout(h, P, training=True)
    assert torch.isnan(out[0, 0]).all()  # relu(NaN) is NaN, kept or dropped
    ref = reference(h, P, 2)
    finite = ~torch.isnan(ref)
    assert torch.equal(out[finite], ref[finite])
    zeros = out[finite] == 0
    assert not torch.signbit(out[finite][zeros]).any()  # +0 where relu or the mask gives 0


def test_evaluation_is_relu_alone():
    h, _ = inputs()
    assert torch.equal(relu_dropout(h, P, training=False), torch.relu(h))
    assert torch.equal(relu_dropout(h, 0.0, training=True), torch.relu(h))
