"""Typed settings of the plan stage: the ``plan`` section of the config (conf/plan/default.yaml).

Built once by the stage with ``auvid.settings.from_section(PlanSettings, cfg.plan, "plan")``; every
value comes from conf/ (no defaults here), unknown and missing keys are errors naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from auvid.settings import Float, Int, NonNegativeFloat, settings

Planner = Literal["astar", "theta", "lazy_theta"]
Heuristic = Literal["octile", "euclidean"]
Units = Literal["grid", "local", "lonlat"]
# a start or goal: voxel indices (grid) or coordinates (local metres, lon/lat + depth); ints stay ints
Point = tuple[int, int, int] | tuple[float, float, float]


@settings
class Margins:
    """Safety margins in metres."""

    min_depth: NonNegativeFloat
    clearance: NonNegativeFloat
    inflation: NonNegativeFloat


@settings
class Heuristics:
    """The heuristic of each planner (``auvid.planning.search`` explains the choice)."""

    astar: Heuristic
    theta: Heuristic
    lazy_theta: Heuristic


@dataclass(frozen=True)
class _ExampleRoute:
    """A source's example start and goal (used where ``plan.start``/``plan.goal`` are null)."""

    units: Units
    start: Point | None
    goal: Point | None


@settings
class SyntheticSea(_ExampleRoute):
    """The seeded trench (``auvid.planning.sea.synthetic_trench``) and its example route."""

    shape: tuple[Int, Int, Int]
    resolution: tuple[Float, Float, Float]
    shelf_depth: Float
    trench_depth: Float
    trench_width: Float
    pinnacles: Int
    island: bool


@dataclass(frozen=True)
class _GeographicSea(_ExampleRoute):
    resolution: tuple[float, float, float]  # m (x, y, z)
    bbox: tuple[float, float, float, float] | None  # lon_min, lat_min, lon_max, lat_max; None = all
    depth_max: float | None  # m; None = the deepest charted depth


@settings
class BathymetrySea(_GeographicSea):
    """A bathymetry grid (``auvid.planning.bathymetry.sea_model_from_grid``) and its example route."""


@settings
class EncSea(_GeographicSea):
    """An S-57 cell (``auvid.planning.enc.sea_model_from_enc``) and its example route."""

    tss: Literal["nogo", "allow"]


@settings
class PlanSettings:
    """The ``plan`` section: sea model source, planners, route end points, margins, figures."""

    enabled: bool  # false: the stage writes placeholders and the report says it did not run
    source: Literal["synthetic", "enc", "bathymetry"]
    enc_path: str | None
    bathymetry_path: str | None
    crs: str | None
    planners: tuple[Planner, ...]
    route_planner: Planner
    heuristic: Heuristics
    corner_cutting: bool
    units: Units | None
    start: Point | None
    goal: Point | None
    margins: Margins
    synthetic: SyntheticSea
    enc: EncSea
    bathymetry: BathymetrySea
    figures: bool
    figures_3d: bool

    def check(self) -> None:
        if not self.planners or len(set(self.planners)) != len(self.planners):
            raise ValueError(f"plan.planners {list(self.planners)}: name each of astar, theta, "
                             "lazy_theta at most once, at least one")
        if self.route_planner not in self.planners:
            raise ValueError(f"plan.route_planner {self.route_planner!r} is not in plan.planners "
                             f"{list(self.planners)}")
        if self.source == "enc" and not self.enc_path:
            raise ValueError("plan.source=enc needs plan.enc_path (an S-57 cell, e.g. US5WA22M.000)")
        if self.source == "bathymetry" and not self.bathymetry_path:
            raise ValueError("plan.source=bathymetry needs plan.bathymetry_path (.nc, .npz or .tif)")
        units, start, goal = self.endpoints()
        if start is None or goal is None:
            raise ValueError(f"plan.start and plan.goal are needed for source {self.source!r} "
                             f"(plan.{self.source}.start/goal are null)")

    @property
    def sea(self) -> SyntheticSea | EncSea | BathymetrySea:
        """The settings of the chosen source."""
        return getattr(self, self.source)

    def endpoints(self) -> tuple[str, Point | None, Point | None]:
        """(units, start, goal): ``plan.units/start/goal`` where set, else the source's example."""
        sea = self.sea
        return (self.units or sea.units, self.start if self.start is not None else sea.start,
                self.goal if self.goal is not None else sea.goal)
