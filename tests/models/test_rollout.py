"""RolloutPlan: the multi-step simulation that training and tuning use, checked against the data
and against the evaluation simulator (``EnsemblePlant``)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from auvid.data.schema import STATE
from auvid.models.baselines import DTCNPredictor
from auvid.models.dtcn import DTCN, DTCNConfig
from auvid.models.ensemble import EnsemblePlant
from auvid.models.features import Envelope, Scaler, target_of, windows_of_test
from auvid.models.rollout import RolloutPlan
from auvid.models.stack import DTCNBatch

INPUTS = ["u", "v", "w", "p", "q", "r", "phi", "theta", "delta1", "delta2"]
DOFS = list(STATE[:6])
W, H, DT = 6, 15, 0.04
STARTS = [0, 37, 90, 150]


def feats(frame) -> np.ndarray:
    return np.stack([frame[c].to_numpy(dtype=float) for c in INPUTS], axis=1)


def scaler_of(tables, target: str) -> Scaler:
    parts = [windows_of_test(f, INPUTS, DOFS, W) for f in tables.values()]
    x = np.concatenate([p.x for p in parts])
    y = np.concatenate([target_of(p, target) for p in parts])
    return Scaler.fit(x, y)


def segments(frame) -> np.ndarray:
    f = feats(frame)
    return f[np.array(STARTS)[:, None] + np.arange(W + H)[None, :]]


@pytest.fixture(scope="module")
def train_tables(tiny_tables):
    manifest, tables = tiny_tables
    return {n: tables[n] for n in manifest.names("train")}


class Oracle:
    """A stand-in network that returns the true scaled one-step targets of the data, step by
    step, and records the windows it was given."""

    def __init__(self, raw, scaler, target, cols, bias=0.0):
        self.raw, self.scaler, self.target, self.cols, self.bias = raw, scaler, target, cols, bias
        self.h, self.windows = 0, []

    def __call__(self, win):
        self.windows.append(win.clone())
        nxt = self.raw[:, W + self.h, self.cols]
        y = nxt - self.raw[:, W - 1 + self.h, self.cols] if self.target == "increment" else nxt
        self.h += 1
        scaled = (y - self.scaler.y_mean[:len(self.cols)]) / self.scaler.y_std[:len(self.cols)]
        return torch.as_tensor(scaled, dtype=torch.float32) + self.bias


@pytest.mark.parametrize("target", ["increment", "next"])
def test_dof_plan_with_the_true_targets_reproduces_the_data(train_tables, target):
    frame = train_tables["hzz_20_20"]
    scaler = scaler_of(train_tables, target)
    raw = segments(frame)
    seg = torch.as_tensor(scaler.x(raw))
    plan = RolloutPlan.build("dof", DOFS, INPUTS, DOFS, scaler, target, DT)
    cols = [INPUTS.index(d) for d in DOFS]
    net = Oracle(raw, scaler, target, cols)
    pred = plan.run(net, seg, W, H)
    assert pred.shape == (len(STARTS), 6, H) == plan.targets(seg, W, H).shape
    torch.testing.assert_close(pred, plan.targets(seg, W, H), atol=2e-5, rtol=1e-5)
    assert net.h == H and net.windows[0].shape == (len(STARTS), 6, W, len(INPUTS))
    # the targets are the data's DOF columns after the initial window
    torch.testing.assert_close(plan.targets(seg, W, H), seg[:, W:W + H, cols].transpose(1, 2))


def test_dof_plan_feeds_back_only_each_models_own_dof(train_tables):
    frame = train_tables["turn_15"]
    scaler = scaler_of(train_tables, "increment")
    raw = segments(frame)
    seg = torch.as_tensor(scaler.x(raw))
    plan = RolloutPlan.build("dof", DOFS, INPUTS, DOFS, scaler, "increment", DT)
    cols = [INPUTS.index(d) for d in DOFS]
    net = Oracle(raw, scaler, "increment", cols, bias=0.3)  # every model drifts off the data
    pred = plan.run(net, seg, W, H)
    for h in range(1, H):
        win, data = net.windows[h], seg[:, h:h + W]
        for m, c in enumerate(cols):
            others = [j for j in range(len(INPUTS)) if j != c]
            assert torch.equal(win[:, m][..., others], data[..., others])  # teacher forcing
            assert not torch.allclose(win[:, m, -1, c], data[:, -1, c])  # its own simulation
            # the simulated DOF in the window is the model's own earlier prediction
            torch.testing.assert_close(win[:, m, -1, c], pred[:, m, h - 1])
    # zero increments (scaled output -offset/gain) are persistence exactly
    zero = -plan.offset / plan.gain
    held = plan.run(lambda w: zero.expand(w.shape[0], -1), seg, W, H)
    torch.testing.assert_close(held, plan.persistence(seg, W, H), atol=1e-6, rtol=0)
    assert plan.persistence(seg, W, H).shape == (len(STARTS), 6, H)


def _models(seed: int) -> list[DTCN]:
    torch.manual_seed(seed)
    out = []
    for n, k in [(6, 3), (5, 2), (4, 3), (6, 2), (3, 3), (5, 4)]:
        m = DTCN(DTCNConfig(len(INPUTS), W, filters=8, neurons=n, keys=k)).eval()
        with torch.no_grad():
            m.head.weight.mul_(0.3)  # tame random models: they stay near the data
        out.append(m)
    return out


def _plant_run(models, scaler, frame, tables) -> np.ndarray:
    """(B, 6, H) velocities of an EnsemblePlant free run from each segment's initial window."""
    from auvid.evaluation.freerun import test_arrays

    states, rud = test_arrays(frame)
    env = Envelope.fit(np.concatenate([feats(f) for f in tables.values()]), INPUTS, 10.0)
    plant = EnsemblePlant(DTCNPredictor("m", models, DOFS, scaler, "increment"), INPUTS, W, DT,
                          env, DOFS)
    s = np.array(STARTS)
    k0 = s + W - 1
    hist = s[:, None] + np.arange(W - 1)[None, :]
    plant.reset(states[k0], rud[k0], history=(states[hist], rud[hist]))
    out = [plant.step(rud[k0 + h])[:, :6] for h in range(H)]
    assert np.all(plant.rudder_excess == 0)  # the data's rudders: never saturated
    return np.stack(out, axis=-1)


