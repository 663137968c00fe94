"""Several DTCNs as one network: the stacked weights, their forward, and the stacked modules.

``stack_weights`` lays the parameters of M trained or fresh DTCNs (one per DOF, or the candidates
of a tuning round; same inputs, window and Table 2 settings, possibly different ``neurons`` and
``keys``) out as grouped convolutions, one batched GRU recurrence over zero-padded hidden states
and padded batched attention; ``stacked_forward`` runs them, giving the same numbers as running the
models one by one with about one model's operator calls. ``DTCNBatch`` trains the M models as one
network (with ``auvid.models.optim.RowAdam``), ``StackedDTCN`` runs them frozen for inference, and
``auvid.models.engine.NumpyDTCN`` runs the same stacked weights with NumPy for the few-row batches
of free-running simulation on the CPU.
"""

from __future__ import annotations

import torch
from torch import nn

from auvid.models.dropout import dropout
from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.optim import RowAdam


def _check_stackable(cfgs: list[DTCNConfig]) -> None:
    """Raise ``ValueError`` unless the models share inputs, window and the Table 2 settings."""
    base = cfgs[0]
    for c in cfgs[1:]:
        if (c.n_inputs, c.window, c.kernel_size, c.filters, c.conv_layers, c.blocks, c.dropout) != (
                base.n_inputs, base.window, base.kernel_size, base.filters, base.conv_layers,
                base.blocks, base.dropout):
            raise ValueError("stacked DTCNs differ in inputs, window or Table 2 settings")


def _pad_to(t: torch.Tensor, size: int, dim: int) -> torch.Tensor:
    """Zero-pad ``t`` along ``dim`` (a negative index) to ``size``."""
    extra = size - t.shape[dim]
    if extra == 0:
        return t
    pads = [0, 0] * (-dim)
    pads[-1] = extra
    return nn.functional.pad(t, pads)


