"""numba kernels of the DTCN training pass (CPU): ReLU and dropout fused, forward and backward.

They give the numbers of torch's separate operators bit for bit: the same float32 operations
(``tests/models/test_kernels.py``).
"""

from __future__ import annotations

import numpy as np

from auvid._jit import njit

_ZERO = np.float32(0.0)


@njit(cache=True)
def relu_dropout_forward(h, u, p, scale, out, keep):  # pragma: no cover - compiled
    """``out = dropout(relu(h))`` with the mask ``u >= p`` (flat float32); ``keep`` marks the
    units that pass both."""
    for i in range(h.size):
        x = h[i]
        if x > 0 and u[i] >= p:
            out[i] = x * scale
            keep[i] = True
        else:
            out[i] = x if x != x else _ZERO  # NaN stays NaN, as relu leaves it
            keep[i] = False


@njit(cache=True)
def relu_dropout_backward(g, keep, scale, out):  # pragma: no cover - compiled
    """The gradient of ``relu_dropout_forward``'s input: ``g * scale`` on the kept units, else 0."""
    for i in range(g.size):
        out[i] = g[i] * scale if keep[i] else _ZERO
