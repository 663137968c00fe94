"""3D route planning (``auvid.planning.search``): A*, Theta* and Lazy Theta* on a random voxel map
(10 % blocked, corner to corner, the planners' default heuristics)."""

from __future__ import annotations

from .common import random_grid


class Search:
    """One search on a ``size``^3 map (the planner built once: ``GridPlanner`` is reused for many
    queries on one map, as the plan stage does)."""

    params = (["astar", "theta", "lazy_theta"], [40, 80])
    param_names = ["planner", "size"]
    timeout = 300

    def setup(self, planner, size):
        from auvid.planning.search import GridPlanner

        self.blocked, self.start, self.goal = random_grid(size)
        self.gp = GridPlanner(self.blocked)
        self.gp.plan(self.start, self.goal, planner)  # numba: loads its cache or compiles

    def time_plan(self, planner, size):
        self.gp.plan(self.start, self.goal, planner)

    def peakmem_plan(self, planner, size):
        self.gp.plan(self.start, self.goal, planner)

    def track_expansions(self, planner, size):
        return self.gp.plan(self.start, self.goal, planner).expansions

    track_expansions.unit = "expansions"


class Grid:
    """Building the planner on a ``size``^3 map (occupancy and slot arrays) and what it holds."""

    params = [40, 80, 160]
    param_names = ["size"]

    def setup(self, size):
        from auvid.planning.search import GridPlanner

        self.planner = GridPlanner
        self.blocked = random_grid(size)[0]

    def time_grid(self, size):
        self.planner(self.blocked)

    def track_bytes_per_voxel(self, size):
        return self.planner(self.blocked).bytes_per_voxel

    track_bytes_per_voxel.unit = "bytes/voxel"