def stack_weights(models: list[DTCN]) -> dict[str, torch.Tensor]:
    """The parameters of ``models`` in the stacked layout of ``stacked_forward``.

    Built with differentiable operations, so gradients of a stacked loss flow back into each
    model's own parameters. TCN convolutions: groups 0..M-1 are the forward TCNs, M..2M-1 the
    backward ones. The 2M GRUs (M models x 2 directions) are zero-padded to the largest hidden size
    ``hmax``: a padded unit has zero weights and biases, so from h = 0 it stays 0 (n = tanh(0) = 0,
    h' = z h) and feeds nothing downstream, exactly. Gates r, z, n as in ``torch.nn.GRU``.
    Attention and head act on each model's [forward h | reverse h], both padded to hmax; padded
    keys are zero, so each model's scores are its own (``q_scale`` holds 1/sqrt(keys) per model).
    """
    cfgs = [m.cfg for m in models]
    _check_stackable(cfgs)
    base = cfgs[0]
    M, F = len(models), base.filters
    hmax, kmax = max(c.neurons for c in cfgs), max(c.keys for c in cfgs)
    W: dict[str, torch.Tensor] = {}
    tcns = [m.bitcn.forward_tcn for m in models] + [m.bitcn.backward_tcn for m in models]
    for b in range(base.blocks):
        for j in range(base.conv_layers):
            convs = [t.blocks[b].net[3 * j] for t in tcns]
            W[f"tcn{b}.{j}.w"] = torch.cat([c.weight for c in convs])
            W[f"tcn{b}.{j}.b"] = torch.cat([c.bias for c in convs])
        skips = [t.blocks[b].skip for t in tcns]
        if isinstance(skips[0], nn.Conv1d):
            W[f"skip{b}.w"] = torch.cat([s.weight for s in skips])
            W[f"skip{b}.b"] = torch.cat([s.bias for s in skips])
    w_ih, b_ih, w_hh, b_hh = [], [], [], []
    for model in models:
        g, h = model.bigru, model.cfg.neurons
        wi, bi, wh, bh = [], [], [], []
        for sfx in ("", "_reverse"):
            wi.append(_pad_to(getattr(g, f"weight_ih_l0{sfx}").reshape(3, h, 2 * F)
                              .permute(2, 0, 1), hmax, -1))  # (2F, 3, hmax)
            bi.append(_pad_to(getattr(g, f"bias_ih_l0{sfx}").reshape(3, h), hmax, -1))
            whh = getattr(g, f"weight_hh_l0{sfx}").reshape(3, h, h).permute(2, 0, 1)
            wh.append(_pad_to(_pad_to(whh, hmax, -1), hmax, -3))  # (hmax, 3, hmax)
            bh.append(_pad_to(getattr(g, f"bias_hh_l0{sfx}").reshape(3, h), hmax, -1))
        w_ih.append(torch.stack(wi, dim=1))  # (2F, 2, 3, hmax)
        b_ih.append(torch.stack(bi))  # (2, 3, hmax)
        w_hh.append(torch.stack(wh))  # (2, hmax, 3, hmax)
        b_hh.append(torch.stack(bh))  # (2, 3, hmax)
    W["w_ih"] = torch.stack(w_ih).reshape(M, 2 * F, 6 * hmax)
    W["b_ih"] = torch.stack(b_ih).reshape(M, 1, 6 * hmax)
    W["w_hh"] = torch.stack(w_hh, dim=1).reshape(2 * M, hmax, 3 * hmax)  # direction-major
    W["b_hh"] = torch.stack(b_hh, dim=1).reshape(2 * M, 1, 3 * hmax)

    def rows(t: torch.Tensor, h: int, dim: int) -> torch.Tensor:
        """[forward h | reverse h] along ``dim``, each half padded to hmax."""
        fw, rv = t.split(h, dim=dim)
        return torch.cat([_pad_to(fw, hmax, dim), _pad_to(rv, hmax, dim)], dim=dim)

    att = {k: [] for k in ("wq", "bq", "wk", "bk", "wv", "bv", "wo", "bo", "wh", "bh")}
    for model in models:
        a, h = model.attention, model.cfg.neurons
        att["wq"].append(_pad_to(rows(a.query.weight.T, h, -2), kmax, -1))
        att["bq"].append(_pad_to(a.query.bias, kmax, -1))
        att["wk"].append(_pad_to(rows(a.key.weight.T, h, -2), kmax, -1))
        att["bk"].append(_pad_to(a.key.bias, kmax, -1))
        att["wv"].append(_pad_to(rows(a.value.weight.T, h, -2), kmax, -1))
        att["bv"].append(_pad_to(a.value.bias, kmax, -1))
        att["wo"].append(_pad_to(rows(a.out.weight.T, h, -1), kmax, -2))
        att["bo"].append(rows(a.out.bias, h, -1))
        att["wh"].append(rows(model.head.weight[0], h, -1))
        att["bh"].append(model.head.bias[0])
    W.update({k: torch.stack(v) for k, v in att.items()})
    W["q_scale"] = torch.tensor([1.0 / c.keys ** 0.5 for c in cfgs])
    return W


