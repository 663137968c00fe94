"""Stacked DTCNs evaluated with NumPy: the CPU engine of free-running simulation.

A free-running simulation steps one to a few rows thousands of times. At those sizes a forward
pass is a few dozen small matrix products, and PyTorch's per-operator overhead and its batched
matrix product on small operands cost more than the arithmetic; NumPy's ``matmul`` on the same
operands does not. ``NumpyDTCN`` holds the weights of ``auvid.models.dtcn.stack_weights`` rearranged
once for row-major products:

* each TCN convolution is one batched product of the im2col window, ``(G, B*L, k*C) @ (G, k*C,
  out)`` over the G = 2M TCNs; on a shared input the first layer (and its 1x1 skip) is one product
  per direction for all M models;
* the 2M GRUs (Eq. 10-13) take their input projections in one product; their recurrences,
  attention (Eq. 14, 1/sqrt(keys) folded into the query weights) and the head run in one compiled
  loop (``_recurrence_head``) over each GRU's own hidden units, not the padded ones, with the
  gates' tanh and sigmoid as a rational function that the compiler vectorises (``_tanh``).

It computes what ``stacked_forward`` computes in eval mode (dropout is the identity), equal up to
float32 rounding; training, large batches and GPUs stay with the PyTorch modules.
"""

from __future__ import annotations

import math

import numpy as np

from auvid._jit import njit

# Rational approximation of tanh on [-9, 9] (beyond it tanh is +-1 in float32): the 13/6-degree
# interpolant of Eigen's ``generic_fast_tanh_float`` (also in ONNX Runtime's MLAS), within a couple
# of float32 ulp; odd numerator coefficients alpha_1..alpha_13, even denominator beta_0..beta_6.
_ALPHA = tuple(np.float32(a) for a in (4.89352455891786e-03, 6.37261928875436e-04,
                                       1.48572235717979e-05, 5.12229709037114e-08,
                                       -8.60467152213735e-11, 2.00018790482477e-13,
                                       -2.76076847742355e-16))
_BETA = tuple(np.float32(b) for b in (4.89352518554385e-03, 2.26843463243900e-03,
                                      1.18534705686654e-04, 1.19825839466702e-06))
_A1, _A3, _A5, _A7, _A9, _A11, _A13 = _ALPHA
_B0, _B2, _B4, _B6 = _BETA
_NINE, _HALF = np.float32(9.0), np.float32(0.5)


@njit(cache=True, fastmath=True, inline="always")
def _tanh(x):
    x = min(max(x, -_NINE), _NINE)
    x2 = x * x
    p = ((((((_A13 * x2 + _A11) * x2 + _A9) * x2 + _A7) * x2 + _A5) * x2 + _A3) * x2 + _A1)
    q = (((_B6 * x2 + _B4) * x2 + _B2) * x2 + _B0)
    return x * p / q


@njit(cache=True, fastmath=True, inline="always")
def _sigmoid(x):
    return _HALF + _HALF * _tanh(_HALF * x)  # 1 / (1 + e^-x) = (1 + tanh(x / 2)) / 2


@njit(cache=True)
def _im2col(h, k, d, out):
    """Causal dilated im2col, zero before the window: h (N, B, L, C) -> out (N, B*L, k*C), tap i
    of output step l reading step l - (k-1-i) d."""
    N, B, L, C = h.shape
    for n in range(N):
        for b in range(B):
            for t in range(L):
                r = b * L + t
                for i in range(k):
                    src = t - (k - 1 - i) * d
                    for c in range(C):
                        out[n, r, i * C + c] = h[n, b, src, c] if src >= 0 else 0.0
    return out


@njit(cache=True)
def _bias_relu(y, b):
    """max(y + b, 0) in place: y (N, R, O), b (N, 1, O)."""
    N, R, O = y.shape
    for n in range(N):
        for r in range(R):
            for o in range(O):
                v = y[n, r, o] + b[n, 0, o]
                y[n, r, o] = v if v > 0.0 else 0.0
    return y


