"""The grey box: a physics backbone fitted by least squares plus learned residuals (``hybrid``).

Per modelled DOF, the one-step model is::

    nu_{k+1} = nu_k + h f_phys(nu_k, eta_k, delta_k, n_k) + g(x_k) clip(r_theta(window_k), +-b)

* ``f_phys`` is the standard manoeuvring model of ``auvid.models.maneuvering`` (Abkowitz-style
  polynomials in the prime system), fitted by least squares to the training tests: the vessel's
  own ``maneuvering`` terms for a surface ship, ``train.hybrid.backbone`` for a vehicle described
  by the Fossen 6-DOF family (the AUV), whose terms are a reduced generic model a user could write
  without knowing the simulator, not the simulator's structure (that is the ``mechanistic`` row).
* the backbone's coefficients are then refined by simulation error (``refine_backbone``): least
  squares fits each acceleration to differences of noisy records, which biases the damping and
  coupling terms that a free run integrates (the equation-error bias of Ljung 1999, Sec. 7.3);
  full-batch steps on truncated free runs of the backbone alone shift them towards the output
  error's minimum, and the step with the lowest error on the early-stopping tails is kept.
* ``r_theta`` is one DTCN per DOF (the paper's architecture, conf/model's hyperparameters) that
  learns what the backbone misses: first on the one-step residual of the increment, then trained
  for simulation by multiple shooting through backbone and networks together (truncated
  rollouts, as SUBNET, Beintema, Toth and Schoukens 2021), the truncation length swept over
  ``horizons`` and chosen by free runs of the training tests' held-out early-stopping tails; a
  DOF's network is then kept only where it lowers that error both for its own DOF and over all
  DOFs (elsewhere the backbone alone simulates the DOF).
* ``b`` bounds each residual at ``residual_bound`` x the largest residual of the fit samples, and
  the gate ``g`` shrinks it to zero outside the training data: 1 while every input of the
  window's last row lies in its training range, falling linearly to 0 at the envelope's edge
  (``train.envelope_margin`` x the range beyond it). Far from the data the model is the backbone.

``fit_hybrid`` trains it; ``HybridPredictor`` is its one-step predictor (the interface of
``auvid.models.baselines``); ``TorchBackbone`` is the backbone on scaled windows in torch, the
``RolloutPlan.backbone`` of the simulation training.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from auvid.data.schema import RUDDERS, STATE
from auvid.models.features import Envelope, Scaler, target_of
from auvid.models.maneuvering import ManeuveringModel
from auvid.models.settings import HybridSettings, RefineSettings

NAME = "hybrid"


# ---- the model ----------------------------------------------------------------------------------

def gate(envelope: Envelope, last: np.ndarray) -> np.ndarray:
    """(B,) weight of the residual at the window's last inputs ``last`` (B, F): 1 inside every
    input's training range, falling linearly to 0 at the envelope's edge."""
    lo, hi = np.asarray(envelope.lo_data, float), np.asarray(envelope.hi_data, float)
    reach = np.maximum(np.asarray(envelope.high, float) - hi, 1e-12)  # margin x range
    beyond = np.maximum(np.maximum(lo - last, last - hi), 0.0) / reach
    return np.clip(1.0 - beyond.max(axis=1), 0.0, 1.0)


@dataclass
class HybridPredictor:
    """Backbone + gated, bounded residual networks: ``predict(x, state, rudders)`` -> the next
    body velocities of ``dofs`` (B, D)."""

    backbone: ManeuveringModel
    residual: object  # auvid.models.baselines.DTCNPredictor with target "next": the raw residual
    envelope: Envelope
    bound: np.ndarray  # (D,) largest residual allowed, physical units
    dofs: list[str]
    active: np.ndarray | None = None  # (D,) bool: the DOFs whose residual is used (None: all)
    name: str = NAME

    @property
    def min_speed_mps(self) -> float:
        return self.backbone.min_speed_mps  # the prime system divides by U

    def predict(self, x, state, rudders) -> np.ndarray:
        base = backbone_next(self.backbone, x, state, rudders, self.dofs)
        res = np.clip(self.residual.predict(x, state, rudders), -self.bound, self.bound)
        if self.active is not None:
            res = res * self.active
        return base + gate(self.envelope, np.asarray(x)[:, -1])[:, None] * res


class TorchBackbone:
    """The backbone's increment of each model's DOF from scaled last rows (B, M, F), in the
    residual's scaled target units (so that the networks' outputs add to it): the
    ``RolloutPlan.backbone`` of the simulation training."""

    def __init__(self, backbone: ManeuveringModel, dofs: list[str], inputs: list[str],
                 scaler: Scaler):
        """``dofs``: the DOF of each model (the residual's target order, ``scaler``'s)."""
        import torch

        self.model, self.inputs = backbone, list(inputs)
        self.x_mean = torch.tensor(np.asarray(scaler.x_mean, float), dtype=torch.float32)
        self.x_std = torch.tensor(np.asarray(scaler.x_std, float), dtype=torch.float32)
        self.pick = torch.tensor([backbone.dofs.index(d) for d in dofs])
        self.inv_y_std = torch.tensor(1.0 / np.asarray(scaler.y_std, float), dtype=torch.float32)
        self.coefficients = {d: torch.tensor(np.asarray(backbone.coefficients[d], float),
                                             dtype=torch.float32) for d in backbone.dofs}
        self.state_cols = [(STATE.index(c), i) for i, c in enumerate(self.inputs) if c in STATE]
        self.col = {c: i for i, c in enumerate(self.inputs)}

    def __call__(self, last):
        import torch

        B, M, F = last.shape
        phys = (last * self.x_std + self.x_mean).reshape(B * M, F)
        state = torch.zeros(B * M, 12, dtype=phys.dtype)
        for s, i in self.state_cols:
            state[:, s] = phys[:, i]
        m = self.model
        zero = torch.zeros(B * M, dtype=phys.dtype)
        delta = phys[:, self.col[RUDDERS[0]]] if RUDDERS[0] in self.col else zero
        ds = (phys[:, self.col[RUDDERS[1]]] if RUDDERS[1] in self.col else zero) \
            if m.uses_ds else None
        n = None
        if m.uses_n:
            n = phys[:, self.col["n"]] if "n" in self.col else \
                torch.full((B * M,), float(m.n_nominal_rps), dtype=phys.dtype)
        acc = m.nu_dot(state, delta, n, ds, self.coefficients).reshape(B, M, len(m.dofs))
        own = acc.gather(2, self.pick.expand(B, M)[..., None])[..., 0]
        return m.dt * own * self.inv_y_std


# ---- training -----------------------------------------------------------------------------------

def backbone_next(backbone: ManeuveringModel, x, state, rudders, dofs: list[str]) -> np.ndarray:
    """The backbone's next body velocities (B, D) in the order of ``dofs``."""
    nxt = backbone.predict(x, state, rudders)
    return nxt[:, [backbone.dofs.index(d) for d in dofs]]