def stacked_forward(W: dict[str, torch.Tensor], cfg: DTCNConfig, M: int, x: torch.Tensor,
                    training: bool = False) -> torch.Tensor:
    """M stacked DTCNs on one window batch; ``W`` from ``stack_weights``.

    ``x`` is (B, W, F), one input for every model, or (B, M, W, F), model m reading ``x[:, m]``
    (a rollout feeds each model its own predictions). Returns (B, M).
    """
    B, L = x.shape[0], x.shape[-2]
    F = cfg.filters
    xc = x.transpose(-1, -2)
    y = _tcn_grouped(W, cfg, M, xc, training)
    fwd = y[:, :M * F].reshape(B, M, F, L)
    bwd = y[:, M * F:].reshape(B, M, F, L).flip(-1)
    seq = torch.cat([fwd, bwd], dim=2)  # (B, M, 2F, L)
    hp = _bigru(W, M, seq.permute(1, 0, 3, 2).reshape(M, B * L, 2 * F), B, L)
    last = hp[:, :, -1]  # only the last query matters for the head
    q = (torch.einsum("bmd,mdk->bmk", last, W["wq"]) + W["bq"]) * W["q_scale"][:, None]
    kk = torch.einsum("bmld,mdk->bmlk", hp, W["wk"]) + W["bk"][:, None]
    v = torch.einsum("bmld,mdk->bmlk", hp, W["wv"]) + W["bv"][:, None]
    att = torch.softmax(torch.einsum("bmk,bmlk->bml", q, kk), dim=-1)
    z = last + torch.einsum("bmk,mkd->bmd", torch.einsum("bml,bmlk->bmk", att, v), W["wo"]) \
        + W["bo"]
    return torch.einsum("bmd,md->bm", z, W["wh"]) + W["bh"]


def _tcn_grouped(W, cfg: DTCNConfig, M: int, xc: torch.Tensor, training: bool) -> torch.Tensor:
    """The 2M TCNs as grouped convolutions: (B, C, L), or per model (B, M, C, L), -> (B, 2M*filters, L).

    A shared input is read once per direction by the first layer (and its 1x1 skip) instead of as
    2M copies.
    """
    conv, k, p, G = nn.functional.conv1d, cfg.kernel_size, cfg.dropout, 2 * M
    shared = xc.dim() == 3
    if shared:
        xs = (xc, xc.flip(-1))
        h_prev = None
    else:
        B, _, C, L = xc.shape
        h_prev = torch.cat([xc, xc.flip(-1)], dim=1).reshape(B, G * C, L)

    def layer(h, w, bias, pad, d):
        if h is None:  # the shared input: one ordinary convolution per direction
            return torch.cat([conv(nn.functional.pad(xi, (pad, 0)), wi, bi, dilation=d)
                              for xi, wi, bi in zip(xs, w.chunk(2), bias.chunk(2), strict=True)],
                             dim=1)
        return conv(nn.functional.pad(h, (pad, 0)), w, bias, dilation=d, groups=G)

    for b in range(cfg.blocks):
        d = 2 ** b
        h = h_prev
        for j in range(cfg.conv_layers):
            h = layer(h, W[f"tcn{b}.{j}.w"], W[f"tcn{b}.{j}.b"], (k - 1) * d, d)
            h = dropout(torch.relu(h), p, training)
        if f"skip{b}.w" in W:
            res = layer(h_prev, W[f"skip{b}.w"], W[f"skip{b}.b"], 0, 1)
        elif h_prev is None:
            res = torch.cat([xc] * M + [xc.flip(-1)] * M, dim=1)
        else:
            res = h_prev
        h_prev = torch.relu(h + res)
    return h_prev


def _bigru(W, M: int, seq: torch.Tensor, B: int, L: int) -> torch.Tensor:
    """The 2M padded GRUs (Eq. 10-13) on (M, B*L, 2F) -> (B, M, L, 2*hmax) [forward | reverse]."""
    Hp = W["w_hh"].shape[1]
    # input projections of every step and both directions at once: (M, B, L, 2, 3Hp)
    gi = torch.baddbmm(W["b_ih"], seq, W["w_ih"]).view(M, B, L, 2, 3 * Hp)
    # step-major, the reverse direction's time already flipped: step s reads gi[s]
    gi = gi.permute(2, 3, 0, 1, 4)  # (L, 2, M, B, 3Hp)
    gi = torch.cat([gi[:, :1], gi[:, 1:].flip(0)], dim=1).reshape(L, 2 * M, B, 3 * Hp)
    h = seq.new_zeros(2 * M, B, Hp)
    steps = []
    for x_t in gi.unbind(0):  # (unbind: one gradient buffer for all steps, not one per step)
        gh = torch.baddbmm(W["b_hh"], h, W["w_hh"])
        r, z = torch.sigmoid(x_t[..., :2 * Hp] + gh[..., :2 * Hp]).chunk(2, dim=-1)
        n = torch.tanh(x_t[..., 2 * Hp:] + r * gh[..., 2 * Hp:])
        h = n + z * (h - n)  # (1 - z) n + z h
        steps.append(h)
    out = torch.stack(steps).view(L, 2, M, B, Hp)
    out = torch.stack([out[:, 0], out[:, 1].flip(0)], dim=1)  # back to time order
    return out.permute(3, 2, 0, 1, 4).reshape(B, M, L, 2 * Hp)


