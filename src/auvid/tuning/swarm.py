"""The swarm optimisers of the paper's Figure 9 that no maintained library here provides.

niapy 2.7 has PSO, GWO and HHO (used as they are, see ``comparison.py``); mealpy, which has the rest,
cannot be installed beside numpy 2. So WOA, SSA, RIME and BWO are written here, each following its
original paper and its authors' reference code. Each is a generator that yields one position at a
time and receives its value back (sequential semantics of the reference codes preserved);
``AskTell`` turns it into an ``ask()`` / ``tell(value)`` object. All minimise over [lb, ub].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator

import numpy as np

Search = Generator[np.ndarray, float, None]


class AskTell:
    """``ask()`` the next position, ``tell(value)`` its value; wraps one of the generators below."""

    def __init__(self, make: Callable[..., Search], lb, ub, pop: int, max_iter: int, seed: int | None):
        self.lb, self.ub = np.asarray(lb, float), np.asarray(ub, float)
        self._gen = make(self.lb, self.ub, pop, max_iter, np.random.default_rng(seed))
        self._next = next(self._gen)

    def ask(self) -> np.ndarray:
        return self._next.copy()

    def tell(self, value: float) -> None:
        value = float(value) if np.isfinite(value) else math.inf
        try:
            self._next = self._gen.send(value)
        except StopIteration:  # ran its full schedule: keep proposing uniform random points
            self._next = self.lb + (self.ub - self.lb) * np.random.default_rng().random(self.lb.size)


def _init(lb, ub, pop, rng) -> Search:
    """Uniform random initial population, evaluated one by one; returns (X, fitness)."""
    x = lb + (ub - lb) * rng.random((pop, lb.size))
    fit = np.empty(pop)
    for i in range(pop):
        fit[i] = yield x[i]
    return x, fit


def woa(lb, ub, pop, max_iter, rng) -> Search:
    """Whale Optimization Algorithm: Mirjalili & Lewis (2016), Adv. Eng. Softw. 95, 51-67."""
    x, fit = yield from _init(lb, ub, pop, rng)
    k = int(np.argmin(fit))
    best, best_f = x[k].copy(), fit[k]
    for t in range(max_iter):
        a = 2.0 - 2.0 * t / max_iter  # decreases linearly 2 -> 0 (Eq. 2.3)
        for i in range(pop):
            A = 2 * a * rng.random() - a
            C = 2 * rng.random()
            l = rng.uniform(-1, 1)
            if rng.random() < 0.5:
                ref = best if abs(A) < 1 else x[rng.integers(pop)]  # encircle (Eq. 2.2) / search (Eq. 2.8)
                x[i] = ref - A * np.abs(C * ref - x[i])
            else:  # bubble-net spiral, b = 1 (Eq. 2.5)
                x[i] = np.abs(best - x[i]) * math.exp(l) * math.cos(2 * math.pi * l) + best
            x[i] = np.clip(x[i], lb, ub)
            fit[i] = yield x[i]
            if fit[i] < best_f:
                best, best_f = x[i].copy(), fit[i]


def ssa(lb, ub, pop, max_iter, rng, producers: float = 0.2, scouts: float = 0.1,
        safety: float = 0.8) -> Search:
    """Sparrow Search Algorithm: Xue & Shen (2020), Syst. Sci. Control Eng. 8, 22-34
    (with the personal-best memory of the authors' reference code)."""
    x, fit = yield from _init(lb, ub, pop, rng)
    px, pfit = x.copy(), fit.copy()
    n_prod = max(1, round(producers * pop))
    n_scout = max(1, round(scouts * pop))
    k = int(np.argmin(fit))
    best, best_f = x[k].copy(), fit[k]
    for _ in range(max_iter):
        order = np.argsort(pfit)
        worst = px[order[-1]].copy()
        worst_f = pfit[order[-1]]
        r2 = rng.random()
        for rank, i in enumerate(order[:n_prod]):  # producers (Eq. 3)
            if r2 < safety:
                x[i] = px[i] * math.exp(-(rank + 1) / (rng.random() * max_iter + 1e-12))
            else:
                x[i] = px[i] + rng.standard_normal()
            x[i] = np.clip(x[i], lb, ub)
            fit[i] = yield x[i]
        lead = x[order[:n_prod][int(np.argmin(fit[order[:n_prod]]))]].copy()  # best producer now
        for rank, i in enumerate(order[n_prod:], start=n_prod):  # scroungers (Eq. 4)
            if rank + 1 > pop / 2:
                x[i] = rng.standard_normal() * np.exp((worst - px[i]) / (rank + 1) ** 2)
            else:
                a = rng.integers(0, 2, lb.size) * 2 - 1
                x[i] = lead + np.sum(np.abs(px[i] - lead) * a) / lb.size
            x[i] = np.clip(x[i], lb, ub)
            fit[i] = yield x[i]
        for i in rng.permutation(pop)[:n_scout]:  # sparrows aware of danger (Eq. 5)
            if pfit[i] > best_f:
                x[i] = best + rng.standard_normal(lb.size) * np.abs(px[i] - best)
            else:
                x[i] = px[i] + rng.uniform(-1, 1) * np.abs(px[i] - worst) / (pfit[i] - worst_f + 1e-50)
            x[i] = np.clip(x[i], lb, ub)
            fit[i] = yield x[i]
        better = fit < pfit
        px[better], pfit[better] = x[better], fit[better]
        k = int(np.argmin(pfit))
        if pfit[k] < best_f:
            best, best_f = px[k].copy(), pfit[k]


def rime(lb, ub, pop, max_iter, rng, w: int = 5) -> Search:
    """RIME optimizer: Su, Zhao, Heidari et al. (2023), Neurocomputing 532, 183-214."""
    x, fit = yield from _init(lb, ub, pop, rng)
    k = int(np.argmin(fit))
    best, best_f = x[k].copy(), fit[k]
    for t in range(1, max_iter + 1):
        # rime factor (Eq. 3-4) and the soft-rime probability E (Eq. 6)
        factor = (rng.random() - 0.5) * 2 * math.cos(math.pi * t / (max_iter / 10)) * (
            1 - round(t * w / max_iter) / w)
        e = math.sqrt(t / max_iter)
        finite = np.where(np.isfinite(fit), fit, np.nanmax(np.where(np.isfinite(fit), fit, 0)) * 10 + 1)
        rates = finite / (np.linalg.norm(finite) or 1.0)  # normalised rime rates (normr)
        for i in range(pop):
            new = x[i].copy()
            soft = rng.random(lb.size) < e  # soft-rime search (Eq. 5)
            new[soft] = best[soft] + factor * ((ub[soft] - lb[soft]) * rng.random(int(soft.sum())) + lb[soft])
            hard = rng.random(lb.size) < rates[i]  # hard-rime puncture (Eq. 7)
            new[hard] = best[hard]
            new = np.clip(new, lb, ub)
            f = yield new
            if f < fit[i]:  # positive greedy selection
                x[i], fit[i] = new, f
                if f < best_f:
                    best, best_f = new.copy(), f


def _levy(rng, dim: int, beta: float = 1.5) -> np.ndarray:
    sigma = (math.gamma(1 + beta) * math.sin(math.pi * beta / 2)
             / (math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2))) ** (1 / beta)
    return 0.05 * rng.standard_normal(dim) * sigma / np.abs(rng.standard_normal(dim)) ** (1 / beta)