def residual_targets(windows, backbone: ManeuveringModel, target: str,
                     dofs: list[str]) -> np.ndarray:
    """(N, D) what the backbone misses of the one-step increment target of ``windows``."""
    inc = target_of(windows, "increment") if target == "increment" else \
        windows.nu_next - windows.nu_now
    step = backbone_next(backbone, windows.x, windows.state, windows.rudders, dofs) - windows.nu_now
    return inc - step


def residual_data(data, backbone: ManeuveringModel):
    """``data`` (``TrainingData``) with the residual as the target: increments minus the
    backbone's, scaled on the fit samples; inputs, windows and envelope unchanged."""
    y_fit = residual_targets(data.fit_windows, backbone, data.target, data.dofs)
    y_es = residual_targets(data.es_windows, backbone, data.target, data.dofs)
    if len(y_es) != len(data.x_es):
        raise ValueError("residual_data: the early-stopping windows are subsampled "
                         "(prepare(es_stride=1) for the hybrid)")
    base = Scaler.fit(data.fit_windows.x[:1], y_fit)
    scaler = Scaler(data.scaler.x_mean, data.scaler.x_std, base.y_mean, base.y_std)
    scale = lambda y: ((y - scaler.y_mean) / scaler.y_std).astype(np.float32)  # noqa: E731
    return dataclasses.replace(data, target="increment", y_fit=scale(y_fit), y_es=scale(y_es),
                               scaler=scaler, _segments={}), np.abs(y_fit).max(axis=0)


