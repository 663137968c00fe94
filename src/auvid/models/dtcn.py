"""The DTCN of Mei et al. (2024), Sec. 3.2-3.5 and Table 2, as plain ``torch.nn`` modules.

BiTCN (causal dilated residual blocks, Bai et al. 2018, run on the window and on its time
reversal) -> BiGRU (hidden = ``neurons``, Eq. 10-13) -> single-head self-attention with key size
``keys`` (Eq. 14, without the 2D relative-position terms R_h, R_w, which have no meaning for a 1D
sequence) -> linear head on the last time step. One such model per DOF (multi-input single-output).

``StackedDTCN`` runs several trained DTCNs (one per DOF, possibly of different sizes) as one module:
grouped convolutions, one batched GRU recurrence over zero-padded hidden states and padded batched
attention. It gives the same numbers as running the models one by one, with about a sixth of the
operator calls; ``auvid.models.engine.NumpyDTCN`` runs the same stacked weights with NumPy for the
few-row batches of free-running simulation on the CPU.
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


def _check_stackable(cfgs: list[DTCNConfig]) -> None:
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


class _CPUDropout(torch.autograd.Function):
    """Inverted dropout (as ``nn.functional.dropout``) whose mask comes from NumPy's PCG64
    generator, seeded from torch's RNG (so ``torch.manual_seed`` still fixes it): on the CPU
    about 2.5 times faster than torch's Bernoulli draws, which were a tenth of a training step."""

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
    if not training or p == 0.0:
        return x
    if x.device.type == "cpu" and 0.0 < p < 1.0:
        return _CPUDropout.apply(x, p)
    return nn.functional.dropout(x, p, training)


def _tcn_grouped(W, cfg: DTCNConfig, M: int, xc: torch.Tensor, training: bool) -> torch.Tensor:
    """The 2M TCNs as grouped convolutions: (B, C, L), or per model (B, M, C, L), ->
    (B, 2M*filters, L). A shared input is read once per direction by the first layer (and its 1x1
    skip) instead of as 2M copies."""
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


class RowAdam(torch.optim.Optimizer):
    """Adam (Kingma & Ba 2015, as ``torch.optim.Adam`` with L2 ``weight_decay``) whose learning
    rate and weight decay vary along dim 0 of each parameter: ``params`` are (tensor, lr per slice,
    weight decay per slice). Element by element the update is torch's."""

    def __init__(self, params, betas=(0.9, 0.999), eps=1e-8):
        self._rates = [(lr, wd) for _, lr, wd in params]
        super().__init__([p for p, _, _ in params], {"betas": betas, "eps": eps})

    @torch.no_grad()
    def step(self, closure=None):
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        group = self.param_groups[0]
        b1, b2 = group["betas"]
        for p, (lr, wd) in zip(group["params"], self._rates, strict=True):
            if p.grad is None:
                continue
            shape = (-1,) + (1,) * (p.dim() - 1)
            lr, wd = lr.to(p.device).view(shape), wd.to(p.device).view(shape)
            st = self.state[p]
            if not st:
                st["step"] = 0
                st["exp_avg"] = torch.zeros_like(p)
                st["exp_avg_sq"] = torch.zeros_like(p)
            st["step"] += 1
            grad = p.grad + wd * p
            st["exp_avg"].lerp_(grad, 1 - b1)
            st["exp_avg_sq"].mul_(b2).addcmul_(grad, grad, value=1 - b2)
            bc1, bc2 = 1 - b1 ** st["step"], 1 - b2 ** st["step"]
            denom = (st["exp_avg_sq"].sqrt() / bc2 ** 0.5).add_(group["eps"])
            p.sub_(exp_avg_step(st["exp_avg"], denom, lr / bc1))
        return loss


def exp_avg_step(exp_avg: torch.Tensor, denom: torch.Tensor, step_size: torch.Tensor) -> torch.Tensor:
    return exp_avg / denom * step_size


class StackedDTCN(nn.Module):
    """Several trained DTCNs (same inputs, window and Table 2 settings) frozen as one module for
    inference. (B, W, F) -> (B, M): column m is model m's output. Exact up to float rounding.
    (Free-running simulation of a few rows on the CPU: ``auvid.models.engine.NumpyDTCN``.)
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