def member_rows(name: str, M: int, filters: int) -> torch.Tensor:
    """Model index of each slice along dim 0 of the stacked weight ``name``."""
    if name.startswith(("tcn", "skip")):  # (2M*filters, ...): forward TCNs, then backward ones
        return (torch.arange(2 * M * filters) // filters) % M
    if name in ("w_hh", "b_hh"):  # (2M, ...): direction-major
        return torch.arange(2 * M) % M
    return torch.arange(M)


def unstack_weights(W: dict[str, torch.Tensor], cfgs: list[DTCNConfig]) -> list[DTCN]:
    """The inverse of ``stack_weights``: the member DTCNs with their weights (copies)."""
    M, F = len(cfgs), cfgs[0].filters
    hmax = W["w_hh"].shape[1]
    models = []
    with torch.no_grad():
        for m, c in enumerate(cfgs):
            model = DTCN(c)
            h, k = c.neurons, c.keys
            for side, tcn in ((m, model.bitcn.forward_tcn), (M + m, model.bitcn.backward_tcn)):
                rows = slice(side * F, (side + 1) * F)
                for b, block in enumerate(tcn.blocks):
                    for j in range(c.conv_layers):
                        block.net[3 * j].weight.copy_(W[f"tcn{b}.{j}.w"][rows])
                        block.net[3 * j].bias.copy_(W[f"tcn{b}.{j}.b"][rows])
                    if isinstance(block.skip, nn.Conv1d):
                        block.skip.weight.copy_(W[f"skip{b}.w"][rows])
                        block.skip.bias.copy_(W[f"skip{b}.b"][rows])
            w_ih = W["w_ih"][m].reshape(2 * F, 2, 3, hmax)
            b_ih = W["b_ih"][m].reshape(2, 3, hmax)
            for d, sfx in enumerate(("", "_reverse")):
                g = model.bigru
                getattr(g, f"weight_ih_l0{sfx}").copy_(
                    w_ih[:, d, :, :h].permute(1, 2, 0).reshape(3 * h, 2 * F))
                getattr(g, f"bias_ih_l0{sfx}").copy_(b_ih[d, :, :h].reshape(3 * h))
                whh = W["w_hh"][d * M + m].reshape(hmax, 3, hmax)[:h, :, :h]
                getattr(g, f"weight_hh_l0{sfx}").copy_(whh.permute(1, 2, 0).reshape(3 * h, h))
                getattr(g, f"bias_hh_l0{sfx}").copy_(
                    W["b_hh"][d * M + m].reshape(3, hmax)[:, :h].reshape(3 * h))
            rows = torch.cat([torch.arange(h), hmax + torch.arange(h)])
            a = model.attention
            a.query.weight.copy_(W["wq"][m][rows, :k].T)
            a.query.bias.copy_(W["bq"][m][:k])
            a.key.weight.copy_(W["wk"][m][rows, :k].T)
            a.key.bias.copy_(W["bk"][m][:k])
            a.value.weight.copy_(W["wv"][m][rows, :k].T)
            a.value.bias.copy_(W["bv"][m][:k])
            a.out.weight.copy_(W["wo"][m][:k, rows].T)
            a.out.bias.copy_(W["bo"][m][rows])
            model.head.weight[0].copy_(W["wh"][m][rows])
            model.head.bias.copy_(W["bh"][m:m + 1])
            models.append(model.eval())
    return models


class DTCNBatch(nn.Module):
    """Several DTCNs (one per DOF, or the candidates of a tuning round) trained as one network.

    The parameters are the members' weights in the stacked layout of ``stack_weights`` (grouped
    convolutions, one zero-padded GRU recurrence, batched attention), so M models cost about one
    model's operator calls. The loss of model m depends only on its own slices, so the gradient of
    a sum of per-model losses is exactly each model's own gradient, and ``RowAdam`` (Adam with each
    slice's own learning rate and L2 regularisation) trains each model as if it were alone. Padded
    GRU and attention entries start at zero and get zero gradients, so they stay zero. Dropout
    masks are drawn for the stacked activations. (B, W, F) -> (B, M).
    """

    def __init__(self, models: list[DTCN]):
        super().__init__()
        self.cfgs = [m.cfg for m in models]
        _check_stackable(self.cfgs)
        self.cfg, self.M = self.cfgs[0], len(models)
        with torch.no_grad():
            W = stack_weights(models)
        self.register_buffer("q_scale", W.pop("q_scale"))
        self.names = list(W)
        self.weights = nn.ParameterDict({n.replace(".", "_"): nn.Parameter(t.detach().clone())
                                         for n, t in W.items()})
        self._rows = {n: member_rows(n, self.M, self.cfg.filters) for n in self.names}

    def stacked(self) -> dict[str, torch.Tensor]:
        return {n: self.weights[n.replace(".", "_")] for n in self.names} | {"q_scale": self.q_scale}

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return stacked_forward(self.stacked(), self.cfg, self.M, x, self.training)

    def __len__(self) -> int:
        return self.M

    def optimizer(self, lrs, weight_decays) -> RowAdam:
        """Adam (Table 2) with each member's learning rate and L2 regularisation."""
        lrs = torch.as_tensor(list(lrs), dtype=torch.float32)
        wds = torch.as_tensor(list(weight_decays), dtype=torch.float32)
        return RowAdam([(self.weights[n.replace(".", "_")], lrs[self._rows[n]], wds[self._rows[n]])
                        for n in self.names])

    def member_state(self, m: int) -> dict[str, torch.Tensor]:
        """A copy of member ``m``'s slices of every stacked weight."""
        return {n: self.weights[n.replace(".", "_")].detach()[self._rows[n] == m].clone()
                for n in self.names}

    def load_member_state(self, m: int, state: dict[str, torch.Tensor]) -> None:
        with torch.no_grad():
            for n in self.names:
                self.weights[n.replace(".", "_")][self._rows[n] == m] = state[n]

    def export(self) -> list[DTCN]:
        """The members as plain DTCNs (CPU, eval mode)."""
        return unstack_weights({n: t.detach().cpu() for n, t in self.stacked().items()}, self.cfgs)


class StackedDTCN(nn.Module):
    """Several trained DTCNs frozen as one module for inference.

    The members share inputs, window and Table 2 settings. (B, W, F) -> (B, M): column m is model
    m's output, exact up to float rounding. (Free-running simulation of a few rows on the CPU:
    ``auvid.models.engine.NumpyDTCN``.)
    """

    def __init__(self, models: list[DTCN]):
        super().__init__()
        self.M, self.cfg = len(models), models[0].cfg
        with torch.no_grad():
            W = {k: v.detach().clone() for k, v in stack_weights(models).items()}
        self._names = list(W)
        for name, t in W.items():
            self.register_buffer(name.replace(".", "_"), t)
        self.hmax = int(W["w_hh"].shape[1])

    def weights(self) -> dict[str, torch.Tensor]:
        return {n: getattr(self, n.replace(".", "_")) for n in self._names}

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return stacked_forward(self.weights(), self.cfg, self.M, x, self.training)
