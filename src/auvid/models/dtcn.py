"""The DTCN of Mei et al. (2024), Sec. 3.2-3.5 and Table 2, as plain ``torch.nn`` modules.

BiTCN (causal dilated residual blocks, Bai et al. 2018, run on the window and on its time
reversal) -> BiGRU (hidden = ``neurons``, Eq. 10-13) -> single-head self-attention with key size
``keys`` (Eq. 14, without the 2D relative-position terms R_h, R_w, which have no meaning for a 1D
sequence) -> linear head on the last time step. One such model per DOF (multi-input single-output).

Several DTCNs run or train as one network in ``auvid.models.stack``; ``auvid.models.engine``
runs the stacked weights with NumPy for free-running simulation on the CPU.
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
