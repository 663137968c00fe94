"""The DTCN of Mei et al. (2024), Sec. 3.2-3.5 and Table 2, as plain ``torch.nn`` modules.

BiTCN (causal dilated residual blocks, Bai et al. 2018, run on the window and on its time
reversal) -> BiGRU (hidden = ``neurons``, Eq. 10-13) -> single-head self-attention with key size
``keys`` (Eq. 14, without the 2D relative-position terms R_h, R_w, which have no meaning for a 1D
sequence) -> linear head on the last time step. One such model per DOF (multi-input single-output).

``StackedDTCN`` runs several trained DTCNs (one per DOF, possibly of different sizes) as one module:
grouped convolutions, one batched GRU recurrence over zero-padded hidden states and padded batched
attention. It gives the
same numbers as running the models one by one, with about a sixth of the operator calls, which is
what makes an ensemble step fast enough for free-running simulation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn


@dataclass
class DTCNConfig:
    """Table 2 settings plus the four tuned hyperparameters' architectural two."""

    n_inputs: int
    window: int
    kernel_size: int = 5
    filters: int = 64
    conv_layers: int = 2
    blocks: int = 2  # dilation of block n is 2^(n-1): 1, 2
    dropout: float = 0.1
    neurons: int = 32  # GRU hidden size (Parameter 3)
    keys: int = 16  # self-attention key size (Parameter 4)

    def to_dict(self) -> dict:
        return asdict(self)


class CausalConv1d(nn.Conv1d):
    """Conv1d that sees only the present and the past: left zero padding (k-1)*d."""

    def __init__(self, c_in: int, c_out: int, kernel_size: int, dilation: int, groups: int = 1):
        super().__init__(c_in, c_out, kernel_size, dilation=dilation, groups=groups)
        self.left_pad = (kernel_size - 1) * dilation

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(nn.functional.pad(x, (self.left_pad, 0)))


class ResidualBlock(nn.Module):
    """TCN residual block: ``conv_layers`` x (causal dilated conv, ReLU, dropout) + skip link."""

    def __init__(self, c_in: int, c_out: int, kernel_size: int, dilation: int, conv_layers: int,
                 dropout: float, groups: int = 1):
        super().__init__()
        layers = []
        for i in range(conv_layers):
            layers += [CausalConv1d(c_in if i == 0 else c_out, c_out, kernel_size, dilation, groups),
                       nn.ReLU(), nn.Dropout(dropout)]
        self.net = nn.Sequential(*layers)
        # 1x1 conv on the skip path when the channel count changes
        self.skip = nn.Conv1d(c_in, c_out, 1, groups=groups) if c_in != c_out else nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.net(x) + self.skip(x))


class TCN(nn.Module):
    """Stack of residual blocks with dilations 1, 2, 4, ... (Table 2: 2^(n-1))."""

    def __init__(self, c_in: int, cfg: DTCNConfig, groups: int = 1):
        super().__init__()
        g = groups
        self.blocks = nn.Sequential(*[
            ResidualBlock((c_in if n == 0 else cfg.filters) * g, cfg.filters * g, cfg.kernel_size,
                          2 ** n, cfg.conv_layers, cfg.dropout, groups=g)
            for n in range(cfg.blocks)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, C, L) -> (B, filters, L)
        return self.blocks(x)


class BiTCN(nn.Module):
    """A TCN on the sequence and another on its time reversal, re-aligned and concatenated."""

    def __init__(self, cfg: DTCNConfig):
        super().__init__()
        self.forward_tcn = TCN(cfg.n_inputs, cfg)
        self.backward_tcn = TCN(cfg.n_inputs, cfg)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, L, F) -> (B, L, 2*filters)
        xc = x.transpose(1, 2)
        fwd = self.forward_tcn(xc)
        bwd = self.backward_tcn(xc.flip(-1)).flip(-1)
        return torch.cat([fwd, bwd], dim=1).transpose(1, 2)


