"""Inverted dropout with its mask drawn by NumPy, for the stacked forward on the CPU.

``auvid.models.stack`` applies it after every TCN convolution in training mode (Table 2's dropout).
On the CPU NumPy's PCG64 draws the mask faster than torch's Bernoulli draws
(``benchmarks/README.md`` has the training-speed measurements); elsewhere it is
``torch.nn.functional.dropout``.
"""

from __future__ import annotations

import torch
from torch import nn


class _CPUDropout(torch.autograd.Function):
    """Inverted dropout (as ``nn.functional.dropout``) with a NumPy PCG64 mask.

    The generator is seeded from torch's RNG, one draw per call, so ``torch.manual_seed`` still
    fixes the masks. It is faster on the CPU than torch's Bernoulli draws (measurements:
    ``benchmarks/README.md``).
    """

    @staticmethod
    def forward(ctx, x, p):
        import numpy as np

        seed = int(torch.randint(0, 2**62, (1,)).item())
        keep = torch.from_numpy(np.random.default_rng(seed).random(x.shape, dtype=np.float32) >= p)
        ctx.save_for_backward(keep)
        ctx.scale = 1.0 / (1.0 - p)
        return x.mul(keep).mul_(ctx.scale)

    @staticmethod
    def backward(ctx, grad):
        (keep,) = ctx.saved_tensors
        return grad.mul(keep).mul_(ctx.scale), None


def dropout(x: torch.Tensor, p: float, training: bool) -> torch.Tensor:
    """``nn.functional.dropout(x, p, training)``, drawn by ``_CPUDropout`` on the CPU."""
    if not training or p == 0.0:
        return x
    if x.device.type == "cpu" and 0.0 < p < 1.0:
        return _CPUDropout.apply(x, p)
    return nn.functional.dropout(x, p, training)