@njit(cache=True, fastmath=True)
def _recurrence_head(gi, w_hh, b_hh, sizes, w_qkv, b_qkv, w_o, b_o, w_head, b_head, out):
    """The 2M GRUs, attention and head of M models on B windows; writes ``out`` (B, M).

    ``gi`` (M, B, L, 2, 3Hp): input projections (bias included) per direction, gates r, z, n;
    ``w_hh`` (2M, Hp, 3Hp) and ``b_hh`` (2M, 3Hp), direction-major; ``sizes`` (2M,): the hidden
    units each GRU uses (the rest are padding and stay zero); ``w_qkv`` (M, 2Hp, 3K), ``b_qkv``
    (M, 3K), ``w_o`` (M, K, 2Hp), ``b_o`` (M, 2Hp), ``w_head`` (M, 2Hp), ``b_head`` (M,).
    """
    M, B, L = gi.shape[0], gi.shape[1], gi.shape[2]
    Hp = w_hh.shape[1]
    K = w_qkv.shape[2] // 3
    D = 2 * Hp
    gh = np.empty(3 * Hp, np.float32)
    h = np.empty(Hp, np.float32)
    hs = np.empty((L, D), np.float32)  # [forward h | reverse h] at each time step
    q = np.empty(K, np.float32)
    kv = np.empty((L, 2 * K), np.float32)
    score = np.empty(L, np.float32)
    z = np.empty(D, np.float32)
    for m in range(M):
        wq = w_qkv[m]
        for b in range(B):
            hs[:] = 0.0
            for d in range(2):  # forward, then reverse in reversed time
                g = d * M + m
                H, w, bias = sizes[g], w_hh[g], b_hh[g]
                h[:] = 0.0
                for step in range(L):
                    t = step if d == 0 else L - 1 - step
                    x = gi[m, b, t, d]
                    gh[:] = bias
                    for i in range(H):
                        hi, wi = h[i], w[i]
                        for j in range(H):
                            gh[j] += hi * wi[j]
                            gh[Hp + j] += hi * wi[Hp + j]
                            gh[2 * Hp + j] += hi * wi[2 * Hp + j]
                    for j in range(H):  # Eq. 10-13
                        r = _sigmoid(x[j] + gh[j])
                        u = _sigmoid(x[Hp + j] + gh[Hp + j])
                        n = _tanh(x[2 * Hp + j] + r * gh[2 * Hp + j])
                        h[j] = n + u * (h[j] - n)  # (1 - z) n + z h
                        hs[t, d * Hp + j] = h[j]
            # Eq. 14, only the last query: the head reads the last time step
            q[:] = b_qkv[m, :K]
            for i in range(D):
                hi = hs[L - 1, i]
                for k in range(K):
                    q[k] += hi * wq[i, k]
            top = -np.inf
            for t in range(L):
                kv[t] = b_qkv[m, K:]
                for i in range(D):
                    hi = hs[t, i]
                    for k in range(2 * K):
                        kv[t, k] += hi * wq[i, K + k]
                st = np.float32(0.0)
                for k in range(K):
                    st += kv[t, k] * q[k]
                score[t] = st
                top = max(top, st)
            total = np.float32(0.0)
            for t in range(L):
                score[t] = math.exp(score[t] - top)
                total += score[t]
            z[:] = hs[L - 1] + b_o[m]
            for k in range(K):
                c = np.float32(0.0)
                for t in range(L):
                    c += score[t] * kv[t, K + k]
                c /= total
                for i in range(D):
                    z[i] += c * w_o[m, k, i]
            y = b_head[m]
            for i in range(D):
                y += z[i] * w_head[m, i]
            out[b, m] = y


