"""3D A*, Theta* and Lazy Theta* on the 26-neighbour voxel grid, with Euclidean edge costs.

* A* (Hart, Nilsson, Raphael 1968) with f = g + h, g the path cost from the start and h the Euclidean
  distance to the goal (paper Eqs. 26-27); optimal on the grid since h is consistent.
* Theta* (Nash, Daniel, Koenig, Felner 2007, "Theta*: any-angle path planning on grids"): when a
  neighbour s' of the expanded vertex s is seen from parent(s), it inherits that parent
  ("path 2"), otherwise it goes through s ("path 1"). One line-of-sight check per neighbour update.
* Lazy Theta* (Nash, Koenig, Tovey 2010, "Lazy Theta*: any-angle path planning and path length
  analysis in 3D"): path 2 is assumed without checking; the one line-of-sight check happens when
  a vertex is expanded (SetVertex), falling back to its best closed visible neighbour - about one
  check per expansion.

Corner cutting: with it off (the Moving AI convention) a move needs every voxel of its bounding box
free, which is what the line-of-sight test of that move says; with it on only the target voxel must
be free. The cores are numba-compiled loops over flat arrays; ``GridPlanner`` keeps the search
arrays between queries and resets only what a query touched.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np

from auvid.planning._jit import njit
from auvid.planning.los import line_of_sight

PLANNERS = {"astar": 0, "theta": 1, "lazy_theta": 2}
PLANNER_LABELS = {"astar": "3D-A*", "theta": "3D-Theta*", "lazy_theta": "3D-Lazy-Theta*"}


class NoRouteError(RuntimeError):
    """The goal cannot be reached from the start through free voxels."""


def _neighbour_tables(spacing):
    """The 26 offsets, their Euclidean costs and the voxels of each move's bounding box."""
    offsets = np.array([(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                        if (a, b, c) != (0, 0, 0)], dtype=np.int64)
    costs = np.sqrt(((offsets * np.asarray(spacing, float)) ** 2).sum(axis=1))
    box = np.zeros((26, 7, 3), dtype=np.int64)  # the box minus the origin voxel (target included)
    box_n = np.zeros(26, dtype=np.int64)
    for n, o in enumerate(offsets):
        cells = [(a, b, c) for a in {0, o[0]} for b in {0, o[1]} for c in {0, o[2]}
                 if (a, b, c) != (0, 0, 0)]
        box_n[n] = len(cells)
        box[n, : len(cells)] = cells
    return offsets, costs, box, box_n


@njit(cache=True)
def _dist(n1, n2, ny, nz, sx, sy, sz):
    i1, j1, k1 = n1 // (ny * nz), (n1 // nz) % ny, n1 % nz
    i2, j2, k2 = n2 // (ny * nz), (n2 // nz) % ny, n2 % nz
    return np.sqrt(((i1 - i2) * sx) ** 2 + ((j1 - j2) * sy) ** 2 + ((k1 - k2) * sz) ** 2)


@njit(cache=True)
def _los(blocked, ny, nz, n1, n2):
    return line_of_sight(blocked, ny, nz, n1 // (ny * nz), (n1 // nz) % ny, n1 % nz,
                         n2 // (ny * nz), (n2 // nz) % ny, n2 % nz)


@njit(cache=True)
def _visible_neighbours(blocked, nx, ny, nz, node, offsets, box, box_n, corner_cutting, out):
    """Write the indices (0..25) of the moves allowed from ``node`` into ``out``; return how many."""
    i, j, k = node // (ny * nz), (node // nz) % ny, node % nz
    count = 0
    for n in range(26):
        a, b, c = i + offsets[n, 0], j + offsets[n, 1], k + offsets[n, 2]
        if a < 0 or a >= nx or b < 0 or b >= ny or c < 0 or c >= nz:
            continue
        if corner_cutting:
            if blocked[(a * ny + b) * nz + c]:
                continue
        else:
            ok = True
            for m in range(box_n[n]):
                if blocked[((i + box[n, m, 0]) * ny + j + box[n, m, 1]) * nz + k + box[n, m, 2]]:
                    ok = False
                    break
            if not ok:
                continue
        out[count] = n
        count += 1
    return count


@njit(cache=True)
def _search(blocked, nx, ny, nz, sx, sy, sz, start, goal, algo, corner_cutting,
            offsets, costs, box, box_n, g, parent, closed):
    """One query. Returns (found, expansions, los_checks, path nodes goal->start, touched nodes).

    ``g`` (inf), ``parent`` (-1) and ``closed`` (0) come in reset; the caller resets the touched
    entries afterwards.
    """
    stride = np.empty(26, dtype=np.int64)
    for n in range(26):
        stride[n] = (offsets[n, 0] * ny + offsets[n, 1]) * nz + offsets[n, 2]
    nbr = np.empty(26, dtype=np.int64)
    touched = [start]
    g[start] = 0.0
    parent[start] = start
    h0 = _dist(start, goal, ny, nz, sx, sy, sz)
    heap = [(h0, 0.0, start)]  # (f, -g: prefer deeper nodes on ties, node)
    expansions = 0
    los_checks = 0
    found = False
    while len(heap) > 0:
        _, _, s = heapq.heappop(heap)
        if closed[s]:
            continue  # a stale entry: s was reached more cheaply and expanded already
        count = _visible_neighbours(blocked, nx, ny, nz, s, offsets, box, box_n, corner_cutting, nbr)
        if algo == 2 and parent[s] != s:
            # Lazy Theta* SetVertex: verify the assumed parent; else the best closed neighbour.
            los_checks += 1
            if not _los(blocked, ny, nz, parent[s], s):
                best = np.inf
                for m in range(count):
                    q = s + stride[nbr[m]]
                    if closed[q] and g[q] + costs[nbr[m]] < best:
                        best = g[q] + costs[nbr[m]]
                        parent[s] = q
                g[s] = best
        expansions += 1
        if s == goal:
            found = True
            break
        closed[s] = 1
        ps = parent[s]
        for m in range(count):
            q = s + stride[nbr[m]]
            if closed[q]:
                continue
            if g[q] == np.inf:
                touched.append(q)
            g_old = g[q]
            if algo == 0:
                cand, cand_parent = g[s] + costs[nbr[m]], s
            elif algo == 2 or ps == s:
                # Lazy Theta* path 2 unchecked (and any planner from the start: a plain move)
                if ps == s:
                    cand, cand_parent = g[s] + costs[nbr[m]], s
                else:
                    cand, cand_parent = g[ps] + _dist(ps, q, ny, nz, sx, sy, sz), ps
            else:
                los_checks += 1
                if _los(blocked, ny, nz, ps, q):  # Theta* path 2
                    cand, cand_parent = g[ps] + _dist(ps, q, ny, nz, sx, sy, sz), ps
                else:  # path 1
                    cand, cand_parent = g[s] + costs[nbr[m]], s
            if cand < g_old:
                g[q] = cand
                parent[q] = cand_parent
                heapq.heappush(heap, (cand + _dist(q, goal, ny, nz, sx, sy, sz), -cand, q))
    path = [goal]
    if found:
        node = goal
        while parent[node] != node:
            node = parent[node]
            path.append(node)
    return found, expansions, los_checks, np.array(path, dtype=np.int64), np.array(touched)


@dataclass
class PlanResult:
    """A planned route in grid indices, with the search's counters."""

    planner: str
    path: np.ndarray  # (n, 3) voxel indices, start first
    length: float  # sum of the segments' Euclidean lengths in world units (spacing applied)
    expansions: int
    los_checks: int
    time_s: float
    extra: dict = field(default_factory=dict)


class GridPlanner:
    """The three planners over one occupancy grid; reuse it for many queries on the same grid."""

    def __init__(self, blocked: np.ndarray, spacing=(1.0, 1.0, 1.0), corner_cutting: bool = False):
        blocked = np.asarray(blocked)
        if blocked.ndim != 3:
            raise ValueError(f"occupancy grid must be 3D, got shape {blocked.shape}")
        spacing = tuple(float(s) for s in spacing)
        if len(spacing) != 3 or min(spacing) <= 0 or not np.all(np.isfinite(spacing)):
            raise ValueError(f"grid spacing must be three positive numbers, got {spacing}")
        self.shape = blocked.shape
        self.spacing = spacing
        self.corner_cutting = bool(corner_cutting)
        self.blocked = np.ascontiguousarray(blocked, dtype=np.uint8).ravel()
        self._tables = _neighbour_tables(spacing)
        n = self.blocked.size
        self._g = np.full(n, np.inf)
        self._parent = np.full(n, -1, dtype=np.int64)
        self._closed = np.zeros(n, dtype=np.uint8)

    def _node(self, point, name: str) -> int:
        p = np.asarray(point)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or np.any(p != np.round(p)):
            raise ValueError(f"{name} {tuple(np.ravel(point))} is not a voxel index (i, j, k)")
        i, j, k = (int(v) for v in p)
        nx, ny, nz = self.shape
        if not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
            raise ValueError(f"{name} {(i, j, k)} is outside the grid of shape {self.shape}")
        node = (i * ny + j) * nz + k
        if self.blocked[node]:
            raise ValueError(f"{name} {(i, j, k)} is inside an obstacle (blocked voxel)")
        return node

    def plan(self, start, goal, planner: str = "lazy_theta") -> PlanResult:
        if planner not in PLANNERS:
            raise ValueError(f"unknown planner {planner!r}; choose one of {sorted(PLANNERS)}")
        s, t = self._node(start, "start"), self._node(goal, "goal")
        nx, ny, nz = self.shape
        t0 = time.perf_counter()
        found, expansions, los_checks, nodes, touched = _search(
            self.blocked, nx, ny, nz, *self.spacing, s, t, PLANNERS[planner], self.corner_cutting,
            *self._tables, self._g, self._parent, self._closed)
        elapsed = time.perf_counter() - t0
        self._g[touched] = np.inf
        self._parent[touched] = -1
        self._closed[touched] = 0
        if not found:
            raise NoRouteError(
                f"no route from {tuple(start)} to {tuple(goal)} through free voxels "
                f"({planner}, {expansions} voxels reachable)")
        idx = np.stack(np.unravel_index(nodes[::-1], self.shape), axis=1)
        return PlanResult(planner, idx, path_length(idx, self.spacing), int(expansions),
                          int(los_checks), elapsed)

    def line_of_sight(self, a, b) -> bool:
        ny, nz = self.shape[1:]
        return bool(line_of_sight(self.blocked, ny, nz, *(int(v) for v in a), *(int(v) for v in b)))


def path_length(path: np.ndarray, spacing=(1.0, 1.0, 1.0)) -> float:
    seg = np.diff(np.asarray(path, float), axis=0) * np.asarray(spacing, float)
    return float(np.sqrt((seg**2).sum(axis=1)).sum())


def turning_points(path: np.ndarray) -> np.ndarray:
    """The path's waypoints: start, every vertex where the direction changes, goal."""
    path = np.asarray(path)
    if len(path) <= 2:
        return path
    d = np.diff(path, axis=0)
    keep = [0]
    for n in range(1, len(path) - 1):
        if np.any(np.cross(d[n - 1], d[n]) != 0) or np.dot(d[n - 1], d[n]) <= 0:
            keep.append(n)
    keep.append(len(path) - 1)
    return path[keep]


def plan(blocked, start, goal, planner="lazy_theta", spacing=(1.0, 1.0, 1.0),
         corner_cutting=False) -> PlanResult:
    """Plan once on ``blocked`` (3D bool array); see ``GridPlanner`` for repeated queries."""
    return GridPlanner(blocked, spacing, corner_cutting).plan(start, goal, planner)