def test_ensemble_plan_equals_the_ensemble_plant_free_run(train_tables):
    frame = train_tables["hzz_20_20"]
    scaler = scaler_of(train_tables, "increment")
    models = _models(0)
    seg = torch.as_tensor(scaler.x(segments(frame)))
    plan = RolloutPlan.build("ensemble", DOFS, INPUTS, DOFS, scaler, "increment", DT)
    with torch.no_grad():
        pred = plan.run(DTCNBatch(models).eval(), seg, W, H).numpy().astype(float)
    cols = [INPUTS.index(d) for d in DOFS]
    phys = pred * scaler.x_std[cols][None, :, None] + scaler.x_mean[cols][None, :, None]
    plant = _plant_run(models, scaler, frame, train_tables)
    spread = scaler.x_std[cols][None, :, None]
    assert np.max(np.abs(phys - plant) / spread) < 1e-5
    # it is a simulation: the velocities have left the data (else the check above is weak)
    data = plan.targets(seg, W, H).numpy() * spread + scaler.x_mean[cols][None, :, None]
    assert np.max(np.abs(plant - data) / spread) > 1e-2


def test_ensemble_plan_runs_several_ensembles_each_on_its_own(train_tables):
    frame = train_tables["vzz_20_10"]
    scaler = scaler_of(train_tables, "increment")
    a, b = _models(1), _models(2)
    seg = torch.as_tensor(scaler.x(segments(frame)))
    both = RolloutPlan.build("ensemble", DOFS * 2, INPUTS, DOFS, scaler, "increment", DT,
                             groups=[0] * 6 + [1] * 6)
    one = RolloutPlan.build("ensemble", DOFS, INPUTS, DOFS, scaler, "increment", DT)
    with torch.no_grad():
        together = both.run(DTCNBatch(a + b).eval(), seg, W, H)
        alone = [one.run(DTCNBatch(m).eval(), seg, W, H) for m in (a, b)]
    torch.testing.assert_close(together, torch.cat(alone, dim=1), atol=1e-5, rtol=1e-5)
    assert both.persistence(seg, W, H).shape == both.targets(seg, W, H).shape == (len(STARTS), 12, H)


def test_build_refuses_what_it_cannot_simulate(train_tables):
    scaler = scaler_of(train_tables, "increment")
    with pytest.raises(ValueError, match="not one model per modelled DOF"):
        RolloutPlan.build("ensemble", DOFS[:5], INPUTS, DOFS, scaler, "increment", DT)
    with pytest.raises(ValueError, match="group 1"):
        RolloutPlan.build("ensemble", DOFS + DOFS[::-1][:5], INPUTS, DOFS, scaler, "increment",
                          DT, groups=[0] * 6 + [1] * 5)
    with pytest.raises(ValueError, match="unknown rollout plan 'free'"):
        RolloutPlan.build("free", DOFS, INPUTS, DOFS, scaler, "increment", DT)
