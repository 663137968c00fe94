"""Moving AI 3D voxel benchmark: A* (no corner cutting) against the listed optimal costs; Theta* and
Lazy Theta* paths valid and no longer than A*'s; Lazy Theta*'s line-of-sight economy."""

from pathlib import Path

import numpy as np
import pytest

from auvid.planning.movingai import read_map, read_scenarios
from auvid.planning.search import GridPlanner


def _crosses_blocked(gp, path):
    return not all(gp.line_of_sight(a, b) for a, b in zip(path[:-1], path[1:], strict=True))


def benchmark(map_path: Path, n: int) -> dict:
    grid = read_map(map_path)
    starts, goals, costs = read_scenarios(Path(str(map_path) + ".3dscen"))
    pick = np.linspace(0, len(costs) - 1, n).astype(int)  # spread over the difficulty buckets
    gp = GridPlanner(grid, corner_cutting=False)
    out = {"n": n, "cost_mismatch": 0, "crossing": 0, "longer_than_astar": 0, "lazy_over_theta_1pct": 0,
           "ratio": [], "theta_los": 0, "lazy_los": 0, "lazy_expansions": 0, "max_err": 0.0}
    for i in pick:
        a = gp.plan(starts[i], goals[i], "astar")
        err = abs(a.length - costs[i])
        out["max_err"] = max(out["max_err"], err)
        out["cost_mismatch"] += err > 1e-6
        t = gp.plan(starts[i], goals[i], "theta")
        lz = gp.plan(starts[i], goals[i], "lazy_theta")
        for r in (t, lz):
            out["crossing"] += _crosses_blocked(gp, r.path)
            out["longer_than_astar"] += r.length > a.length + 1e-9
        out["ratio"].append(lz.length / t.length)
        out["lazy_over_theta_1pct"] += lz.length > 1.01 * t.length
        out["theta_los"] += t.los_checks
        out["lazy_los"] += lz.los_checks
        out["lazy_expansions"] += lz.expansions
    out["ratio"] = np.array(out["ratio"])
    return out


def _check(res):
    assert res["cost_mismatch"] == 0, res["max_err"]
    assert res["crossing"] == 0
    assert res["longer_than_astar"] == 0
    # Lazy Theta*: one check per expansion but the start's, far fewer than Theta*
    assert res["lazy_los"] == res["lazy_expansions"] - res["n"]
    assert res["lazy_los"] * 5 < res["theta_los"]
    assert res["ratio"].mean() < 1.01
    print({k: v for k, v in res.items() if k != "ratio"},
          f"lazy/theta length mean {res['ratio'].mean():.5f} max {res['ratio'].max():.5f}")


def test_simple_map_200_scenarios(shared_dir):
    _check(benchmark(shared_dir / "data" / "movingai" / "Simple.3dmap", 200))


@pytest.mark.slow
def test_complex_map_1000_scenarios(shared_dir):
    _check(benchmark(shared_dir / "data" / "movingai" / "Complex.3dmap", 1000))


def test_reader_rejects_malformed_map(tmp_path):
    bad = tmp_path / "bad.3dmap"
    bad.write_text("grid 3 3 3\n0 0 0\n")
    with pytest.raises(ValueError, match="voxel W H D"):
        read_map(bad)
    out_of_range = tmp_path / "oor.3dmap"
    out_of_range.write_text("voxel 2 2 2\n0 0 5\n")
    with pytest.raises(ValueError, match="inside"):
        read_map(out_of_range)