@dataclass
class Refinement:
    """The backbone after ``refine_backbone``: its tails' free-running error per DOF relative to
    the least-squares coefficients' (1: unchanged), and the step kept (0: least squares)."""

    backbone: ManeuveringModel
    relative_error: dict[str, float]
    step: int


def refine_backbone(data, backbone: ManeuveringModel, settings: RefineSettings,
                    stride: int) -> Refinement:
    """Refine the least-squares ``backbone`` by simulation error on ``data`` (the plain
    ``TrainingData``).

    Each step of Adam (full batch: every fit segment, one segment every
    ``max(stride, horizon / 2)`` samples) lowers the mean over DOFs of the squared error of
    ``settings.horizon``-step free runs of the backbone alone (every DOF and attitude angle
    simulated, only the actuators from the data), each DOF's error divided by the least-squares
    coefficients' own. Each coefficient moves by a shift in units of its least-squares magnitude
    (plus 1 % of its DOF's largest). Every 10 steps, the early-stopping tails are sailed whole;
    the coefficients with the lowest mean relative tails error are kept, the least-squares ones
    where no step lowers it.
    """
    import torch

    none = Refinement(backbone, {d: 1.0 for d in data.dofs}, 0)
    if settings.iterations == 0:
        return none
    res = residual_data(data, backbone)[0]  # any target scale: the plan undoes it
    torch_bb = TorchBackbone(backbone, res.dofs, res.inputs, res.scaler)
    tails = Tails(res, torch_bb)
    plan = tails.plan  # the backbone's whole-ensemble rollout, on fit segments here
    H = int(settings.horizon)
    seg = torch.as_tensor(res.segments(H, max(int(stride), H // 2))[0])
    target = plan.targets(seg, res.window, H)
    c0 = {d: c.clone() for d, c in torch_bb.coefficients.items()}
    unit = {d: c.abs() + 0.01 * c.abs().max() for d, c in c0.items()}
    shift = {d: torch.zeros_like(c, requires_grad=True) for d, c in c0.items()}

    def use(values):
        torch_bb.coefficients.update({d: c0[d] + values[d] * unit[d] for d in c0})

    def seg_error():
        return ((plan.run(tails.no_residual, seg, res.window, H) - target) ** 2).mean(dim=(0, 2))

    use(shift)
    with torch.no_grad():
        weight = 1.0 / seg_error().clamp_min(1e-12)
    tails0 = np.maximum(tails.per_dof(), 1e-12)
    best, kept, step = 1.0, None, 0
    opt = torch.optim.Adam(list(shift.values()), lr=float(settings.lr))
    for it in range(1, int(settings.iterations) + 1):
        use(shift)
        loss = (seg_error() * weight).mean()
        if not torch.isfinite(loss):
            break
        opt.zero_grad()
        loss.backward()
        opt.step()
        if it % 10 == 0 or it == settings.iterations:
            use(shift)
            rel = tails.per_dof() / tails0
            if float(rel.mean()) < best:
                best, step = float(rel.mean()), it
                kept = ({d: s.detach().clone() for d, s in shift.items()}, rel)
    if kept is None:
        return none
    coefficients = {d: (c0[d] + kept[0][d] * unit[d]).double().numpy()
                    for d in c0}
    refined = dataclasses.replace(backbone, coefficients=coefficients)
    return Refinement(refined, dict(zip(res.dofs, map(float, kept[1]), strict=True)), step)


@dataclass
class HybridFit:
    """One seed's hybrid: the predictor, the residual networks' ``FitResult`` per DOF, the
    truncation length kept and the tails' free-running error of each one tried."""

    predictor: HybridPredictor
    results: list
    data: object  # the residual's TrainingData (its scaler is the manifest's ``hybrid`` dataset)
    horizon: int
    tail_scores: dict[int, float] = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def dropped(self) -> list[str]:
        """The DOFs left to the backbone alone (their residual did not help the tails)."""
        p = self.predictor
        return [d for d, a in zip(p.dofs, p.active, strict=True) if not a]


def fit_hybrid(data, backbone: ManeuveringModel, model, fit_settings, settings: HybridSettings,
               seed: int, on_epoch=None) -> HybridFit:
    """Train one seed's residual networks on ``data`` (the plain ``TrainingData``) around the
    fitted ``backbone``; ``model``: conf/model's ``ModelSettings`` (architecture and untuned
    hyperparameters); ``fit_settings``: the train stage's ``FitSettings`` (threads, batch size,
    data-order seed, patience)."""
    from auvid.models.baselines import DTCNPredictor
    from auvid.models.settings import SimulationTraining
    from auvid.models.training import ModelSpec, fit_one_step, fit_simulation

    t0 = time.perf_counter()
    res, largest = residual_data(data, backbone)
    none = SimulationTraining("none", 1, 1, 1, 1, 1, 1.0, 1)
    fs = dataclasses.replace(fit_settings, epochs=int(settings.epochs), simulation=none,
                             seed=int(seed))
    specs = [ModelSpec(d, model.default_hparams(), int(seed)) for d in res.dofs]
    stack = fit_one_step(specs, res, model, fs, on_epoch)
    tails = Tails(res, TorchBackbone(backbone, res.dofs, res.inputs, res.scaler))
    one_step = [stack.net.member_state(i) for i in range(len(specs))]
    tried: dict[int, tuple[float, list, list]] = {}
    for h in sorted(set(int(h) for h in settings.horizons)):
        for i, s in enumerate(one_step):
            stack.net.load_member_state(i, s)
        if h > 0:
            sim = SimulationTraining("ensemble", int(settings.simulation_epochs), h,
                                     max(1, min(5, h)), max(int(settings.stride), h // 2),
                                     int(settings.batch_size), float(settings.lr_factor),
                                     int(settings.simulation_epochs))
            fit_simulation(stack, res, sim, fs, on_epoch, backbone=tails.plan.backbone)
        record = [dataclasses.replace(r) for r in stack.results]
        tried[h] = (tails.error(stack.net),
                    [stack.net.member_state(i) for i in range(len(specs))], record)
    horizon = min(tried, key=lambda h: (tried[h][0], h))
    best, states, record = tried[horizon]
    for i, s in enumerate(states):
        stack.net.load_member_state(i, s)
    alone = tails.per_test()
    active = select_residuals(lambda a: tails.per_test(stack.net, a) / alone, len(res.dofs))
    stack.results = record
    results = stack.finish()
    residual = DTCNPredictor(NAME, [r.model for r in results], res.dofs, res.scaler, "next")
    predictor = HybridPredictor(backbone, residual, data.envelope,
                                settings.residual_bound * largest, list(res.dofs), active)
    return HybridFit(predictor, results, res, horizon, {h: v[0] for h, v in tried.items()},
                     time.perf_counter() - t0)


def select_residuals(relative_error, n_dofs: int) -> np.ndarray:
    """The DOFs whose residual the hybrid keeps, (D,) bool.

    ``relative_error(active)`` gives the (T, D) free-running error on each training test's tail
    with the residuals of ``active`` (D,) switched on, relative to the backbone alone's. Starting
    from every residual on, each DOF in turn (greedy, in DOF order) is switched off where that
    does not raise its own error averaged over the tests, or where it lowers the error averaged
    over tests and DOFs; the DOFs still on are tried again after any drop. Each test counts
    once, whatever its length: a residual that helps the long tests but makes a few others
    several times worse is not kept. Where a ratio is undefined (the backbone alone and the
    hybrid both diverge on a tail) it counts as 1.
    """
    def score(active):
        return np.nan_to_num(np.asarray(relative_error(active), float), nan=1.0, posinf=np.inf)

    active = np.ones(n_dofs, bool)
    current = score(active)
    dropped = True
    while dropped:  # again after a drop: a diverging residual hides what the others do
        dropped = False
        for j in np.flatnonzero(active):
            trial = active.copy()
            trial[j] = False
            without = score(trial)
            if without[:, j].mean() <= current[:, j].mean() or without.mean() < current.mean():
                active, current, dropped = trial, without, True
    return active


class Tails:
    """The training tests' early-stopping tails as one batch of whole free runs through backbone
    and networks (built once per fit): ``error`` scores a network on them."""

    def __init__(self, res, backbone: TorchBackbone):
        import torch

        from auvid.models.rollout import RolloutPlan

        segs, lengths = res.es_tails()
        self.plan = RolloutPlan.build("ensemble", list(res.dofs), res.inputs, res.dofs,
                                      res.scaler, res.target, res.dt, None, backbone)
        self.window, self.H = res.window, int(lengths.max())
        self.seg = torch.as_tensor(np.nan_to_num(segs, nan=0.0))
        self.target = self.plan.targets(self.seg, self.window, self.H)
        self.valid = torch.as_tensor(np.arange(self.H)[None, :] < lengths[:, None])[:, None, :]
        self.samples = np.asarray(lengths, float)  # (T,) predicted rows of each tail
        # the networks' scaled output of a zero residual (the backbone alone)
        self.none = torch.as_tensor(-np.asarray(res.scaler.y_mean, float)
                                    / np.asarray(res.scaler.y_std, float), dtype=torch.float32)

    def no_residual(self, x):
        """(B, M) what the networks would output for windows ``x`` (B, M, W, F) to add no
        residual."""
        return self.none.expand(x.shape[0], -1)

    def error(self, net=None, active: np.ndarray | None = None) -> float:
        """Mean squared free-running error (scaled inputs, every modelled DOF) of backbone +
        ``net`` over the tails, each simulated whole from its first window (inf where a run is
        not finite); ``active`` (D,) bool: the DOFs whose network adds its residual (None: all);
        ``net`` None: the backbone alone."""
        return float(self.per_dof(net, active).mean())

    def per_dof(self, net=None, active: np.ndarray | None = None) -> np.ndarray:
        """(D,) the mean squared free-running error of ``error`` per modelled DOF (every tail's
        samples pooled)."""
        per_test = self.per_test(net, active)
        return (per_test * self.samples[:, None]).sum(axis=0) / self.samples.sum()

    def per_test(self, net=None, active: np.ndarray | None = None) -> np.ndarray:
        """(T, D) the mean squared free-running error of ``error`` on each training test's tail
        and modelled DOF (inf on a tail whose run is not finite)."""
        import torch

        if net is None:
            run_net = self.no_residual
        elif active is not None:
            net = net.eval()
            mask = torch.as_tensor(np.asarray(active, bool))
            run_net = lambda x: torch.where(mask, net(x), self.none)  # noqa: E731
        else:
            run_net = net.eval()
        with torch.no_grad():
            pred = self.plan.run(run_net, self.seg, self.window, self.H)  # (T, D, H)
        diverged = (~torch.isfinite(pred) & self.valid).any(dim=(1, 2)).numpy()
        err = torch.where(self.valid, (pred - self.target) ** 2, torch.zeros_like(pred))
        per_test = err.sum(dim=2).double().numpy() / self.samples[:, None]
        per_test[diverged] = np.inf
        return per_test
