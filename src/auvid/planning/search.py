"""3D A*, Theta* and Lazy Theta* on the 26-neighbour voxel grid, with Euclidean edge costs.

* A* (Hart, Nilsson, Raphael 1968) with f = g + h, g the path cost from the start (paper Eqs. 26-27).
  Its default heuristic is the octile distance below: the exact cost of a shortest 26-neighbour path
  through free space, so it is admissible and consistent (A* stays optimal) and much tighter than
  the Euclidean distance, which A* can still use (``heuristic="euclidean"``).
* Theta* (Nash, Daniel, Koenig, Felner 2007, "Theta*: any-angle path planning on grids"): when a
  neighbour s' of the expanded vertex s is seen from parent(s), it inherits that parent
  ("path 2"), otherwise it goes through s ("path 1"). One line-of-sight check per neighbour update.
* Lazy Theta* (Nash, Koenig, Tovey 2010, "Lazy Theta*: any-angle path planning and path length
  analysis in 3D"): path 2 is assumed without checking; the one line-of-sight check happens when
  a vertex is expanded (SetVertex), falling back to its best closed visible neighbour - about one
  check per expansion.

Both any-angle planners default to the Euclidean distance, a lower bound on the cost of their
paths: a straight segment off the 26 grid directions is shorter than the octile distance between
its ends, so with the octile heuristic (an option) they become greedier - several times fewer
expansions for paths up to about 1 % longer (``benchmarks/planning.py`` measures both).

Corner cutting: with it off (the Moving AI convention) a move needs every voxel of its bounding box
free, which is what the line-of-sight test of that move says; with it on only the target voxel must
be free. The cores are numba-compiled loops over flat arrays.

Memory: per voxel the planner keeps the occupancy grid (1 byte, read in place, not copied) and one
``int32`` slot (4 bytes): -1, or the index of the voxel in the search's compact arrays, which hold
node, g, parent and closed flag (17 bytes) only for the voxels a query touches, and are dropped
after it. 5 bytes per voxel where a dense layout (g, parent, closed, a copy of the grid) took 18.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np

from auvid._jit import njit
from auvid.planning.los import line_of_sight

PLANNERS = {"astar": 0, "theta": 1, "lazy_theta": 2}
PLANNER_LABELS = {"astar": "3D-A*", "theta": "3D-Theta*", "lazy_theta": "3D-Lazy-Theta*"}
HEURISTICS = {"octile": 0, "euclidean": 1}
# The heuristic each planner uses unless told otherwise (conf/plan/default.yaml: plan.heuristic).
DEFAULT_HEURISTIC = {"astar": "octile", "theta": "euclidean", "lazy_theta": "euclidean"}
# Bytes the search holds per touched voxel (node int32, g float64, parent int32, closed uint8) and
# per entry of its open list (f, -g, node).
TOUCHED_BYTES = 4 + 8 + 4 + 1
HEAP_ENTRY_BYTES = 8 + 8 + 8
_MAX_VOXELS = 2**31 - 1  # int32 slots and node indices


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
    """Euclidean distance between the centres of voxels n1 and n2 (flat indices)."""
    i1, j1, k1 = n1 // (ny * nz), (n1 // nz) % ny, n1 % nz
    i2, j2, k2 = n2 // (ny * nz), (n2 // nz) % ny, n2 % nz
    return np.sqrt(((i1 - i2) * sx) ** 2 + ((j1 - j2) * sy) ** 2 + ((k1 - k2) * sz) ** 2)


@njit(cache=True)
def _octile(n1, n2, ny, nz, sx, sy, sz):
    """Octile distance: the cost of a shortest 26-neighbour path between n1 and n2 in free space.

    With a >= b >= c the voxel counts along the three axes (and s_a, s_b, s_c their spacings), the
    path takes c 3D-diagonal, b - c 2D-diagonal and a - b straight moves::

        h = (a - b) s_a + (b - c) sqrt(s_a^2 + s_b^2) + c sqrt(s_a^2 + s_b^2 + s_c^2)

    which for unit voxels is a + (sqrt2 - 1) b + (sqrt3 - sqrt2) c. The move costs are a submodular
    function of the set of axes moved along, so this chain is the cheapest mix of moves (the Lovasz
    extension of that function): h is exact without obstacles, hence admissible and consistent.
    """
    a = abs(n1 // (ny * nz) - n2 // (ny * nz))
    b = abs((n1 // nz) % ny - (n2 // nz) % ny)
    c = abs(n1 % nz - n2 % nz)
    sa, sb, sc = sx, sy, sz
    if a < b:
        a, b, sa, sb = b, a, sb, sa
    if b < c:
        b, c, sb, sc = c, b, sc, sb
    if a < b:
        a, b, sa, sb = b, a, sb, sa
    return (a - b) * sa + (b - c) * np.sqrt(sa * sa + sb * sb) + c * np.sqrt(sa * sa + sb * sb + sc * sc)


@njit(cache=True)
def _heuristic(n, goal, ny, nz, sx, sy, sz, kind):
    if kind == 0:
        return _octile(n, goal, ny, nz, sx, sy, sz)
    return _dist(n, goal, ny, nz, sx, sy, sz)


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
def _grown(a, size):
    out = np.empty(size, a.dtype)
    out[: a.size] = a
    return out


_EXHAUSTED, _FOUND, _FULL = 0, 1, 2


@njit(cache=True)
def _run(blocked, nx, ny, nz, sx, sy, sz, goal, algo, heuristic, corner_cutting, offsets, costs,
         box, box_n, stride, slot, node, g, parent, closed, heap, counts):
    """Expand vertices until the goal is expanded, the open list runs dry or the compact arrays
    could overflow on the next expansion; ``counts`` = (touched, expansions, LOS checks, peak open
    list), updated in place."""
    nbr = np.empty(26, dtype=np.int64)
    touched, expansions, los_checks, heap_peak = counts[0], counts[1], counts[2], counts[3]
    status = _EXHAUSTED
    while len(heap) > 0:
        if touched + 26 > node.size:
            status = _FULL
            break
        _, _, s = heapq.heappop(heap)
        a = slot[s]
        if closed[a]:
            continue  # a stale entry: s was reached more cheaply and expanded already
        count = _visible_neighbours(blocked, nx, ny, nz, s, offsets, box, box_n, corner_cutting, nbr)
        if algo == 2 and parent[a] != a:
            # Lazy Theta* SetVertex: verify the assumed parent; else the best closed neighbour.
            los_checks += 1
            if not _los(blocked, ny, nz, node[parent[a]], s):
                best = np.inf
                for m in range(count):
                    b = slot[s + stride[nbr[m]]]
                    if b >= 0 and closed[b] and g[b] + costs[nbr[m]] < best:
                        best = g[b] + costs[nbr[m]]
                        parent[a] = b
                g[a] = best
        expansions += 1
        if s == goal:
            status = _FOUND
            break
        closed[a] = 1
        pa = parent[a]
        ps = node[pa]
        for m in range(count):
            q = s + stride[nbr[m]]
            b = slot[q]
            if b < 0:
                b = touched
                node[b], g[b], parent[b], closed[b] = q, np.inf, -1, 0
                slot[q] = b
                touched += 1
            elif closed[b]:
                continue
            if algo == 0:
                cand, cand_parent = g[a] + costs[nbr[m]], a
            elif algo == 2 or pa == a:
                # Lazy Theta* path 2 unchecked (and any planner from the start: a plain move)
                if pa == a:
                    cand, cand_parent = g[a] + costs[nbr[m]], a
                else:
                    cand, cand_parent = g[pa] + _dist(ps, q, ny, nz, sx, sy, sz), pa
            else:
                los_checks += 1
                if _los(blocked, ny, nz, ps, q):  # Theta* path 2
                    cand, cand_parent = g[pa] + _dist(ps, q, ny, nz, sx, sy, sz), pa
                else:  # path 1
                    cand, cand_parent = g[a] + costs[nbr[m]], a
            if cand < g[b]:
                g[b] = cand
                parent[b] = cand_parent
                heapq.heappush(heap, (cand + _heuristic(q, goal, ny, nz, sx, sy, sz, heuristic), -cand, q))
                heap_peak = max(heap_peak, len(heap))
    counts[0], counts[1], counts[2], counts[3] = touched, expansions, los_checks, heap_peak
    return status


@njit(cache=True)
def _search(blocked, nx, ny, nz, sx, sy, sz, start, goal, algo, heuristic, corner_cutting,
            offsets, costs, box, box_n, slot):
    """One query. Returns (found, expansions, los_checks, path nodes goal->start, voxels touched,
    size of the compact arrays, peak open-list length).

    ``slot`` (one int32 per voxel) comes in all -1 and leaves so: a touched voxel gets the next
    index into the compact arrays ``node``, ``g``, ``parent`` (a slot) and ``closed``, which
    grow by half when full.
    """
    stride = np.empty(26, dtype=np.int64)
    for n in range(26):
        stride[n] = (offsets[n, 0] * ny + offsets[n, 1]) * nz + offsets[n, 2]
    capacity = 4096
    node = np.empty(capacity, dtype=np.int32)
    g = np.empty(capacity, dtype=np.float64)
    parent = np.empty(capacity, dtype=np.int32)
    closed = np.empty(capacity, dtype=np.uint8)
    node[0], g[0], parent[0], closed[0] = start, 0.0, 0, 0
    slot[start] = 0
    counts = np.array([1, 0, 0, 1], dtype=np.int64)
    heap = [(_heuristic(start, goal, ny, nz, sx, sy, sz, heuristic), 0.0, start)]  # (f, -g, node)
    status = _FULL
    while status == _FULL:
        status = _run(blocked, nx, ny, nz, sx, sy, sz, goal, algo, heuristic, corner_cutting,
                      offsets, costs, box, box_n, stride, slot, node, g, parent, closed, heap, counts)
        if status == _FULL:
            capacity += capacity // 2
            node, g = _grown(node, capacity), _grown(g, capacity)
            parent, closed = _grown(parent, capacity), _grown(closed, capacity)
    path = [goal]
    if status == _FOUND:
        b = slot[goal]
        while parent[b] != b:
            b = parent[b]
            path.append(np.int64(node[b]))
    for t in range(counts[0]):
        slot[node[t]] = -1
    return (status == _FOUND, counts[1], counts[2], np.array(path, dtype=np.int64), counts[0], capacity,
            counts[3])


@dataclass
class PlanResult:
    """A planned route in grid indices, with the search's counters."""

    planner: str
    path: np.ndarray  # (n, 3) voxel indices, start first
    length: float  # sum of the segments' Euclidean lengths in world units (spacing applied)
    expansions: int
    los_checks: int
    time_s: float
    heuristic: str
    touched: int  # voxels the search gave a slot (g, parent) to
    capacity: int  # size of its compact arrays (at most 1.5 x touched)
    heap_peak: int  # largest open list
    extra: dict = field(default_factory=dict)

    @property
    def search_bytes(self) -> int:
        """Peak bytes of the query's own arrays: the compact arrays and the open list's entries."""
        return self.capacity * TOUCHED_BYTES + self.heap_peak * HEAP_ENTRY_BYTES


