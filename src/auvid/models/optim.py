"""Adam with a learning rate and weight decay per model, for M DTCNs trained as one network.

``auvid.models.stack.DTCNBatch`` holds M models' weights stacked along dim 0; ``RowAdam`` gives
each model's slices its own learning rate and L2 regularisation (Table 2: Adam), so each model
trains as if it were alone.
"""

from __future__ import annotations

import torch


class RowAdam(torch.optim.Optimizer):
    """Adam whose learning rate and weight decay vary along dim 0 of each parameter.

    Adam of Kingma & Ba (2015), as ``torch.optim.Adam`` with L2 ``weight_decay``; element by
    element the update is torch's. ``params`` are (tensor, lr per slice, weight decay per slice).
    """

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
    """Adam's parameter update: the first moment over ``denom`` times the step size."""
    return exp_avg / denom * step_size
