"""Dung Beetle Optimizer (DBO) as a pure-numpy ask/tell core.

Xue, J., Shen, B. (2023) "Dung beetle optimizer: a new meta-heuristic algorithm for global
optimization", J. Supercomput. 79, 7305-7336, and the authors' MATLAB reference code; equation
numbers are those of Mei et al. 2024 (Eq. 16-22), which restates the algorithm.

One generation t = 1..T_max has two phases, as in the reference code:

* ``roll``  - the ball-rolling beetles move (Eq. 16 without obstacle, Eq. 17 with one) and are
  evaluated; the best *current* position after this phase is the local best X*.
* ``rest``  - brood balls inside the shrinking region around X* (Eq. 18-19), small beetles foraging
  around the global best X^b (Eq. 20-21) and thieves (Eq. 22) move and are evaluated; then every
  beetle keeps its personal best (greedy selection) and the global best is updated.

Before generation 1 an ``init`` phase evaluates ``pop`` uniform random positions.

Group split.  The reference hard-codes 6 rollers / 6 brood balls / 7 small beetles / 11 thieves of
30 and breaks for populations under 19.  Here the group boundaries are the reference fractions
(0.2, 0.4, 19/30 of the population) rounded half-up, so 30 -> 6/6/7/11 exactly and 4 -> 1/1/1/1
(the paper's population); every group is non-empty from 4 beetles on.

Search region.  Eq. 18/20 scale the region by the position itself (X*(1-R) .. X*(1+R)), which pulls
the search towards the coordinate origin.  The reference then clamps with ``Lb* > Ub*`` for negative
coordinates, which pins every brood ball to X*(1+R); we order the two ends (the region is
X* +- R|X*|), so positive and negative coordinates behave alike (``reference_bounds=True`` keeps
the reference's behaviour for comparison).  Callers choose where the origin lies: the Optuna
sampler searches centred coordinates [-1, 1]^d so the origin is the box centre, not a corner.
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
GROUP_FRACTIONS = (0.2, 0.4, 19 / 30)  # cumulative boundaries rollers|brood|small|thieves

PHASES = ("init", "roll", "rest")


def group_sizes(pop: int) -> tuple[int, int, int, int]:
    """(rollers, brood balls, small beetles, thieves) for a population of ``pop`` beetles."""
    if pop < 1:
        raise ValueError(f"DBO population must be >= 1, got {pop}")
    cuts = [int(np.floor(pop * f + 0.5)) for f in GROUP_FRACTIONS] + [pop]
    cuts = [min(max(c, 0), pop) for c in cuts]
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
            return None if v is None else np.array([_unnum(e) for e in v], float).reshape(shape)

        return cls(
            t=int(data["t"]), phase=str(data["phase"]), best_f=_unnum(data["best_f"]),
            x=arr("x", (pop, dim)), fit=arr("fit", (pop,)), px=arr("px", (pop, dim)),
            pfit=arr("pfit", (pop,)), xx=arr("xx", (pop, dim)), best_x=arr("best_x", (dim,)),
            local_best=arr("local_best", (dim,)),
        )


def _num(v) -> float | str:
    v = float(v)
    return v if np.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


def _unnum(v) -> float:
    return float(v)


class DBO:
    """Ask/tell Dung Beetle Optimizer minimising over the box [lb, ub].

    ``ask()`` returns the positions of the current phase, ``tell(values)`` their values (NaN or
    inf = failed evaluation: treated as the worst possible value, never kept as a best).
    ``candidate(i, rng)`` proposes the position of beetle ``i`` alone, so that parallel workers can
    each draw one (the Optuna sampler does this).
    """

    def __init__(self, lb, ub, pop: int = 30, max_iter: int = 500, seed: int | None = None,
                 reference_bounds: bool = False, state: DBOState | None = None):
        self.lb = np.asarray(lb, float).ravel()
        self.ub = np.asarray(ub, float).ravel()
        if self.lb.shape != self.ub.shape or np.any(self.ub <= self.lb):
            raise ValueError(f"DBO bounds must satisfy lb < ub per axis, got {self.lb}, {self.ub}")
        if max_iter < 1:
            raise ValueError(f"DBO max_iter must be >= 1, got {max_iter}")
        self.dim = self.lb.size
        self.pop = int(pop)
        self.sizes = group_sizes(self.pop)
        self.max_iter = int(max_iter)
        self.reference_bounds = reference_bounds
        self.rng = np.random.default_rng(seed)
        self.state = state or DBOState()
        self._obstacle: bool | None = None  # one draw per generation, as in the reference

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

    # -- proposals ----------------------------------------------------------------------------
    def candidate(self, i: int, rng: np.random.Generator, obstacle: bool | None = None) -> np.ndarray:
        """A new position for beetle ``i`` in the current phase."""
        s, lb, ub = self.state, self.lb, self.ub
        if s.phase == "init":
            return lb + (ub - lb) * rng.random(self.dim)
        kind = self.group(i)
        if kind == "roller":
            if obstacle is None:
                obstacle = rng.random() >= P_NO_OBSTACLE
            worst = s.x[int(np.argmax(s.fit))]
            if not obstacle:  # Eq. 16
                alpha = 1.0 if rng.random() > LAMBDA_REVERSE else -1.0
                new = s.px[i] + B_LIGHT * np.abs(s.px[i] - worst) + alpha * K_DEFLECTION * s.xx[i]
            else:  # Eq. 17, theta drawn from 1..180 degrees; tan(90), tan(180) leave it in place
                theta_deg = int(rng.integers(1, 181))
                if theta_deg in (90, 180):
                    new = s.px[i].copy()
                else:
                    new = s.px[i] + np.tan(np.deg2rad(theta_deg)) * np.abs(s.px[i] - s.xx[i])
            return np.clip(new, lb, ub)
        if kind == "brood":  # Eq. 18-19
            lo, hi = self._ends(s.local_best)  # X*(1-R), X*(1+R) inside [lb, ub]
            new = (s.local_best + rng.random(self.dim) * (s.px[i] - lo)
                   + rng.random(self.dim) * (s.px[i] - hi))
            if self.reference_bounds:
                return self._clip(new, lo, hi)
            return np.clip(new, np.minimum(lo, hi), np.maximum(lo, hi))
        if kind == "small":  # Eq. 20-21 (the ends keep their Eq. 21 order: sign-symmetric)
            lo, hi = self._ends(s.best_x)
            new = s.px[i] + rng.standard_normal() * (s.px[i] - lo) + rng.random(self.dim) * (s.px[i] - hi)
            return np.clip(new, lb, ub)
        # thief, Eq. 22
        g = rng.standard_normal(self.dim)
        new = s.best_x + S_THIEF * g * (np.abs(s.px[i] - s.local_best) + np.abs(s.px[i] - s.best_x))
        return np.clip(new, lb, ub)

    def _ends(self, centre: np.ndarray):
        """Eq. 18 / Eq. 21: centre*(1-R) and centre*(1+R), each clamped to [lb, ub]."""
        return (np.clip(centre * (1 - self.r), self.lb, self.ub),
                np.clip(centre * (1 + self.r), self.lb, self.ub))

    @staticmethod
    def _clip(x, lo, hi):
        # the reference's Bounds(): raise below lo, then lower above hi (hi wins if lo > hi)
        return np.minimum(np.maximum(x, lo), hi)

    def draw_obstacle(self, rng: np.random.Generator) -> bool:
        """The reference draws 'obstacle ahead' once per generation for all rollers."""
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