def bwo(lb, ub, pop, max_iter, rng) -> Search:
    """Beluga Whale Optimization: Zhong, Li, Meng (2022), Knowledge-Based Systems 251, 109215."""
    x, fit = yield from _init(lb, ub, pop, rng)
    dim = lb.size
    k = int(np.argmin(fit))
    best, best_f = x[k].copy(), fit[k]
    for t in range(max_iter):
        balance = rng.random(pop) * (1 - t / (2 * max_iter))  # B_f (Eq. 3)
        fall = 0.1 - 0.05 * t / max_iter  # W_f (Eq. 10)
        for i in range(pop):
            r = int(rng.integers(pop))
            if balance[i] > 0.5:  # exploration: swimming in pairs (Eq. 4), as the reference code
                new = x[i].copy()
                perm = rng.permutation(dim)
                r1, r2 = rng.random(), rng.random()
                if dim < 2:
                    pairs = [(0, 0, 0, 0)]
                elif dim <= pop / 5:  # one pair of random dimensions, updated in place
                    pairs = [(perm[0], perm[1], perm[0], perm[1])]
                else:  # floor(dim/5) pairs of consecutive dimensions, from permuted sources
                    # (at least one: the reference's loop is empty for 3 <= dim <= 4 and never moves)
                    pairs = [(2 * j, 2 * j + 1, perm[2 * j], perm[2 * j + 1])
                             for j in range(max(1, dim // 5))]
                lead = x[r, perm[0]]
                for t0, t1, s0, s1 in pairs:
                    new[t0] = x[i, s0] + (lead - x[i, s0]) * (1 + r1) * math.sin(2 * math.pi * r2)
                    if dim >= 2:
                        new[t1] = x[i, s1] + (lead - x[i, s1]) * (1 + r1) * math.cos(2 * math.pi * r2)
            else:  # exploitation: preying with Levy flight (Eq. 6)
                r3, r4 = rng.random(), rng.random()
                c1 = 2 * r4 * (1 - t / max_iter)
                new = r3 * best - r4 * x[i] + c1 * _levy(rng, dim) * (x[r] - x[i])
            new = np.clip(new, lb, ub)
            f = yield new
            if f < fit[i]:
                x[i], fit[i] = new, f
                if f < best_f:
                    best, best_f = new.copy(), f
        for i in range(pop):  # whale fall (Eq. 8-9)
            if balance[i] > fall:
                continue
            r = int(rng.integers(pop))
            r5, r6, r7 = rng.random(), rng.random(), rng.random()
            step = (ub - lb) * math.exp(-2 * fall * pop * t / max_iter)
            new = np.clip(r5 * x[i] - r6 * x[r] + r7 * step, lb, ub)
            f = yield new
            if f < fit[i]:
                x[i], fit[i] = new, f
                if f < best_f:
                    best, best_f = new.copy(), f


SWARMS: dict[str, Callable[..., Search]] = {"woa": woa, "ssa": ssa, "rime": rime, "bwo": bwo}
