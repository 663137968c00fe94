"""A* optimality against Dijkstra, any-angle paths' validity, corner cutting, counters and errors."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from auvid.planning.los import supercover
from auvid.planning.search import GridPlanner, NoRouteError, path_length, turning_points


def _dijkstra_cost(grid, start, goal, spacing, corner_cutting):
    """Reference: shortest path on the explicit 26-neighbour graph (scipy's Dijkstra)."""
    nx, ny, nz = grid.shape
    idx = np.arange(grid.size).reshape(grid.shape)
    rows, cols, w = [], [], []
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            for c in (-1, 0, 1):
                if (a, b, c) == (0, 0, 0):
                    continue
                sl_from = tuple(slice(max(0, -o), n - max(0, o)) for o, n in zip((a, b, c), grid.shape, strict=True))
                sl_to = tuple(slice(max(0, o), n - max(0, -o) if o < 0 else n) for o, n in zip((a, b, c), grid.shape, strict=True))
                ok = ~grid[sl_from] & ~grid[sl_to]
                if not corner_cutting:
                    for da in {0, a}:
                        for db in {0, b}:
                            for dc in {0, c}:
                                sl = tuple(slice(s.start + d, s.stop + d) for s, d in zip(sl_from, (da, db, dc), strict=True))
                                ok &= ~grid[sl]
                rows.append(idx[sl_from][ok])
                cols.append(idx[sl_to][ok])
                w.append(np.full(ok.sum(), np.sqrt(((np.array([a, b, c]) * spacing) ** 2).sum())))
    m = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(grid.size,) * 2)
    d = dijkstra(m.tocsr(), indices=idx[start])
    return d[idx[goal]]


def _crosses_blocked(grid, path):
    return any(grid[tuple(c)] for a, b in zip(path[:-1], path[1:], strict=True) for c in supercover(a, b))


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_astar_is_optimal_and_anyangle_paths_are_valid(corner_cutting):
    rng = np.random.default_rng(7)
    spacing = np.array([2.0, 1.0, 0.5])
    checked = 0
    for trial in range(12):
        grid = rng.random((12, 10, 8)) < 0.25
        start, goal = (0, 0, 0), (11, 9, 7)
        grid[start] = grid[goal] = False
        ref = _dijkstra_cost(grid, start, goal, spacing, corner_cutting)
        gp = GridPlanner(grid, spacing, corner_cutting)
        if not np.isfinite(ref):
            with pytest.raises(NoRouteError):
                gp.plan(start, goal, "astar")
            continue
        a = gp.plan(start, goal, "astar")
        assert a.length == pytest.approx(ref, abs=1e-9), trial
        assert a.los_checks == 0 and a.expansions > 0
        for name in ("theta", "lazy_theta"):
            r = gp.plan(start, goal, name)
            assert tuple(r.path[0]) == start and tuple(r.path[-1]) == goal
            assert r.length == pytest.approx(path_length(r.path, spacing))
            if not corner_cutting:  # with corner cutting the grid moves themselves may touch corners
                assert not _crosses_blocked(grid, r.path)
                assert r.length <= a.length + 1e-9
        checked += 1
    assert checked >= 6


def test_corner_cutting_allows_squeezing_past_a_corner():
    grid = np.zeros((2, 2, 1), bool)
    grid[1, 0, 0] = grid[0, 1, 0] = True
    with pytest.raises(NoRouteError):
        GridPlanner(grid, corner_cutting=False).plan((0, 0, 0), (1, 1, 0), "astar")
    r = GridPlanner(grid, corner_cutting=True).plan((0, 0, 0), (1, 1, 0), "astar")
    assert r.length == pytest.approx(np.sqrt(2))


def test_lazy_theta_checks_line_of_sight_once_per_expansion():
    rng = np.random.default_rng(3)
    grid = rng.random((30, 30, 30)) < 0.15
    grid[0, 0, 0] = grid[-1, -1, -1] = False
    gp = GridPlanner(grid)
    theta, lazy = gp.plan((0, 0, 0), (29, 29, 29), "theta"), gp.plan((0, 0, 0), (29, 29, 29), "lazy_theta")
    assert lazy.los_checks == lazy.expansions - 1
    assert lazy.los_checks * 3 < theta.los_checks
    assert lazy.length <= theta.length * 1.01


def test_free_grid_any_angle_path_is_the_straight_line():
    gp = GridPlanner(np.zeros((20, 20, 20), bool), spacing=(1.0, 2.0, 3.0))
    for name in ("theta", "lazy_theta"):
        r = gp.plan((0, 0, 0), (19, 7, 3), name)
        assert len(r.path) == 2
        assert r.length == pytest.approx(np.sqrt(19**2 + 14**2 + 9**2))


def test_turning_points_drop_collinear_vertices():
    path = np.array([[0, 0, 0], [1, 1, 0], [2, 2, 0], [3, 2, 0], [4, 2, 0]])
    assert turning_points(path).tolist() == [[0, 0, 0], [2, 2, 0], [4, 2, 0]]


def test_bad_start_goal_and_unknown_planner_are_clear_errors():
    grid = np.zeros((5, 5, 5), bool)
    grid[2, 2, 2] = True
    gp = GridPlanner(grid)
    with pytest.raises(ValueError, match="outside the grid"):
        gp.plan((0, 0, 0), (5, 0, 0))
    with pytest.raises(ValueError, match="inside an obstacle"):
        gp.plan((2, 2, 2), (0, 0, 0))
    with pytest.raises(ValueError, match="unknown planner"):
        gp.plan((0, 0, 0), (4, 4, 4), "dijkstra")
    wall = np.zeros((5, 5, 5), bool)
    wall[2] = True
    with pytest.raises(NoRouteError, match="no route"):
        GridPlanner(wall).plan((0, 0, 0), (4, 4, 4), "lazy_theta")
