"""Planner speed: our 3D A*, Theta*, Lazy Theta* against pathfinding3d's A* and Theta* (PyPI 0.7.2).

A 100 x 100 x 100 grid with 10 % of the voxels blocked at random (seeded), from corner to corner.
Times include building each library's grid. Our planners are numba-compiled: the first call in a
process (compiling, or loading the compiled code from numba's cache) is reported apart from the warm
calls; the cold compile time (empty cache) is measured in a subprocess. Targets: our Lazy Theta*
under 0.5 s and at least 10x faster than pathfinding3d's Theta*, grid construction included.

    python benchmarks/planning.py [--size 100] [--density 0.1] [--seed 0] [--repeats 3] [--skip-pf3d]

Timings on a shared machine are noisy: compare the ratios, measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def problem(size: int, density: float, seed: int):
    blocked = np.random.default_rng(seed).random((size, size, size)) < density
    start, goal = (0, 0, 0), (size - 1,) * 3
    blocked[start] = blocked[goal] = False
    return blocked, start, goal


def ours(blocked, start, goal, planner):
    from auvid.planning.search import GridPlanner

    c0, t0 = time.process_time(), time.perf_counter()
    gp = GridPlanner(blocked)
    t1 = time.perf_counter()
    r = gp.plan(start, goal, planner)
    t2, c2 = time.perf_counter(), time.process_time()
    return {"grid_s": t1 - t0, "search_s": t2 - t1, "total_s": t2 - t0, "cpu_s": c2 - c0,
            "length": r.length, "expansions": r.expansions, "los": r.los_checks}


def pf3d(blocked, start, goal, planner):
    from pathfinding3d.core.diagonal_movement import DiagonalMovement
    from pathfinding3d.core.grid import Grid
    from pathfinding3d.core.heuristic import euclidean
    from pathfinding3d.finder.a_star import AStarFinder
    from pathfinding3d.finder.theta_star import ThetaStarFinder

    c0, t0 = time.process_time(), time.perf_counter()
    grid = Grid(matrix=(~blocked).astype(np.int8))
    t1 = time.perf_counter()
    if planner == "astar":  # its closest rule to Moving AI's: diagonal only past free voxels
        finder = AStarFinder(heuristic=euclidean, diagonal_movement=DiagonalMovement.only_when_no_obstacle,
                             time_limit=np.inf, max_runs=np.inf)
    else:
        finder = ThetaStarFinder(heuristic=euclidean, time_limit=np.inf, max_runs=np.inf)
    path, runs = finder.find_path(grid.node(*start), grid.node(*goal), grid)
    t2, c2 = time.perf_counter(), time.process_time()
    pts = np.array([(n.x, n.y, n.z) for n in path], float)
    length = float(np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum()) if len(pts) else float("nan")
    return {"grid_s": t1 - t0, "search_s": t2 - t1, "total_s": t2 - t0, "cpu_s": c2 - c0,
            "length": length, "runs": runs}


def cold_compile_s() -> float:
    """First-call time in a fresh process with an empty numba cache (= compile time)."""
    code = ("import time; t=time.perf_counter(); import numpy as np; "
            "from auvid.planning.search import GridPlanner; g=GridPlanner(np.zeros((3,3,3),bool)); "
            "[g.plan((0,0,0),(2,2,2),p) for p in ('astar','theta','lazy_theta')]; "
            "print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run([sys.executable, "-c", code], env=os.environ | {"NUMBA_CACHE_DIR": cache},
                             capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=100)
    ap.add_argument("--density", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-pf3d", action="store_true")
    args = ap.parse_args(argv)
    blocked, start, goal = problem(args.size, args.density, args.seed)
    print(f"grid {blocked.shape}, {blocked.mean():.1%} blocked, {start} -> {goal}")

    t0 = time.perf_counter()
    from auvid.planning.search import GridPlanner

    g = GridPlanner(np.zeros((3, 3, 3), bool))
    for p in ("astar", "theta", "lazy_theta"):
        g.plan((0, 0, 0), (2, 2, 2), p)
    first = time.perf_counter() - t0
    cold = cold_compile_s()
    print(f"numba: first call in this process (cache load) {first:.2f} s; cold compile (empty cache) {cold:.2f} s")

    results = {}
    for p in ("astar", "theta", "lazy_theta"):
        runs = [ours(blocked, start, goal, p) for _ in range(args.repeats)]
        best = min(runs, key=lambda r: r["total_s"])
        results[f"ours {p}"] = best
        print(f"ours  {p:<11} total {best['total_s']:7.3f} s (grid {best['grid_s']:.3f} s, search "
              f"{best['search_s']:.3f} s; CPU {best['cpu_s']:.3f} s; best of {args.repeats}), length {best['length']:.3f}, "
              f"{best['expansions']} expansions, {best['los']} LOS checks")
    if not args.skip_pf3d:
        for p in ("astar", "theta"):
            r = pf3d(blocked, start, goal, p)
            results[f"pf3d {p}"] = r
            print(f"pf3d  {p:<11} total {r['total_s']:7.3f} s (grid {r['grid_s']:.3f} s, search "
                  f"{r['search_s']:.3f} s; CPU {r['cpu_s']:.3f} s), length {r['length']:.3f}")
        lazy = results["ours lazy_theta"]["total_s"]
        ratio = results["pf3d theta"]["total_s"] / lazy
        cpu = results["pf3d theta"]["cpu_s"] / results["ours lazy_theta"]["cpu_s"]
        print(f"ratio pf3d Theta* / ours Lazy Theta* (grid included): {ratio:.1f}x wall, {cpu:.1f}x CPU "
              "(target >= 10x)")
        print(f"ratio pf3d Theta* / ours Theta*: {results['pf3d theta']['total_s'] / results['ours theta']['total_s']:.1f}x; "
              f"pf3d A* / ours A*: {results['pf3d astar']['total_s'] / results['ours astar']['total_s']:.1f}x")
    best = results["ours lazy_theta"]
    print(f"ours Lazy Theta* {best['total_s']:.3f} s wall, {best['cpu_s']:.3f} s CPU (target < 0.5 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
