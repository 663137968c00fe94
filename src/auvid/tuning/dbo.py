"""Dung Beetle Optimizer (DBO) as a pure-numpy ask/tell core.

Xue, J., Shen, B. (2023) "Dung beetle optimizer: a new meta-heuristic algorithm for global
optimization", J. Supercomput. 79, 7305-7336, and the authors' MATLAB reference ``Matlab/DBO.m``
(github.com/Lancephil/Dung-Beetle-Optimizer; this is our own port of the algorithm, not their
code); equation numbers are those of Mei et al. 2024 (Eq. 16-22), which restates the algorithm.

One generation t = 1..T_max has two phases, as in ``DBO.m``:

* ``roll``  - the ball-rolling beetles move (Eq. 16 without obstacle, Eq. 17 with one) and are
  evaluated; the best *current* position after this phase is the local best X*.
* ``rest``  - brood balls inside the shrinking region around X* (Eq. 18-19), small beetles foraging
  around the global best X^b (Eq. 20-21) and thieves (Eq. 22) move and are evaluated; then every
  beetle keeps its personal best (greedy selection) and the global best is updated.

Before generation 1 an ``init`` phase evaluates ``pop`` uniform random positions.

Faithful by default.  With the defaults (``reference_bounds=True``, ``centre="origin"``) a seeded
run draws its random numbers in the order ``DBO.m`` calls ``rand``/``randn``/``randperm`` (one
``rand`` per roller that ``DBO.m`` draws and never uses included) and follows it step by step;
``tests/tuning/test_dbo_reference.py`` checks this against an independent port.  In particular:

* Brood balls are clamped like ``DBO.m``'s ``Bounds(x, Lb*, Ub*)``: first raised to Lb* = X*(1-R),
  then lowered to Ub* = X*(1+R); for a negative coordinate Lb* > Ub* and every brood ball lands on
  X*(1+R).  ``reference_bounds=False`` clamps to the ordered interval [min, max] instead (this
  project's earlier default; 10-40 orders of magnitude worse on F1-F4 at the paper's setting,
  ``experiments/dbo_reference.py``).
* Eq. 17 at theta = 90 or 180 deg uses tan(theta) as computed (about 1.6e16 and -1.2e-16): in
  ``DBO.m`` the line that keeps the beetle in place is overwritten by the tangent update.

Group split.  ``DBO.m`` hard-codes the beetle indices 1..round(0.2 pop) (rollers), ..12 (brood
balls), 13..19 (small beetles), 20..pop (thieves), which is only well defined for
19 <= pop <= 62; those populations use exactly these indices.  Other populations (the paper tunes
with 4 beetles) use this project's extension: group boundaries at the reference fractions 0.2,
0.4 and 19/30 of the population rounded half up (4 -> 1/1/1/1, every group non-empty from 4 on).

Centre bias.  Eq. 16 (the k x_i(t-1) term), Eq. 18 and Eq. 20 scale by the positions themselves
(the region X*(1-R) .. X*(1+R)), so the search is pulled towards the origin of its coordinates
and excels on functions whose optimum sits there (Kudela 2022, Nature Machine Intelligence 4,
1238-1245, shows this for many metaheuristics).  ``centre="centroid"`` runs every update rule in
coordinates whose origin is the centroid of the personal bests, re-centred each generation, so the
pull is towards where the population is rather than towards a fixed point; ``centre="origin"``
is the paper's algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Constants of the reference code (Xue & Shen 2023, Section 3).
K_DEFLECTION = 0.1  # k in Eq. 16
B_LIGHT = 0.3  # b in Eq. 16
LAMBDA_REVERSE = 0.1  # probability that the natural coefficient alpha is -1 (Eq. 16)
P_NO_OBSTACLE = 0.9  # a roll meets no obstacle with this probability (Eq. 16 vs Eq. 17)
S_THIEF = 0.5  # S in Eq. 22
P_ROLLERS = 0.2  # share of ball-rolling beetles (DBO.m's P_percent)
REFERENCE_POPS = range(19, 63)  # populations for which DBO.m's hard-coded indices 12, 19 work
GROUP_FRACTIONS = (P_ROLLERS, 0.4, 19 / 30)  # the extension's cumulative boundaries

PHASES = ("init", "roll", "rest")
CENTRES = ("origin", "centroid")
# The named core variants as ``DBO`` options: the paper's (DBO.m step by step), the ordered
# clipping, and the debiased option (centroid coordinates with the ordered clipping: no fixed
# origin, no sign asymmetry).
VARIANTS = {
    "dbo": {"centre": "origin", "reference_bounds": True},
    "dbo-ordered": {"centre": "origin", "reference_bounds": False},
    "dbo-centroid": {"centre": "centroid", "reference_bounds": False},
}


def _round_half_up(v: float) -> int:
    return int(np.floor(v + 0.5))  # MATLAB's round() for positive numbers


def group_sizes(pop: int) -> tuple[int, int, int, int]:
    """(rollers, brood balls, small beetles, thieves) for a population of ``pop`` beetles.

    19 <= pop <= 62: ``DBO.m``'s indices (a group may be empty: thieves at 19, brood balls from
    58 on). Otherwise this project's extension by fractions.
    """
    if pop < 1:
        raise ValueError(f"DBO population must be >= 1, got {pop}")
    if pop in REFERENCE_POPS:
        n_roll = _round_half_up(P_ROLLERS * pop)
        return n_roll, 12 - n_roll, 7, pop - 19
    cuts = [min(_round_half_up(pop * f), pop) for f in GROUP_FRACTIONS]
    return cuts[0], cuts[1] - cuts[0], cuts[2] - cuts[1], pop - cuts[2]


@dataclass
class DBOState:
    """Everything DBO remembers between phases (plain arrays: serialisable as JSON)."""

    t: int = 0  # generation; 0 = init
    phase: str = "init"
    x: np.ndarray | None = None  # current positions (pop, dim)
    fit: np.ndarray | None = None  # their values
    px: np.ndarray | None = None  # personal bests
    pfit: np.ndarray | None = None
    xx: np.ndarray | None = None  # personal bests of the previous generation, x_i(t-1)
    best_x: np.ndarray | None = None  # global best X^b
    best_f: float = float("inf")
    local_best: np.ndarray | None = None  # X*, set after the roll phase
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"t": self.t, "phase": self.phase, "best_f": _num(self.best_f)}
        for name in ("x", "fit", "px", "pfit", "xx", "best_x", "local_best"):
            value = getattr(self, name)
            out[name] = None if value is None else [_num(v) for v in np.ravel(value)]
        return out

    @classmethod
    def from_dict(cls, data: dict, pop: int, dim: int) -> DBOState:
        def arr(name, shape):
            v = data.get(name)
            return None if v is None else np.array([float(e) for e in v], float).reshape(shape)

        return cls(
            t=int(data["t"]), phase=str(data["phase"]), best_f=float(data["best_f"]),
            x=arr("x", (pop, dim)), fit=arr("fit", (pop,)), px=arr("px", (pop, dim)),
            pfit=arr("pfit", (pop,)), xx=arr("xx", (pop, dim)), best_x=arr("best_x", (dim,)),
            local_best=arr("local_best", (dim,)),
        )


def _num(v) -> float | str:
    v = float(v)
    return v if np.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


class DBO:
    """Ask/tell Dung Beetle Optimizer minimising over the box [lb, ub].

    ``ask()`` returns the positions of the current phase, ``tell(values)`` their values (NaN or
    inf = failed evaluation: treated as the worst possible value, never kept as a best).
    ``candidate(i, rng)`` proposes the position of beetle ``i`` alone, so that parallel workers can
    each draw one (the Optuna sampler does this).

    Parameters
    ----------
    lb, ub : array_like
        The box, one entry per axis (lb < ub).
    pop, max_iter : int
        Population and T_max (R = 1 - t/T_max, Eq. 18).
    seed : int or None
        Seeds the generator ``ask()`` draws from.
    reference_bounds : bool
        True (default): brood balls clamped as ``DBO.m`` does; False: to the ordered interval.
    centre : {"origin", "centroid"}
        Origin of the coordinates the update rules run in (see the module docstring).
    """

    def __init__(self, lb, ub, pop: int = 30, max_iter: int = 500, seed: int | None = None,
                 reference_bounds: bool = True, centre: str = "origin",
                 state: DBOState | None = None):
        self.lb = np.asarray(lb, float).ravel()
        self.ub = np.asarray(ub, float).ravel()
        if self.lb.shape != self.ub.shape or np.any(self.ub <= self.lb):
            raise ValueError(f"DBO bounds must satisfy lb < ub per axis, got {self.lb}, {self.ub}")
        if max_iter < 1:
            raise ValueError(f"DBO max_iter must be >= 1, got {max_iter}")
        if centre not in CENTRES:
            raise ValueError(f"DBO centre={centre!r}: choose one of {list(CENTRES)}")
        self.dim = self.lb.size
        self.pop = int(pop)
        self.sizes = group_sizes(self.pop)
        self.max_iter = int(max_iter)
        self.reference_bounds = bool(reference_bounds)
        self.centre = centre
        self.rng = np.random.default_rng(seed)
        self.state = state or DBOState()

    # -- groups -------------------------------------------------------------------------------
    def phase_slots(self, phase: str | None = None) -> range:
        """Indices of the beetles that move in ``phase`` (default: the current phase)."""
        phase = phase or self.state.phase
        n_roll = self.sizes[0]
        return {"init": range(self.pop), "roll": range(n_roll), "rest": range(n_roll, self.pop)}[phase]

    def group(self, i: int) -> str:
        n_roll, n_brood, n_small, _ = self.sizes
        if i < n_roll:
            return "roller"
        if i < n_roll + n_brood:
            return "brood"
        return "small" if i < n_roll + n_brood + n_small else "thief"

    @property
    def r(self) -> float:
        """R = 1 - t / T_max (Eq. 18), clipped at 0 when run past T_max."""
        return max(0.0, 1.0 - self.state.t / self.max_iter)

    def origin(self) -> np.ndarray | None:
        """Where the update rules' coordinate origin lies now (None: the origin itself)."""
        if self.centre == "centroid" and self.state.px is not None:
            return self.state.px.mean(axis=0)
        return None

    # -- proposals ----------------------------------------------------------------------------
    def candidate(self, i: int, rng: np.random.Generator, obstacle: bool | None = None) -> np.ndarray:
        """A new position for beetle ``i`` in the current phase."""
        s = self.state
        if s.phase == "init":
            return self.lb + (self.ub - self.lb) * rng.random(self.dim)
        kind = self.group(i)
        worst = s.x[int(np.argmax(s.fit))] if kind == "roller" else None
        points = (s.px[i], s.xx[i], worst, s.local_best, s.best_x, self.lb, self.ub)
        c = self.origin()
        if c is None:
            return self._move(kind, rng, obstacle, *points)
        moved = self._move(kind, rng, obstacle, *(None if p is None else p - c for p in points))
        return np.clip(moved + c, self.lb, self.ub)

    def _move(self, kind, rng, obstacle, px, xx, worst, local_best, best_x, lb, ub) -> np.ndarray:
        """One update rule in the coordinates the arguments are given in (Eq. 16-22)."""
        if kind == "roller":
            if obstacle is None:
                obstacle = self.draw_obstacle(rng)
            if not obstacle:  # Eq. 16
                rng.random()  # DBO.m draws r1 here and never uses it: kept so the streams match
                alpha = 1.0 if rng.random() > LAMBDA_REVERSE else -1.0
                new = px + B_LIGHT * np.abs(px - worst) + alpha * K_DEFLECTION * xx
            else:  # Eq. 17, theta from 1..180 deg (tan at 90 and 180 deg as computed, as DBO.m)
                theta = int(rng.integers(1, 181)) * np.pi / 180
                new = px + np.tan(theta) * np.abs(px - xx)
            return np.clip(new, lb, ub)
        if kind == "brood":  # Eq. 18-19
            lo, hi = self._ends(local_best, lb, ub)  # Lb* = X*(1-R), Ub* = X*(1+R) inside [lb, ub]
            new = local_best + (rng.random(px.size) * (px - lo) + rng.random(px.size) * (px - hi))
            if self.reference_bounds:
                return np.minimum(np.maximum(new, lo), hi)  # DBO.m's Bounds(): Ub* wins if Lb* > Ub*
            return np.clip(new, np.minimum(lo, hi), np.maximum(lo, hi))
        if kind == "small":  # Eq. 20-21
            lo, hi = self._ends(best_x, lb, ub)
            new = px + (rng.standard_normal() * (px - lo) + rng.random(px.size) * (px - hi))
            return np.clip(new, lb, ub)
        # thief, Eq. 22
        g = rng.standard_normal(px.size)
        new = best_x + S_THIEF * g * (np.abs(px - local_best) + np.abs(px - best_x))
        return np.clip(new, lb, ub)

    def _ends(self, centre: np.ndarray, lb: np.ndarray, ub: np.ndarray):
        """Eq. 18 / Eq. 21: centre*(1-R) and centre*(1+R), each clamped to [lb, ub]."""
        return np.clip(centre * (1 - self.r), lb, ub), np.clip(centre * (1 + self.r), lb, ub)

    @staticmethod
    def draw_obstacle(rng: np.random.Generator) -> bool:
        """'Obstacle ahead' (Eq. 17 instead of 16); ``ask()`` draws it once per generation, as DBO.m."""
        return bool(rng.random() >= P_NO_OBSTACLE)

    def ask(self) -> np.ndarray:
        slots = self.phase_slots()
        obstacle = self.draw_obstacle(self.rng) if self.state.phase == "roll" else None
        return np.array([self.candidate(i, self.rng, obstacle) for i in slots]).reshape(len(slots), self.dim)

    # -- tell ---------------------------------------------------------------------------------
    def tell(self, positions, values) -> None:
        """Record the evaluated positions of the current phase (in ``phase_slots()`` order)."""
        s = self.state
        slots = list(self.phase_slots())
        positions = np.asarray(positions, float).reshape(len(slots), self.dim)
        values = np.asarray(values, float).ravel()
        if values.size != len(slots):
            raise ValueError(f"DBO phase {s.phase!r} expects {len(slots)} values, got {values.size}")
        values = np.where(np.isfinite(values), values, np.inf)  # failed = worst
        if s.phase == "init":
            s.x, s.fit = positions.copy(), values.copy()
            s.px, s.pfit, s.xx = positions.copy(), values.copy(), positions.copy()
            k = int(np.argmin(values))
            s.best_x, s.best_f = positions[k].copy(), float(values[k])
            s.t, s.phase = 1, "roll"
            return
        s.x[slots], s.fit[slots] = positions, values
        if s.phase == "roll":
            s.local_best = s.x[int(np.argmin(s.fit))].copy()  # X*: best current position
            s.phase = "rest"
            return
        # end of generation: personal-best memory (greedy selection) and the global best
        s.xx = s.px.copy()
        better = s.fit < s.pfit
        s.px[better], s.pfit[better] = s.x[better], s.fit[better]
        k = int(np.argmin(s.pfit))
        if s.pfit[k] < s.best_f:
            s.best_f, s.best_x = float(s.pfit[k]), s.px[k].copy()
        s.t, s.phase = s.t + 1, "roll"

    def minimize(self, func, n_generations: int | None = None) -> tuple[np.ndarray, float, list[float]]:
        """Run to T_max (or ``n_generations``); returns (best x, best f, best-so-far per generation)."""
        curve = []
        while self.state.t <= (n_generations or self.max_iter):
            phase = self.state.phase
            xs = self.ask()
            self.tell(xs, [func(x) for x in xs])
            if phase == "rest":
                curve.append(self.state.best_f)
        return self.state.best_x.copy(), self.state.best_f, curve
