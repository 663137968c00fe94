"""Stacked DTCNs evaluated with NumPy: the CPU engine of free-running simulation.

A free-running simulation steps one to a few rows thousands of times. At those sizes a forward
pass is a few dozen small matrix products, and PyTorch's per-operator overhead and its batched
matrix product on small operands cost more than the arithmetic; NumPy's ``matmul`` on the same
operands does not. ``NumpyDTCN`` holds the weights of ``auvid.models.dtcn.stack_weights`` rearranged
once for row-major products:

* each TCN convolution is one batched product of the im2col window, ``(G, B*L, k*C) @ (G, k*C,
  out)`` over the G = 2M TCNs; on a shared input the first layer (and its 1x1 skip) is one product
  per direction for all M models;
* the 2M padded GRUs (Eq. 10-13) take their input projections in one product and run their L
  recurrence steps together;
* attention (Eq. 14) projects queries, keys and values in one product, with 1/sqrt(keys) folded into
  the query weights.

It computes what ``stacked_forward`` computes in eval mode (dropout is the identity), equal up to
float32 rounding; training, large batches and GPUs stay with the PyTorch modules.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit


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
        self.w_hh, self.b_hh = W["w_hh"], W["b_hh"]  # (2M, Hp, 3Hp), (2M, 1, 3Hp)
        s = W["q_scale"]
        self.keys = int(W["wq"].shape[-1])
        self.w_qkv = np.ascontiguousarray(np.concatenate(
            [W["wq"] * s[:, None, None], W["wk"], W["wv"]], axis=-1))  # (M, 2Hp, 3K)
        self.b_qkv = np.concatenate([W["bq"] * s[:, None], W["bk"], W["bv"]], axis=-1)[:, None, None]
        self.w_o, self.b_o = W["wo"], W["bo"][:, None]  # (M, K, 2Hp), (M, 1, 2Hp)
        self.w_head, self.b_head = W["wh"][:, :, None], W["bh"][:, None]  # (M, 2Hp, 1), (M, 1)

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
        pad = (k - 1) * d
        hp = np.zeros((N, B, L + pad, C), np.float32)
        hp[:, :, pad:] = h
        return np.concatenate([hp[:, :, i * d:i * d + L] for i in range(k)], axis=-1) \
            .reshape(N, B * L, k * C)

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
                y = np.matmul(self._window(h, self.k, d), w)
                y += b
                h = self._spread(y, B, L) if first else y.reshape(2 * M, B, L, -1)
                np.maximum(h, 0.0, out=h)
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

    def bigru(self, seq: np.ndarray) -> np.ndarray:
        """The 2M padded GRUs (Eq. 10-13): (M, B, L, 2F) -> (M, B, L, 2Hp) [forward | reverse]."""
        M, (_, B, L, F2), Hp = self.M, seq.shape, self.hp
        gi = np.matmul(seq.reshape(M, B * L, F2), self.w_ih)
        gi += self.b_ih
        gi = gi.reshape(M, B, L, 2, 3 * Hp).transpose(2, 3, 0, 1, 4)  # (L, 2, M, B, 3Hp)
        # step-major, the reverse direction's time flipped: step t reads steps[t]
        steps = np.concatenate([gi[:, 0], gi[::-1, 1]], axis=1)  # (L, 2M, B, 3Hp)
        h = np.zeros((2 * M, B, Hp), np.float32)
        out = np.empty((L, 2 * M, B, Hp), np.float32)
        for t in range(L):
            x_t = steps[t]
            gh = np.matmul(h, self.w_hh)
            gh += self.b_hh
            rz = expit(x_t[..., :2 * Hp] + gh[..., :2 * Hp])  # reset and update gates
            n = np.tanh(x_t[..., 2 * Hp:] + rz[..., :Hp] * gh[..., 2 * Hp:])
            h = n + rz[..., Hp:] * (h - n)  # (1 - z) n + z h
            out[t] = h
        return np.concatenate([out[:, :M], out[::-1, M:]], axis=-1).transpose(1, 2, 0, 3)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        M, K = self.M, self.keys
        y = self.tcn(x)
        seq = np.concatenate([y[:M], y[M:, :, ::-1]], axis=-1)  # (M, B, L, 2F)
        hs = self.bigru(seq)  # (M, B, L, 2Hp)
        _, B, L, D = hs.shape
        qkv = np.matmul(hs.reshape(M, B * L, D), self.w_qkv).reshape(M, B, L, 3 * K)
        qkv += self.b_qkv
        q, keys, values = qkv[:, :, -1, :K], qkv[..., K:2 * K], qkv[..., 2 * K:]
        scores = np.matmul(keys, q[..., None])[..., 0]  # only the last query feeds the head
        scores -= scores.max(axis=-1, keepdims=True)
        att = np.exp(scores)
        att /= att.sum(axis=-1, keepdims=True)
        context = np.matmul(att[:, :, None], values)[:, :, 0]  # (M, B, K)
        z = hs[:, :, -1] + np.matmul(context, self.w_o) + self.b_o
        return (np.matmul(z, self.w_head)[..., 0] + self.b_head).T