class NumpyDTCN:
    """M stacked DTCNs in inference: ``(B, W, F)`` (one input for all) or ``(B, M, W, F)`` (model m
    reads ``x[:, m]``) -> ``(B, M)``, float32.

    Parameters
    ----------
    weights : dict of str to torch.Tensor
        ``auvid.models.dtcn.stack_weights`` of the M models.
    cfg : DTCNConfig
        Their common Table 2 settings.
    """

    def __init__(self, weights: dict, cfg):
        W = {k: v.detach().cpu().numpy().astype(np.float32) for k, v in weights.items()}
        self.M = M = int(W["q_scale"].shape[0])
        self.k = cfg.kernel_size
        G = 2 * M
        self.blocks = []  # per block: ([(grouped (w, b), shared (w, b), dilation) per layer], skip)
        for b in range(cfg.blocks):
            layers = [(*self._conv_weights(W[f"tcn{b}.{j}.w"], W[f"tcn{b}.{j}.b"], G), 2 ** b)
                      for j in range(cfg.conv_layers)]
            skip = self._conv_weights(W[f"skip{b}.w"], W[f"skip{b}.b"], G) \
                if f"skip{b}.w" in W else None
            self.blocks.append((layers, skip))
        self.hp = int(W["w_hh"].shape[1])
        self.w_ih, self.b_ih = W["w_ih"], W["b_ih"]  # (M, 2F, 6Hp), (M, 1, 6Hp)
        self.w_hh, self.b_hh = W["w_hh"], np.ascontiguousarray(W["b_hh"][:, 0])  # (2M, Hp, 3Hp), (2M, 3Hp)
        s = W["q_scale"]
        self.keys = int(W["wq"].shape[-1])
        self.w_qkv = np.ascontiguousarray(np.concatenate(
            [W["wq"] * s[:, None, None], W["wk"], W["wv"]], axis=-1))  # (M, 2Hp, 3K)
        self.b_qkv = np.ascontiguousarray(np.concatenate(
            [W["bq"] * s[:, None], W["bk"], W["bv"]], axis=-1))  # (M, 3K)
        self.w_o, self.b_o = W["wo"], W["bo"]  # (M, K, 2Hp), (M, 2Hp)
        self.w_head, self.b_head = W["wh"], W["bh"]  # (M, 2Hp), (M,)
        self.sizes = self._hidden_sizes()

    def _conv_weights(self, w: np.ndarray, b: np.ndarray, G: int):
        """A grouped conv weight (G*out, C, k) as (G, k*C, out), tap-major like the im2col window,
        and the same for a shared input: (2, k*C, M*out), one product per direction."""
        out, C, k = w.shape[0] // G, w.shape[1], w.shape[2]
        wg = np.ascontiguousarray(w.reshape(G, out, C, k).transpose(0, 3, 2, 1).reshape(G, k * C, out))
        bg = b.reshape(G, 1, out)
        ws = np.ascontiguousarray(wg.reshape(2, self.M, k * C, out).transpose(0, 2, 1, 3)
                                  .reshape(2, k * C, self.M * out))
        return (wg, bg), (ws, bg.reshape(2, 1, self.M * out))

    @staticmethod
    def _window(h: np.ndarray, k: int, d: int) -> np.ndarray:
        """im2col of a causal dilated convolution: (N, B, L, C) -> (N, B*L, k*C), zero past."""
        N, B, L, C = h.shape
        return _im2col(h, k, d, np.empty((N, B * L, k * C), np.float32))

    def _spread(self, y: np.ndarray, B: int, L: int) -> np.ndarray:
        """A shared-input product (2, B*L, M*out) as the 2M TCNs' (2M, B, L, out)."""
        out = y.shape[-1] // self.M
        return y.reshape(2, B, L, self.M, out).transpose(0, 3, 1, 2, 4).reshape(2 * self.M, B, L, out)

    def tcn(self, x: np.ndarray) -> np.ndarray:
        """The 2M TCNs: (B, L, F) or (B, M, L, F) -> (2M, B, L, filters), the backward ones on the
        time-reversed input (in reversed time)."""
        M, shared = self.M, x.ndim == 3
        B, L = x.shape[0], x.shape[-2]
        if shared:
            h_in = np.stack([x, x[:, ::-1]])  # (2, B, L, F)
        else:
            xm = x.transpose(1, 0, 2, 3)  # (M, B, L, F)
            h_in = np.concatenate([xm, xm[:, :, ::-1]])  # (2M, B, L, F)
        first = shared
        for layers, skip in self.blocks:
            h = h_in
            for grouped, fused, d in layers:
                w, b = fused if first else grouped
                y = _bias_relu(np.matmul(self._window(h, self.k, d), w), b)
                h = self._spread(y, B, L) if first else y.reshape(2 * M, B, L, -1)
                first = False
            still_shared = h_in.shape[0] != 2 * M  # block 0 of a shared input, M > 1
            if skip is None:
                res = np.repeat(h_in, M, axis=0) if still_shared else h_in
            else:
                w, b = skip[1] if still_shared else skip[0]
                y = np.matmul(h_in.reshape(h_in.shape[0], B * L, -1), w)
                y += b
                res = self._spread(y, B, L) if still_shared else y.reshape(2 * M, B, L, -1)
            h += res
            np.maximum(h, 0.0, out=h)
            h_in = h
        return h_in

    def _hidden_sizes(self) -> np.ndarray:
        """Per GRU, 1 + the last unit whose candidate n has a nonzero input weight or bias: the
        units beyond it get n = tanh(0) = 0, so from h = 0 they stay 0 and can be skipped."""
        M, Hp = self.M, self.hp
        n_in = self.w_ih.reshape(M, -1, 2, 3, Hp)[:, :, :, 2].transpose(2, 0, 1, 3)
        n_in = np.abs(n_in.reshape(2 * M, -1, Hp)).sum(axis=1)  # (2M, Hp)
        n_in += np.abs(self.b_ih.reshape(M, 2, 3, Hp)[:, :, 2].transpose(1, 0, 2).reshape(2 * M, Hp))
        n_in += np.abs(self.w_hh[:, :, 2 * Hp:]).sum(axis=1) + np.abs(self.b_hh[:, 2 * Hp:])
        live = n_in > 0
        return np.array([Hp - int(np.argmax(row[::-1])) if row.any() else 0 for row in live],
                        dtype=np.int64)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        M = self.M
        y = self.tcn(x)
        seq = np.concatenate([y[:M], y[M:, :, ::-1]], axis=-1)  # (M, B, L, 2F)
        _, B, L, F2 = seq.shape
        gi = np.matmul(seq.reshape(M, B * L, F2), self.w_ih)
        gi += self.b_ih
        out = np.empty((B, M), np.float32)
        _recurrence_head(gi.reshape(M, B, L, 2, 3 * self.hp), self.w_hh, self.b_hh, self.sizes,
                         self.w_qkv, self.b_qkv, self.w_o, self.b_o, self.w_head, self.b_head, out)
        return out
