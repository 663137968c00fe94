"""Stacked DTCNs evaluated with NumPy: the CPU engine of free-running simulation.

A free-running simulation steps one to a few rows thousands of times. At those sizes a forward
pass is a few dozen small matrix products, and PyTorch's per-operator overhead and its batched
matrix product on small operands cost more than the arithmetic; NumPy's ``matmul`` on the same
operands does not. ``NumpyDTCN`` holds the weights of ``auvid.models.stack.stack_weights`` rearranged
once for row-major products:

* each TCN convolution is one batched product of the im2col window, ``(G, B*L, k*C) @ (G, k*C,
  out)`` over the G = 2M TCNs; on a shared input the first layer (and its 1x1 skip) is one product
  per direction for all M models;
* the 2M GRUs (Eq. 10-13) take their input projections in one product per model, over its own
  hidden units; their recurrences, attention (Eq. 14, 1/sqrt(keys) folded into the query weights)
  and the head run in one compiled loop (``_recurrence_head``) over each model's own hidden units
  and keys, not the padded ones, all B rows at once (each weight row is read once per step for
  every row), with the gates' tanh and sigmoid as a rational function that the compiler
  vectorises (``_tanh``).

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


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _tanh(x):
    x = min(max(x, -_NINE), _NINE)
    x2 = x * x
    p = ((((((_A13 * x2 + _A11) * x2 + _A9) * x2 + _A7) * x2 + _A5) * x2 + _A3) * x2 + _A1)
    q = (((_B6 * x2 + _B4) * x2 + _B2) * x2 + _B0)
    return x * p / q


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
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


@njit(cache=True, fastmath=True, error_model="numpy")
def _recurrence_head(L, gi, gi_at, b_ih, w_hh, hh_at, b_hh, sizes, keys, w_qkv, b_qkv, w_o, b_o,
                     w_head, b_head, out):
    """The 2M GRUs, attention and head of M models on B windows of L steps; writes ``out`` (B, M).

    Model m has H = ``sizes[m]`` hidden units per direction and k = ``keys[m]`` keys; its entries
    of the padded arrays come first:

    * ``gi[gi_at[m]:gi_at[m + 1]]``: its input projections (B, L, 2, 3H) without bias, per
      direction the gates r, z, n; ``b_ih`` (M, 2, 3Hp) their biases;
    * ``w_hh[hh_at[g]:hh_at[g + 1]]``: GRU g's (H, 3H) recurrent weights (g = m forward, M + m
      reverse), ``b_hh`` (2M, 3Hp) its biases;
    * ``w_qkv`` (M, 2Hp, 3K): rows [forward h | reverse h] (2H), columns [q | k | v] (k each);
      ``b_qkv`` (M, 3K); ``w_o`` (M, K, 2Hp), ``b_o`` (M, 2Hp), ``w_head`` (M, 2Hp), ``b_head`` (M,).

    ``error_model="numpy"``: no zero-division check, so the gate loops vectorise.
    """
    M, B, Hp = sizes.shape[0], out.shape[0], b_ih.shape[2] // 3
    K = w_qkv.shape[2] // 3
    gh = np.empty((B, 3 * Hp), np.float32)
    h = np.empty((B, Hp), np.float32)
    hs = np.empty((B, L, 2 * Hp), np.float32)  # [forward h | reverse h] at each time step
    q = np.empty((B, K), np.float32)
    kv = np.empty((B, L, 2 * K), np.float32)
    score = np.empty(L, np.float32)
    z = np.empty(2 * Hp, np.float32)
    for m in range(M):
        H, k_m = sizes[m], keys[m]
        H2, H3 = 2 * H, 3 * H
        x_m = gi[gi_at[m]:gi_at[m + 1]].reshape((B, L, 2, H3))
        for d in range(2):  # forward, then reverse in reversed time
            g = d * M + m
            w = w_hh[hh_at[g]:hh_at[g + 1]].reshape((H, H3))
            bias, bi = b_hh[g], b_ih[m, d]
            h[:] = 0.0
            for step in range(L):
                t = step if d == 0 else L - 1 - step
                for b in range(B):
                    gh[b, :H3] = bias[:H3]
                for i in range(H):  # (array views, not flat offsets: the loops vectorise)
                    wi = w[i]
                    for b in range(B):
                        hi, g_b = h[b, i], gh[b]
                        for j in range(H3):
                            g_b[j] += hi * wi[j]
                for b in range(B):
                    x, g_b, h_b, hs_t = x_m[b, t, d], gh[b], h[b], hs[b, t, d * H:]
                    for j in range(H):  # Eq. 10-13
                        r = _sigmoid((x[j] + bi[j]) + g_b[j])
                        u = _sigmoid((x[H + j] + bi[H + j]) + g_b[H + j])
                        n = _tanh((x[2 * H + j] + bi[2 * H + j]) + r * g_b[2 * H + j])
                        h_b[j] = n + u * (h_b[j] - n)  # (1 - z) n + z h
                        hs_t[j] = h_b[j]
        # Eq. 14, only the last query: the head reads the last time step
        wq = w_qkv[m]
        for b in range(B):
            q[b, :k_m] = b_qkv[m, :k_m]
            for t in range(L):
                kv[b, t, :2 * k_m] = b_qkv[m, k_m:3 * k_m]
        for i in range(H2):
            w_q, w_kv = wq[i, :k_m], wq[i, k_m:3 * k_m]
            for b in range(B):
                hi, q_b = hs[b, L - 1, i], q[b]
                for k in range(k_m):
                    q_b[k] += hi * w_q[k]
            for t in range(L):
                for b in range(B):
                    hi, kv_bt = hs[b, t, i], kv[b, t]
                    for k in range(2 * k_m):
                        kv_bt[k] += hi * w_kv[k]
        for b in range(B):
            top = -np.inf
            for t in range(L):
                st = np.float32(0.0)
                for k in range(k_m):
                    st += kv[b, t, k] * q[b, k]
                score[t] = st
                top = max(top, st)
            total = np.float32(0.0)
            for t in range(L):
                score[t] = math.exp(score[t] - top)
                total += score[t]
            for i in range(H2):
                z[i] = hs[b, L - 1, i] + b_o[m, i]
            for k in range(k_m):
                c = np.float32(0.0)
                for t in range(L):
                    c += score[t] * kv[b, t, k_m + k]
                c /= total
                w_ok = w_o[m, k]
                for i in range(H2):
                    z[i] += c * w_ok[i]
            y = b_head[m]
            w_h = w_head[m]
            for i in range(H2):
                y += z[i] * w_h[i]
            out[b, m] = y


class NumpyDTCN:
    """M stacked DTCNs in inference: ``(B, W, F)`` (one input for all) or ``(B, M, W, F)`` (model m
    reads ``x[:, m]``) -> ``(B, M)``, float32.

    Parameters
    ----------
    weights : dict of str to torch.Tensor
        ``auvid.models.stack.stack_weights`` of the M models.
    cfgs : list of DTCNConfig
        The M models' settings: common Table 2 settings, each its own ``neurons`` and ``keys``.
    """

    def __init__(self, weights: dict, cfgs: list):
        W = {k: v.detach().cpu().numpy().astype(np.float32) for k, v in weights.items()}
        cfg = cfgs[0]
        self.M = M = len(cfgs)
        self.k = cfg.kernel_size
        G = 2 * M
        self.blocks = []  # per block: ([(grouped (w, b), shared (w, b), dilation) per layer], skip)
        for b in range(cfg.blocks):
            layers = [(*self._conv_weights(W[f"tcn{b}.{j}.w"], W[f"tcn{b}.{j}.b"], G), 2 ** b)
                      for j in range(cfg.conv_layers)]
            skip = self._conv_weights(W[f"skip{b}.w"], W[f"skip{b}.b"], G) \
                if f"skip{b}.w" in W else None
            self.blocks.append((layers, skip))
        self.hp = Hp = int(W["w_hh"].shape[1])
        self.sizes = np.array([c.neurons for c in cfgs], np.int64)
        self.keys = np.array([c.keys for c in cfgs], np.int64)
        K = int(W["wq"].shape[-1])
        if (len(W["q_scale"]) != M or self.sizes.max() != Hp or self.keys.max() != K
                or not np.allclose(W["q_scale"], 1.0 / np.sqrt(self.keys))):
            raise ValueError(f"NumpyDTCN: configs (neurons {self.sizes.tolist()}, keys "
                             f"{self.keys.tolist()}) do not match the stacked weights of "
                             f"{len(W['q_scale'])} models (hidden size {Hp}, keys {K})")
        # Each model's own entries, moved to the front of the padded arrays (padding is zero and
        # stays zero, so leaving it out changes nothing): input projections (2F, 2 x 3H) per model
        # (gates r, z, n per direction), recurrent weights (H, 3H) per GRU in one flat array.
        w_ih = W["w_ih"].reshape(M, -1, 2, 3, Hp)
        self.w_in = [np.ascontiguousarray(w_ih[m, :, :, :, :H].reshape(w_ih.shape[1], 6 * H))
                     for m, H in enumerate(self.sizes)]
        self._widths = [w.shape[1] for w in self.w_in]
        self.b_in = np.zeros((M, 2, 3 * Hp), np.float32)
        w_hh = W["w_hh"].reshape(G, Hp, 3, Hp)
        b_hh = W["b_hh"].reshape(G, 3, Hp)
        self.b_hh = np.zeros((G, 3 * Hp), np.float32)
        hh = []
        for g in range(G):
            H = int(self.sizes[g % M])
            hh.append(w_hh[g, :H, :, :H].reshape(-1))
            self.b_hh[g, :3 * H] = b_hh[g, :, :H].reshape(-1)
        for m, H in enumerate(self.sizes):
            self.b_in[m, :, :3 * H] = W["b_ih"].reshape(M, 2, 3, Hp)[m, :, :, :H].reshape(2, -1)
        self.w_hh = np.concatenate(hh)
        self.hh_at = np.r_[0, np.cumsum([a.size for a in hh])].astype(np.int64)
        # attention and head: rows [forward h | reverse h] (2H), columns [q | k | v] (k each),
        # with the 1/sqrt(keys) scale folded into the query
        s = W["q_scale"]
        w_qkv = np.concatenate([W["wq"] * s[:, None, None], W["wk"], W["wv"]], axis=-1)
        b_qkv = np.concatenate([W["bq"] * s[:, None], W["bk"], W["bv"]], axis=-1)
        self.w_qkv = np.zeros((M, 2 * Hp, 3 * K), np.float32)
        self.b_qkv = np.zeros((M, 3 * K), np.float32)
        self.w_o = np.zeros((M, K, 2 * Hp), np.float32)
        self.b_o = np.zeros((M, 2 * Hp), np.float32)
        self.w_head = np.zeros((M, 2 * Hp), np.float32)
        for m, (H, k) in enumerate(zip(self.sizes, self.keys, strict=True)):
            rows = np.r_[0:H, Hp:Hp + H]
            cols = np.r_[0:k, K:K + k, 2 * K:2 * K + k]
            self.w_qkv[m, :2 * H, :3 * k] = w_qkv[m][np.ix_(rows, cols)]
            self.b_qkv[m, :3 * k] = b_qkv[m, cols]
            self.w_o[m, :k, :2 * H] = W["wo"][m][np.ix_(np.arange(k), rows)]
            self.b_o[m, :2 * H] = W["bo"][m, rows]
            self.w_head[m, :2 * H] = W["wh"][m, rows]
        self.b_head = W["bh"]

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

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        M = self.M
        y = self.tcn(x)
        seq = np.concatenate([y[:M], y[M:, :, ::-1]], axis=-1)  # (M, B, L, 2F)
        _, B, L, F2 = seq.shape
        widths = self._widths
        gi_at = np.r_[0, np.cumsum(widths) * (B * L)].astype(np.int64)
        gi = np.empty(int(gi_at[-1]), np.float32)
        for m, w in enumerate(self.w_in):  # each model's own input projections
            np.matmul(seq[m].reshape(B * L, F2), w,
                      out=gi[gi_at[m]:gi_at[m + 1]].reshape(B * L, widths[m]))
        out = np.empty((B, M), np.float32)
        _recurrence_head(L, gi, gi_at, self.b_in, self.w_hh, self.hh_at, self.b_hh, self.sizes,
                         self.keys, self.w_qkv, self.b_qkv, self.w_o, self.b_o, self.w_head,
                         self.b_head, out)
        return out