class GridPlanner:
    """The three planners over one occupancy grid; reuse it for many queries on the same grid.

    A C-contiguous boolean ``blocked`` is read in place (not copied): do not change it while the
    planner is in use.
    """

    def __init__(self, blocked: np.ndarray, spacing=(1.0, 1.0, 1.0), corner_cutting: bool = False):
        blocked = np.asarray(blocked)
        if blocked.ndim != 3:
            raise ValueError(f"occupancy grid must be 3D, got shape {blocked.shape}")
        if blocked.size > _MAX_VOXELS:
            raise ValueError(f"occupancy grid of {blocked.size:,} voxels is over the planner's "
                             f"limit of {_MAX_VOXELS:,}: coarsen the resolution")
        spacing = tuple(float(s) for s in spacing)
        if len(spacing) != 3 or min(spacing) <= 0 or not np.all(np.isfinite(spacing)):
            raise ValueError(f"grid spacing must be three positive numbers, got {spacing}")
        self.shape = blocked.shape
        self.spacing = spacing
        self.corner_cutting = bool(corner_cutting)
        self.blocked = np.ascontiguousarray(blocked, dtype=bool).reshape(-1)
        self._tables = _neighbour_tables(spacing)
        self._slot = np.full(self.blocked.size, -1, dtype=np.int32)

    @property
    def bytes_per_voxel(self) -> float:
        """Bytes the planner holds per voxel between queries (occupancy grid and slots)."""
        return (self.blocked.nbytes + self._slot.nbytes) / self.blocked.size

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

    def plan(self, start, goal, planner: str = "lazy_theta", heuristic: str | None = None) -> PlanResult:
        """Plan from ``start`` to ``goal`` (voxel indices); ``heuristic`` None = the planner's
        default (``DEFAULT_HEURISTIC``)."""
        if planner not in PLANNERS:
            raise ValueError(f"unknown planner {planner!r}; choose one of {sorted(PLANNERS)}")
        heuristic = DEFAULT_HEURISTIC[planner] if heuristic is None else heuristic
        if heuristic not in HEURISTICS:
            raise ValueError(f"unknown heuristic {heuristic!r}; choose one of {sorted(HEURISTICS)}")
        s, t = self._node(start, "start"), self._node(goal, "goal")
        nx, ny, nz = self.shape
        t0 = time.perf_counter()
        found, expansions, los_checks, nodes, touched, capacity, heap_peak = _search(
            self.blocked, nx, ny, nz, *self.spacing, s, t, PLANNERS[planner], HEURISTICS[heuristic],
            self.corner_cutting, *self._tables, self._slot)
        elapsed = time.perf_counter() - t0
        if not found:
            raise NoRouteError(
                f"no route from {tuple(start)} to {tuple(goal)} through free voxels "
                f"({planner}, {expansions} voxels reachable)")
        idx = np.stack(np.unravel_index(nodes[::-1], self.shape), axis=1)
        return PlanResult(planner, idx, path_length(idx, self.spacing), int(expansions),
                          int(los_checks), elapsed, heuristic, int(touched), int(capacity), int(heap_peak))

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
         corner_cutting=False, heuristic: str | None = None) -> PlanResult:
    """Plan once on ``blocked`` (3D bool array); see ``GridPlanner`` for repeated queries."""
    return GridPlanner(blocked, spacing, corner_cutting).plan(start, goal, planner, heuristic)
