"""``DBOSampler``: the Dung Beetle Optimizer as an Optuna sampler whose population lives in storage.

Self-contained (depends on optuna, numpy and ``auvid.tuning.dbo`` only) so it can be published on
OptunaHub. Design, after Optuna's own CMA-ES and NSGA-II samplers:

* Float, int and log-scaled parameters are searched in centred coordinates z in [-1, 1]^d
  (log params in log space, ints over [low - step/2, high + step/2] then rounded). The box centre
  is the origin DBO's Eq. 18 pulls towards, so the paper's algorithm (``centre="origin"``, the
  default) is pulled to the middle of the box, never to a corner (e.g. the smallest learning
  rate); ``centre="centroid"`` removes the pull (see ``auvid.tuning.dbo``). Categorical and
  single-valued parameters go to an independent fallback sampler (``RandomSampler`` by default).
* The population state (``auvid.tuning.dbo.DBOState``) is a study system attribute; each trial
  carries its generation, phase, beetle slot and continuous position as trial system attributes.
  Every worker process on the same RDB/journal storage reads the same state, so they cooperate
  on one population.
* A phase (init, roll, rest - see ``dbo.py``) advances when every beetle slot of that phase has a
  finished *primary* trial (its lowest-numbered trial). The next ask by any worker then tells the
  primaries to DBO and stores the new state. The tell uses a fixed set of trials, so two workers
  racing to advance compute the same state and the overwrite is harmless.
* More workers than free slots: the extra trial draws another candidate for the slot with the
  fewest trials. It is a normal trial of the study (counted, best value kept by Optuna) but does
  not enter the population. Trials are never lost or duplicated: each is one Optuna trial.
* FAIL trials, and PRUNED trials without a reported value, count as the worst value (+inf when
  minimising): never kept as a personal or global best, and they let the phase advance. A trial a
  multi-fidelity schedule stopped (PRUNED with intermediate values) counts as behind every trial
  that went further, and by its last score among those stopped at the same step
  (``stopped_fitness``): the order Optuna's TPE gives pruned trials. A RUNNING trial orphaned by a killed
  worker blocks its phase until it is marked FAIL (Optuna's heartbeat does this; the ``auvid
  tune`` stage also fails stale trials on resume).
* Reproducible: a candidate's random numbers come from ``(seed, generation, phase, slot,
  trial number)``, so one sequential worker with a seed gives the same study every run. The seed
  is stored with the state: later workers adopt it.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from typing import Any

import numpy as np
import optuna
from optuna.distributions import (
    BaseDistribution,
    CategoricalDistribution,
    FloatDistribution,
    IntDistribution,
)
from optuna.samplers import BaseSampler, RandomSampler
from optuna.study import StudyDirection
from optuna.trial import FrozenTrial, TrialState

from auvid.tuning.dbo import CENTRES, DBO, PHASES, DBOState

ATTR = "dbo:"  # prefix of every system attribute this sampler writes
_FINISHED = (TrialState.COMPLETE, TrialState.FAIL, TrialState.PRUNED)


# -- encoding: parameter value <-> centred coordinate z in [-1, 1] --------------------------------
def _span(dist: BaseDistribution) -> tuple[float, float, bool]:
    """(low, high, log) of the continuous interval that z = -1 .. 1 maps onto."""
    if isinstance(dist, IntDistribution):
        half = 0.5 * dist.step
        return dist.low - half, dist.high + half, dist.log
    return dist.low, dist.high, dist.log


def decode(z: float, dist: BaseDistribution) -> float | int:
    """The parameter value at centred coordinate ``z`` (clipped into the distribution)."""
    low, high, log = _span(dist)
    u = (float(np.clip(z, -1.0, 1.0)) + 1.0) / 2.0
    if u <= 0.0 or u >= 1.0:  # the ends exactly (exp(log(x)) is not always x)
        v = low if u <= 0.0 else high
    elif log:
        v = math.exp(math.log(low) + u * (math.log(high) - math.log(low)))
    else:
        v = low + u * (high - low)
    step = getattr(dist, "step", None)
    if step is not None and not (isinstance(dist, IntDistribution) and dist.log):
        v = dist.low + round((v - dist.low) / step) * step
    v = min(max(v, dist.low), dist.high)
    return int(round(v)) if isinstance(dist, IntDistribution) else float(v)


def encode(value: float, dist: BaseDistribution) -> float:
    """Inverse of ``decode`` (up to rounding): the centred coordinate of ``value``."""
    low, high, log = _span(dist)
    u = (math.log(value) - math.log(low)) / (math.log(high) - math.log(low)) if log else (value - low) / (high - low)
    return float(np.clip(2.0 * u - 1.0, -1.0, 1.0))


def _numerical(search_space: dict[str, BaseDistribution]) -> dict[str, BaseDistribution]:
    return {n: d for n, d in search_space.items()
            if isinstance(d, FloatDistribution | IntDistribution) and not d.single()}


class DBOSampler(BaseSampler):
    """Dung Beetle Optimizer (Xue & Shen 2023) with its population in the study's storage.

    Args:
        population_size: beetles per generation (the paper tunes with 4; >= 4 keeps every group).
        n_generations: T_max of Eq. 18 (R = 1 - t/T_max); run ``population_size * (n_generations
            + 1)`` trials for the full schedule. Past T_max, R stays 0.
        seed: makes the study reproducible (sequential workers); stored with the population.
        search_space: fixed distributions; default: the intersection of finished trials' spaces
            (then the first trial is sampled by the fallback sampler, as CMA-ES does).
        independent_sampler: for categorical / conditional parameters (default RandomSampler).
        centre: ``"origin"`` (default, the paper's DBO: the update rules pull towards the centre
            of the search box) or ``"centroid"`` (the rules run in coordinates centred on the
            population's centroid, re-centred each generation: no pull towards a fixed point).
        reference_bounds: brood-ball clamping of the authors' ``DBO.m`` (default) or, False, the
            ordered interval (see ``auvid.tuning.dbo.DBO``).
    """

    def __init__(self, population_size: int = 30, n_generations: int = 100, seed: int | None = None,
                 search_space: dict[str, BaseDistribution] | None = None,
                 independent_sampler: BaseSampler | None = None, centre: str = "origin",
                 reference_bounds: bool = True) -> None:
        if centre not in CENTRES:
            raise ValueError(f"DBOSampler centre={centre!r}: choose one of {list(CENTRES)}")
        if population_size < 1 or n_generations < 1:
            raise ValueError(f"DBOSampler needs population_size >= 1 and n_generations >= 1, "
                             f"got {population_size}, {n_generations}")
        self._pop = int(population_size)
        self._n_gen = int(n_generations)
        self._centre, self._reference_bounds = centre, bool(reference_bounds)
        self._seed = int(np.random.SeedSequence(seed).generate_state(1)[0]) if seed is None else int(seed)
        self._fixed_space = search_space
        self._independent = independent_sampler or RandomSampler(seed=seed)
        self._intersection = optuna.search_space.IntersectionSearchSpace(include_pruned=True)
        self._cache: dict[tuple[int, str], tuple[str, DBO]] = {}
        self._tags: dict[tuple, str] = {}
        self._lock = threading.RLock()

    # -- BaseSampler API ------------------------------------------------------------------------
    def reseed_rng(self) -> None:
        self._independent.reseed_rng()

    def infer_relative_search_space(self, study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        if self._fixed_space is not None:
            return dict(self._fixed_space)
        return self._intersection.calculate(study)

    def sample_independent(self, study, trial: FrozenTrial, param_name: str,
                           param_distribution: BaseDistribution) -> Any:
        _single_objective(study)
        return self._independent.sample_independent(study, trial, param_name, param_distribution)

    def sample_relative(self, study, trial: FrozenTrial,
                        search_space: dict[str, BaseDistribution]) -> dict[str, Any]:
        _single_objective(study)
        params = {n: self._independent.sample_independent(study, trial, n, d)
                  for n, d in search_space.items() if isinstance(d, CategoricalDistribution)}
        space = _numerical(search_space)
        if not space:
            return params
        with self._lock:
            z = self._ask(study, trial, space)
        params.update({name: decode(zi, dist) for zi, (name, dist) in zip(z, space.items(), strict=False)})
        return params

    def free_slots(self, study) -> int:
        """How many trials the study can usefully run at once now: the beetles of the current
        phase that have no trial yet (or of the next phase, once the current one is finished).
        A batch-parallel runner asks this many; more would duplicate a beetle."""
        space = _numerical(self.infer_relative_search_space(study, None))
        if not space:
            return self._pop
        with self._lock:
            tag, dim = self._tag(space), len(space)
            dbo, _seed, start = self._load(study, tag, dim)
            by_slot = self._phase_trials(study, tag, dbo, start)
            if all(ts and ts[0].state in _FINISHED for ts in by_slot.values()):
                nxt = {"init": "roll", "roll": "rest", "rest": "roll"}[dbo.state.phase]
                return len(dbo.phase_slots(nxt))
            return sum(1 for ts in by_slot.values() if not ts)

    # -- population in storage ------------------------------------------------------------------
    def _tag(self, space: dict[str, BaseDistribution]) -> str:
        """Names this population: the search space, the schedule and the variant of the algorithm
        (a new space or variant = a new population)."""
        key = tuple(sorted(space.items()))
        if key not in self._tags:
            text = json.dumps([[n, optuna.distributions.distribution_to_json(d)] for n, d in key]
                              + [self._pop, self._n_gen, self._centre, self._reference_bounds])
            self._tags[key] = hashlib.sha1(text.encode()).hexdigest()[:10]
        return self._tags[key]

    def _load(self, study, tag: str, dim: int) -> tuple[DBO, int]:
        raw = study._storage.get_study_system_attrs(study._study_id).get(f"{ATTR}{tag}:state")
        key = (study._study_id, tag)
        if raw is None:
            return self._new_dbo(dim, DBOState()), self._seed, 0
        version = f"{raw['t']}:{raw['phase']}"
        cached = self._cache.get(key)
        if cached is not None and cached[0] == version:
            return cached[1], int(raw["seed"]), int(raw["start"])
        dbo = self._new_dbo(dim, DBOState.from_dict(raw, self._pop, dim))
        self._cache[key] = (version, dbo)
        return dbo, int(raw["seed"]), int(raw["start"])

    def _new_dbo(self, dim: int, state: DBOState) -> DBO:
        return DBO(-np.ones(dim), np.ones(dim), pop=self._pop, max_iter=self._n_gen, state=state,
                   centre=self._centre, reference_bounds=self._reference_bounds)

    def _store(self, study, tag: str, dbo: DBO, seed: int, prev_start: int) -> None:
        # Trials that can still be tagged with the new phase: those unfinished now, and later
        # ones. Trials before ``prev_start`` were finished already (finished is final).
        trials = study._storage.get_all_trials(study._study_id, deepcopy=False)
        if not (len(trials) > prev_start and trials[prev_start].number == prev_start):
            prev_start = 0
        start = next((t.number for t in trials[prev_start:] if t.state not in _FINISHED), len(trials))
        data = dbo.state.to_dict() | {"seed": seed, "start": start}
        study._storage.set_study_system_attr(study._study_id, f"{ATTR}{tag}:state", data)
        self._cache[(study._study_id, tag)] = (f"{data['t']}:{data['phase']}", dbo)

    def _phase_trials(self, study, tag: str, dbo: DBO, start: int) -> dict[int, list[FrozenTrial]]:
        """Trials of the current (generation, phase), by beetle slot, lowest number first."""
        g, phase = dbo.state.t, dbo.state.phase
        by_slot: dict[int, list[FrozenTrial]] = {i: [] for i in dbo.phase_slots()}
        trials = study._storage.get_all_trials(study._study_id, deepcopy=False)
        for t in trials[start:] if len(trials) > start and trials[start].number == start else trials:
            a = t.system_attrs.get(ATTR + "trial")
            if a and a["tag"] == tag and a["gen"] == g and a["phase"] == phase:
                by_slot.setdefault(int(a["slot"]), []).append(t)
        for trials in by_slot.values():
            trials.sort(key=lambda t: t.number)
        return by_slot

    def _ask(self, study, trial: FrozenTrial, space: dict[str, BaseDistribution]) -> np.ndarray:
        tag, dim = self._tag(space), len(space)
        dbo, seed, start = self._load(study, tag, dim)
        by_slot = self._phase_trials(study, tag, dbo, start)
        while all(ts and ts[0].state in _FINISHED for ts in by_slot.values()):
            self._tell(study, dbo, by_slot)
            self._store(study, tag, dbo, seed, start)
            dbo, seed, start = self._load(study, tag, dim)
            by_slot = self._phase_trials(study, tag, dbo, start)
        free = [i for i, ts in by_slot.items() if not ts]
        slot = free[0] if free else min(by_slot, key=lambda i: (len(by_slot[i]), i))
        g, phase = dbo.state.t, dbo.state.phase
        phase_id = PHASES.index(phase)
        obstacle = None
        if phase == "roll":  # one draw per generation for all rollers, as in the reference
            obstacle = dbo.draw_obstacle(np.random.default_rng([seed, g, phase_id, 2**31]))
        rng = np.random.default_rng([seed, g, phase_id, slot, trial.number])
        z = dbo.candidate(slot, rng, obstacle)
        study._storage.set_trial_system_attr(trial._trial_id, ATTR + "trial", {
            "tag": tag, "gen": g, "phase": phase, "slot": slot, "x": [float(v) for v in z]})
        return z

    @staticmethod
    def _tell(study, dbo: DBO, by_slot: dict[int, list[FrozenTrial]]) -> None:
        sign = 1.0 if study.direction == StudyDirection.MINIMIZE else -1.0
        slots = list(dbo.phase_slots())
        primaries = [by_slot[i][0] for i in slots]
        xs = np.array([t.system_attrs[ATTR + "trial"]["x"] for t in primaries], float)
        dbo.tell(xs, [fitness(t, sign) for t in primaries])


STOPPED_PENALTY = 1e9  # larger than any score: a stopped trial ranks behind every longer one


def stopped_fitness(value: float, last_step: int) -> float:
    """The fitness DBO is told for a trial stopped after reporting ``value`` at ``last_step``
    (minimised): ``STOPPED_PENALTY / last_step + value``. It ranks behind every completed trial and
    every trial stopped at a later step (it lost a promotion, or never reached the budget they
    were scored at), and among trials stopped at the same step by its score, as Optuna's TPE
    orders pruned trials (``optuna.samplers._tpe.sampler._get_pruned_trial_score``). DBO only
    compares fitnesses (``auvid.tuning.dbo.DBO.tell``), so the penalty's size does not matter as
    long as it exceeds every score."""
    return STOPPED_PENALTY / max(int(last_step), 1) + float(value)


def fitness(trial: FrozenTrial, sign: float = 1.0) -> float:
    """What DBO is told for a finished ``trial`` (minimised; ``sign`` -1 for a maximised study):
    its value if COMPLETE, ``stopped_fitness`` if a schedule stopped it, +inf otherwise."""
    if trial.state == TrialState.COMPLETE and trial.value is not None:
        return sign * trial.value
    if trial.state == TrialState.PRUNED and trial.intermediate_values:
        step, value = max(trial.intermediate_values.items())
        if value is not None and math.isfinite(value):
            return stopped_fitness(sign * value, step)
    return math.inf


def _single_objective(study) -> None:
    if len(study.directions) > 1:
        raise ValueError("DBOSampler supports single-objective studies only")


def population_history(study) -> list[dict[str, Any]]:
    """Per DBO trial: number, generation, phase, slot, state, value (for plots and tests)."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        a = t.system_attrs.get(ATTR + "trial")
        if a:
            rows.append({"number": t.number, "generation": a["gen"], "phase": a["phase"],
                         "slot": a["slot"], "state": t.state.name, "value": t.value})
    return rows


def population_state(study) -> dict[str, Any] | None:
    """The stored DBO state of ``study`` (generation ``t``, ``phase``, ``best_f``, ...); None if none.

    With several populations (the search space changed), the most advanced one.
    """
    attrs = study._storage.get_study_system_attrs(study._study_id)
    states = [v for k, v in attrs.items() if k.startswith(ATTR) and k.endswith(":state")]
    return max(states, key=lambda s: (s["t"], PHASES.index(s["phase"])), default=None)
