"""Route indicators (paper Table 8) and the waypoint list (Table 9) of planned routes."""

from __future__ import annotations

import numpy as np

from auvid.planning.sea import SeaModel
from auvid.planning.search import PLANNER_LABELS, PlanResult, turning_points


def route_indicators(model: SeaModel, result: PlanResult) -> dict:
    """Total distance, waypoints, min/max/length-weighted mean depth, time, expansions, LOS checks."""
    wp = turning_points(result.path)
    xyz = model.to_world(wp)
    seg = np.diff(xyz, axis=0)
    seg_len = np.sqrt((seg**2).sum(axis=1))
    # depth varies linearly along each segment: its mean there is the mean of its end depths
    mid = 0.5 * (xyz[1:, 2] + xyz[:-1, 2])
    mean_depth = float((mid * seg_len).sum() / seg_len.sum()) if seg_len.sum() > 0 else float(xyz[0, 2])
    return {
        "planner": result.planner,
        "algorithm": PLANNER_LABELS[result.planner],
        "total_distance_m": float(seg_len.sum()),
        "waypoints": len(wp),
        "min_depth_m": float(xyz[:, 2].min()),
        "max_depth_m": float(xyz[:, 2].max()),
        "average_depth_m": mean_depth,
        "planning_time_s": result.time_s,
        "expansions": result.expansions,
        "los_checks": result.los_checks,
    }


def waypoint_table(model: SeaModel, result: PlanResult) -> dict[str, np.ndarray]:
    """Waypoints in the local NED frame (x north, y east, z depth; metres), start first, with
    lon/lat when the model is geographic."""
    wp = turning_points(result.path)
    xyz = model.to_world(wp)
    table = {"index": np.arange(1, len(wp) + 1), "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2],
             "i": wp[:, 0], "j": wp[:, 1], "k": wp[:, 2]}
    if model.geo_origin is not None:
        lon, lat = model.local_to_lonlat(xyz[:, 0], xyz[:, 1])
        table |= {"lon": lon, "lat": lat}
    return table