class SelfAttention(nn.Module):
    """Single-head scaled dot-product self-attention (Eq. 14) with a residual link."""

    def __init__(self, d_model: int, keys: int):
        super().__init__()
        self.keys = keys
        self.query = nn.Linear(d_model, keys)
        self.key = nn.Linear(d_model, keys)
        self.value = nn.Linear(d_model, keys)
        self.out = nn.Linear(keys, d_model)

    def forward(self, h: torch.Tensor) -> torch.Tensor:  # (B, L, d) -> (B, L, d)
        scores = self.query(h) @ self.key(h).transpose(1, 2) / self.keys ** 0.5
        return h + self.out(torch.softmax(scores, dim=-1) @ self.value(h))


class DTCN(nn.Module):
    """One DOF's model: (B, W, F) scaled window -> (B,) scaled target."""

    def __init__(self, cfg: DTCNConfig):
        super().__init__()
        self.cfg = cfg
        self.bitcn = BiTCN(cfg)
        self.bigru = nn.GRU(2 * cfg.filters, cfg.neurons, batch_first=True, bidirectional=True)
        self.attention = SelfAttention(2 * cfg.neurons, cfg.keys)
        self.head = nn.Linear(2 * cfg.neurons, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, _ = self.bigru(self.bitcn(x))
        z = self.attention(h)
        return self.head(z[:, -1]).squeeze(-1)


class StackedDTCN(nn.Module):
    """Several trained DTCNs (same inputs, window and Table 2 settings) as one module.

    (B, W, F) -> (B, M): column m is model m's output. Exact up to float rounding.
    """

    # In inference on small batches (free-running simulation) the grouped convolutions run as
    # batched matrix products: 30-40 % faster there, slower than conv1d on large batches.
    batched_convs_max_batch: int = 8

    def __init__(self, models: list[DTCN]):
        super().__init__()
        cfgs = [m.cfg for m in models]
        base = cfgs[0]
        for c in cfgs[1:]:
            if (c.n_inputs, c.window, c.kernel_size, c.filters, c.conv_layers, c.blocks) != (
                    base.n_inputs, base.window, base.kernel_size, base.filters, base.conv_layers,
                    base.blocks):
                raise ValueError("StackedDTCN: models differ in inputs/window/Table 2 settings")
        M, F, nf = len(models), base.filters, base.n_inputs
        self.M, self.filters = M, F
        # groups 0..M-1: forward TCNs, M..2M-1: backward TCNs
        self.tcn = TCN(nf, base, groups=2 * M)
        tcns = [m.bitcn.forward_tcn for m in models] + [m.bitcn.backward_tcn for m in models]
        with torch.no_grad():
            for name, p in self.tcn.named_parameters():
                p.copy_(torch.cat([dict(t.named_parameters())[name] for t in tcns], dim=0))
        hs = [c.neurons for c in cfgs]
        hmax, kmax = max(hs), max(c.keys for c in cfgs)
        self.hmax = hmax
        # The 2M GRUs (M models x 2 directions) as one batched recurrence over hidden states
        # zero-padded to hmax: a padded unit has zero weights and biases, so starting at h = 0 it
        # stays 0 (n = tanh(0) = 0, h' = z h) and feeds nothing downstream - exact, not approximate.
        # Direction 0 = forward, 1 = reverse; gates r, z, n as in torch.nn.GRU.
        w_ih = torch.zeros(M, 2 * F, 2, 3, hmax)
        b_ih = torch.zeros(M, 1, 2, 3, hmax)
        w_hh = torch.zeros(2, M, hmax, 3, hmax)
        b_hh = torch.zeros(2, M, 1, 3, hmax)
        with torch.no_grad():
            for m, (model, h) in enumerate(zip(models, hs, strict=True)):
                for di, sfx in enumerate(("", "_reverse")):
                    wi = getattr(model.bigru, f"weight_ih_l0{sfx}").reshape(3, h, 2 * F)
                    wh_ = getattr(model.bigru, f"weight_hh_l0{sfx}").reshape(3, h, h)
                    w_ih[m, :, di, :, :h] = wi.permute(2, 0, 1)
                    b_ih[m, 0, di, :, :h] = getattr(model.bigru, f"bias_ih_l0{sfx}").reshape(3, h)
                    w_hh[di, m, :h, :, :h] = wh_.permute(2, 0, 1)
                    b_hh[di, m, 0, :, :h] = getattr(model.bigru, f"bias_hh_l0{sfx}").reshape(3, h)
        self.register_buffer("w_ih", w_ih.reshape(M, 2 * F, 6 * hmax))
        self.register_buffer("b_ih", b_ih.reshape(M, 1, 6 * hmax))
        self.register_buffer("w_hh", w_hh.reshape(2 * M, hmax, 3 * hmax))
        self.register_buffer("b_hh", b_hh.reshape(2 * M, 1, 3 * hmax))
        # attention and head on each model's [forward h | reverse h], both padded to hmax
        d = 2 * hmax
        wq, bq, wk, bk, wv, bv = (torch.zeros(M, d, kmax), torch.zeros(M, kmax),
                                  torch.zeros(M, d, kmax), torch.zeros(M, kmax),
                                  torch.zeros(M, d, kmax), torch.zeros(M, kmax))
        wo, bo = torch.zeros(M, kmax, d), torch.zeros(M, d)
        wh, bh = torch.zeros(M, d), torch.zeros(M)
        with torch.no_grad():
            for m, model in enumerate(models):
                att, k, h = model.attention, model.cfg.keys, model.cfg.neurons
                rows = torch.cat([torch.arange(h), hmax + torch.arange(h)])
                scale = 1.0 / k ** 0.5  # folded into the query so padded keys change nothing
                wq[m, rows, :k], bq[m, :k] = att.query.weight.T * scale, att.query.bias * scale
                wk[m, rows, :k], bk[m, :k] = att.key.weight.T, att.key.bias
                wv[m, rows, :k], bv[m, :k] = att.value.weight.T, att.value.bias
                wo[m, :k, rows], bo[m, rows] = att.out.weight.T, att.out.bias
                wh[m, rows], bh[m] = model.head.weight[0], model.head.bias[0]
        for name, t in dict(wq=wq, bq=bq, wk=wk, bk=bk, wv=wv, bv=bv, wo=wo, bo=bo, wh=wh,
                            bh=bh).items():
            self.register_buffer(name, t)
        self._conv_plan = self._batched_conv_plan(2 * M)

    def _batched_conv_plan(self, groups: int) -> list:
        """The grouped TCN convolutions as batched matrix products (faster than a grouped conv1d
        on CPU for short windows): per block, [(weight (G, out, in*k), bias (G, out, 1), k,
        dilation) per conv layer] and the 1x1 skip weights (or None)."""
        plan = []
        with torch.no_grad():
            for block in self.tcn.blocks:
                layers = []
                for conv in block.net:
                    if isinstance(conv, CausalConv1d):
                        w = conv.weight.detach()  # (G*out, in, k)
                        layers.append((w.reshape(groups, w.shape[0] // groups, -1).clone(),
                                       conv.bias.detach().reshape(groups, -1, 1).clone(),
                                       conv.kernel_size[0], conv.dilation[0]))
                skip = None
                if isinstance(block.skip, nn.Conv1d):
                    w = block.skip.weight.detach()
                    skip = (w.reshape(groups, w.shape[0] // groups, -1).clone(),
                            block.skip.bias.detach().reshape(groups, -1, 1).clone())
                plan.append((layers, skip))
        return plan

    def _tcn_batched(self, x: torch.Tensor) -> torch.Tensor:
        """``self.tcn`` in eval mode (dropout is the identity) on (G, C, B, L) -> (G, F, B, L):
        one batched matrix product (G batches) per convolution."""
        G, _, B, L = x.shape
        for layers, skip in self._conv_plan:
            h = x
            for w, b, k, d in layers:
                cols = nn.functional.pad(h, ((k - 1) * d, 0)).unfold(-1, (k - 1) * d + 1, 1)
                # (G, C, B, L, k) -> (G, C*k, B*L), C-major like the conv weight
                cols = cols[..., ::d].permute(0, 1, 4, 2, 3).reshape(G, -1, B * L)
                h = torch.relu(torch.baddbmm(b, w, cols)).view(G, -1, B, L)
            res = x if skip is None else \
                torch.baddbmm(skip[1], skip[0], x.reshape(G, -1, B * L)).view(G, -1, B, L)
            x = torch.relu(h + res)
        return x

    def _bigru(self, seq: torch.Tensor, B: int, L: int) -> torch.Tensor:
        """The 2M padded GRUs (Eq. 10-13) on (M, B*L, 2F) -> (B, M, L, 2*hmax) [forward | reverse]."""
        M, Hp = self.M, self.hmax
        # input projections of every step and both directions at once: (2, M, B, L, 3Hp)
        gi = torch.baddbmm(self.b_ih, seq, self.w_ih).view(M, B, L, 2, 3 * Hp)
        # step-major, the reverse direction's time already flipped: step s reads gi[s]
        gi = gi.permute(2, 3, 0, 1, 4)  # (L, 2, M, B, 3Hp)
        gi = torch.cat([gi[:, :1], gi[:, 1:].flip(0)], dim=1).reshape(L, 2 * M, B, 3 * Hp)
        h = seq.new_zeros(2 * M, B, Hp)
        steps = []
        for s in range(L):
            x_t = gi[s]
            gh = torch.baddbmm(self.b_hh, h, self.w_hh)
            r, z = torch.sigmoid(x_t[..., :2 * Hp] + gh[..., :2 * Hp]).chunk(2, dim=-1)
            n = torch.tanh(x_t[..., 2 * Hp:] + r * gh[..., 2 * Hp:])
            h = n + z * (h - n)  # (1 - z) n + z h
            steps.append(h)
        out = torch.stack(steps).view(L, 2, M, B, Hp)
        out = torch.stack([out[:, 0], out[:, 1].flip(0)], dim=1)  # back to time order
        return out.permute(3, 2, 0, 1, 4).reshape(B, M, L, 2 * Hp)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, L, _ = x.shape
        M, F = self.M, self.filters
        xc = x.transpose(1, 2)
        if self.training or torch.is_grad_enabled() or B > self.batched_convs_max_batch:
            y = self.tcn(torch.cat([xc] * M + [xc.flip(-1)] * M, dim=1))  # (B, 2M*F, L)
        else:  # small-batch inference: the same convolutions as batched matrix products
            xg = torch.stack([xc, xc.flip(-1)]).permute(0, 2, 1, 3)  # (2, C, B, L)
            xg = xg[:, None].expand(2, M, *xg.shape[1:]).reshape(2 * M, -1, B, L)
            y = self._tcn_batched(xg).permute(2, 0, 1, 3).reshape(B, 2 * M * F, L)
        fwd = y[:, :M * F].reshape(B, M, F, L)
        bwd = y[:, M * F:].reshape(B, M, F, L).flip(-1)
        seq = torch.cat([fwd, bwd], dim=2)  # (B, M, 2F, L)
        hp = self._bigru(seq.permute(1, 0, 3, 2).reshape(M, B * L, 2 * F), B, L)
        last = hp[:, :, -1]  # only the last query matters for the head
        q = torch.einsum("bmd,mdk->bmk", last, self.wq) + self.bq
        k = torch.einsum("bmld,mdk->bmlk", hp, self.wk) + self.bk[:, None]
        v = torch.einsum("bmld,mdk->bmlk", hp, self.wv) + self.bv[:, None]
        att = torch.softmax(torch.einsum("bmk,bmlk->bml", q, k), dim=-1)
        z = last + torch.einsum("bmk,mkd->bmd", torch.einsum("bml,bmlk->bmk", att, v), self.wo) \
            + self.bo
        return torch.einsum("bmd,md->bm", z, self.wh) + self.bh
