"""Multi-step prediction on scaled windows: the models fed back their own predictions.

One step of the identified model (Eq. 15) maps the window of inputs over k-W+1..k to the DOFs at
k+1. A rollout repeats it over H steps from a window of data (multiple shooting, as in the SUBNET
method of Beintema, Toth and Schoukens 2021: many short simulations from data-initialised
states). Each model belongs to a *group* that shares one simulated window:

* ``dof`` plan - every model is its own group and simulates only its own DOF; its other inputs
  come from the data (teacher forcing).
* ``ensemble`` plan - the models of one ensemble (one per modelled DOF) form a group that simulates
  all modelled DOFs together, and the attitude angles phi, theta among the inputs are integrated
  from the simulated rates (trapezoidal rule, as ``auvid.models.ensemble.EnsemblePlant`` does).
  That is the identified simulator itself; only the rudders come from the data.

Everything works in the scaled input units of ``auvid.models.features.Scaler`` and is
differentiable, so the same code gives the training loss and the tuning objective.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from auvid.models.features import Scaler

ANGLES = ("phi", "theta")
RATES = ("p", "q", "r")


@dataclass
class RolloutPlan:
    """Which window columns each group simulates and how model outputs advance them."""

    groups: torch.Tensor  # (M,) group of each model
    columns: torch.Tensor  # (M,) input column of each model's DOF
    gain: torch.Tensor  # (M,) scaled target -> scaled input
    offset: torch.Tensor  # (M,)
    increment: bool
    simulated: torch.Tensor  # (G, F) bool: columns a group replaces by its own values
    n_groups: int
    # ensemble plans: attitude integration (None for dof plans)
    angle_columns: tuple[int | None, int | None] = (None, None)  # phi, theta input columns
    rate_columns: tuple[int | None, int | None, int | None] = (None, None, None)  # p, q, r
    x_mean: torch.Tensor | None = None  # (F,)
    x_std: torch.Tensor | None = None
    dt: float = 0.0
    # grey box (``auvid.models.hybrid``): the physics backbone's part of each model's output, from
    # the window's last row, (B, M, F) -> (B, M) in scaled target units; the networks add theirs
    backbone: object | None = None

    @classmethod
    def build(cls, kind: str, model_dofs: list[str], inputs: list[str], dofs: list[str],
              scaler: Scaler, target: str, dt: float, groups: list[int] | None = None,
              backbone=None) -> RolloutPlan:
        """``kind`` dof or ensemble; ``model_dofs[m]`` the DOF of model m; ``dofs`` every modelled
        DOF (the target scaling's order); ``groups[m]`` the ensemble of model m (ensemble plans,
        default: all one ensemble); ``backbone``: see the field."""
        M, F = len(model_dofs), len(inputs)
        cols = [inputs.index(d) for d in model_dofs]
        x_std, x_mean = np.asarray(scaler.x_std, float), np.asarray(scaler.x_mean, float)
        y_std, y_mean = np.asarray(scaler.y_std, float), np.asarray(scaler.y_mean, float)
        inc = target == "increment"
        gain, offset = [], []
        for d, c in zip(model_dofs, cols, strict=True):
            j = dofs.index(d)
            gain.append(y_std[j] / x_std[c])
            offset.append((y_mean[j] if inc else y_mean[j] - x_mean[c]) / x_std[c])
        if kind == "dof":
            g = list(range(M))
            sim = np.zeros((M, F), bool)
            sim[np.arange(M), cols] = True
            extra = {}
        elif kind == "ensemble":
            g = list(groups) if groups is not None else [0] * M
            G = max(g) + 1
            sim = np.zeros((G, F), bool)
            for gi in range(G):
                members = [model_dofs[m] for m in range(M) if g[m] == gi]
                if sorted(members) != sorted(dofs):
                    raise ValueError(f"ensemble rollout: group {gi} models {members}, not one "
                                     f"model per modelled DOF {dofs}")
                for m in range(M):
                    if g[m] == gi:
                        sim[gi, cols[m]] = True
            idx = {c: i for i, c in enumerate(inputs)}
            angle_cols = tuple(idx.get(a) for a in ANGLES)
            for c in angle_cols:
                if c is not None:
                    sim[:, c] = True
            extra = dict(angle_columns=angle_cols, rate_columns=tuple(idx.get(r) for r in RATES),
                         x_mean=torch.tensor(x_mean, dtype=torch.float32),
                         x_std=torch.tensor(x_std, dtype=torch.float32), dt=float(dt))
        else:
            raise ValueError(f"unknown rollout plan {kind!r} (dof, ensemble)")
        return cls(groups=torch.tensor(g), columns=torch.tensor(cols),
                   gain=torch.tensor(gain, dtype=torch.float32),
                   offset=torch.tensor(offset, dtype=torch.float32), increment=inc,
                   simulated=torch.tensor(sim), n_groups=int(sim.shape[0]), backbone=backbone,
                   **extra)

    def _attitude(self, row: torch.Tensor, prev: torch.Tensor) -> torch.Tensor:
        """Integrate phi, theta over one step (trapezoid) from the rates in ``prev`` (step k) and
        ``row`` (step k+1, rates already simulated); returns ``row`` with the angles set."""
        ip, it = self.angle_columns
        mean, std = self.x_mean, self.x_std

        def phys(t, c):
            return None if c is None else t[..., c] * std[c] + mean[c]

        def rates(t):
            return [phys(t, c) if c is not None else torch.zeros_like(t[..., 0])
                    for c in self.rate_columns]

        def angle_rates(phi, theta, pqr):
            p, q, r = pqr
            tan = torch.tan(theta)
            return (p + (q * torch.sin(phi) + r * torch.cos(phi)) * tan,  # Fossen 2021, Eq. 2.29
                    q * torch.cos(phi) - r * torch.sin(phi))

        zero = torch.zeros_like(row[..., 0])
        phi0 = phys(prev, ip) if ip is not None else zero
        th0 = phys(prev, it) if it is not None else zero
        d0 = angle_rates(phi0, th0, rates(prev))
        phi_e, th_e = phi0 + self.dt * d0[0], th0 + self.dt * d0[1]
        d1 = angle_rates(phi_e, th_e, rates(row))
        out = row.clone()
        if ip is not None:
            out[..., ip] = (phi0 + 0.5 * self.dt * (d0[0] + d1[0]) - mean[ip]) / std[ip]
        if it is not None:
            out[..., it] = (th0 + 0.5 * self.dt * (d0[1] + d1[1]) - mean[it]) / std[it]
        return out

    def run(self, net, segments: torch.Tensor, window: int, horizon: int) -> torch.Tensor:
        """Roll ``net`` ((B, M, W, F) -> (B, M)) over ``horizon`` steps of ``segments``
        (B, W + >=horizon, F). Returns (B, M, H): each model's simulated DOF (scaled input units)."""
        B = segments.shape[0]
        G = self.n_groups
        cols, groups = self.columns, self.groups
        sim = self.simulated.to(segments.device)
        win = segments[:, None, :window].expand(B, G, window, segments.shape[-1])
        preds = []
        for h in range(horizon):
            out = net(win[:, groups])  # (B, M)
            if self.backbone is not None:
                out = out + self.backbone(win[:, groups, -1])
            last = win[:, groups, -1, cols.to(segments.device)]  # (B, M)
            value = self.gain * out + self.offset + (last if self.increment else 0.0)
            data_row = segments[:, None, window + h].expand(B, G, segments.shape[-1])
            row = data_row.clone()
            row[:, groups, cols] = value
            if self.x_mean is not None:
                row = self._attitude(row, win[:, :, -1])
            row = torch.where(sim, row, data_row)
            preds.append(value)
            win = torch.cat([win[:, :, 1:], row[:, :, None]], dim=2)
        return torch.stack(preds, dim=-1)

    def targets(self, segments: torch.Tensor, window: int, horizon: int) -> torch.Tensor:
        """(B, M, H): the data each model's simulated DOF is compared with."""
        return segments[:, window:window + horizon][:, :, self.columns].transpose(1, 2)

    def persistence(self, segments: torch.Tensor, window: int, horizon: int) -> torch.Tensor:
        """(B, M, H): the last window value held (the floor a simulation must beat)."""
        last = segments[:, window - 1, self.columns]  # (B, M)
        return last[:, :, None].expand(-1, -1, horizon)
