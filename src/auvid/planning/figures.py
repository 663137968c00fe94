"""Figures like the paper's Figure 21: 3D view, plan view, and the route over the chart."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvid.planning.sea import SeaModel  # noqa: E402
from auvid.planning.search import PLANNER_LABELS, PlanResult, turning_points  # noqa: E402

COLOURS = {"astar": "tab:red", "theta": "tab:blue", "lazy_theta": "tab:green"}
STYLES = {"astar": "-o", "theta": "--s", "lazy_theta": "-o"}


def _extent(model: SeaModel):
    lo = model.to_world(np.zeros(3))[0]
    hi = model.to_world(np.array(model.shape) - 1)[0]
    return lo, hi


def figure_3d(model: SeaModel, results: dict[str, PlanResult]):
    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d", computed_zorder=False)  # routes drawn over the seabed
    seabed = model.seabed if model.seabed is not None else np.full(model.shape[:2], np.nan)
    step = max(1, max(model.shape[:2]) // 80)
    xs = model.to_world(np.column_stack([np.arange(model.shape[0]), np.zeros(model.shape[0]),
                                         np.zeros(model.shape[0])]))[:, 0]
    ys = model.to_world(np.column_stack([np.zeros(model.shape[1]), np.arange(model.shape[1]),
                                         np.zeros(model.shape[1])]))[:, 1]
    X, Y = np.meshgrid(xs[::step], ys[::step], indexing="ij")
    Z = -np.clip(np.nan_to_num(seabed, nan=0.0), 0, None)[::step, ::step]
    ax.plot_surface(Y, X, Z, cmap="viridis", alpha=0.45, linewidth=0, antialiased=False, zorder=1)
    for name, res in results.items():
        p = model.to_world(turning_points(res.path))
        ax.plot(p[:, 1], p[:, 0], -p[:, 2], STYLES.get(name, "-o"), ms=3, color=COLOURS.get(name),
                lw=2, zorder=10, label=f"{PLANNER_LABELS[name]} ({res.length:.0f} m)")
    ax.set_xlabel("y east [m]")
    ax.set_ylabel("x north [m]")
    ax.set_zlabel("-depth [m]")
    ax.set_title(f"3D route planning - {model.source}")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def figure_plan(model: SeaModel, results: dict[str, PlanResult]):
    """Plan view over the voxels blocked at the routes' depths (share of the depth band blocked)."""
    fig, ax = plt.subplots(figsize=(7, 6))
    lo, hi = _extent(model)
    ks = np.concatenate([r.path[:, 2] for r in results.values()])
    band = model.blocked[:, :, ks.min(): ks.max() + 1].mean(axis=2)
    im = ax.imshow(band, origin="lower", cmap="Greys", vmin=0, vmax=1, aspect="equal",
                   extent=(lo[1], hi[1], lo[0], hi[0]))
    fig.colorbar(im, ax=ax, label=f"share blocked, depths {ks.min() * model.resolution[2]:.0f}-"
                                  f"{ks.max() * model.resolution[2]:.0f} m")
    for name, res in results.items():
        p = model.to_world(turning_points(res.path))
        ax.plot(p[:, 1], p[:, 0], STYLES.get(name, "-o"), ms=3, color=COLOURS.get(name),
                label=f"{PLANNER_LABELS[name]} ({res.length:.0f} m)")
    ax.plot(*model.to_world(results[next(iter(results))].path[[0]])[0, 1::-1], "k^", ms=9, label="start")
    ax.plot(*model.to_world(results[next(iter(results))].path[[-1]])[0, 1::-1], "k*", ms=11, label="goal")
    ax.set_xlabel("y east [m]")
    ax.set_ylabel("x north [m]")
    ax.set_title("2D path planning (plan view)")
    ax.legend(fontsize=8)
    return fig


def figure_chart(model: SeaModel, route: PlanResult):
    """The route over the chart: depth shading and contours, land, traffic separation, hazards."""
    fig, ax = plt.subplots(figsize=(8, 6))
    nx, ny = model.shape[:2]
    xs = model.origin[0] + np.arange(nx) * model.resolution[0]
    ys = model.origin[1] + np.arange(ny) * model.resolution[1]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    geo = model.geo_origin is not None
    if geo:
        H, V = model.local_to_lonlat(X, Y)
    else:
        H, V = Y, X
    seabed = model.seabed if model.seabed is not None else np.zeros((nx, ny))
    cf = ax.contourf(H, V, seabed, levels=12, cmap="Blues")
    fig.colorbar(cf, ax=ax, label="depth [m]")
    cs = ax.contour(H, V, np.nan_to_num(seabed, nan=0.0), levels=6, colors="steelblue", linewidths=0.5)
    ax.clabel(cs, fontsize=6, fmt="%.0f")
    styles = {"land": ("tan", "land, drying or uncharted"), "tss": ("magenta", "traffic separation"),
              "hazards": ("black", "obstructions / wrecks / rocks")}
    masks = dict(model.layers) | {"land": ~np.isfinite(seabed)}
    for key, (colour, label) in styles.items():
        mask = masks.get(key)
        if mask is not None and mask.any():
            ax.contourf(H, V, mask.astype(float), levels=[0.5, 1.5], colors=[colour], alpha=0.8)
            ax.plot([], [], "s", color=colour, label=label)
    wp = model.to_world(turning_points(route.path))
    if geo:
        wh, wv = model.local_to_lonlat(wp[:, 0], wp[:, 1])
    else:
        wh, wv = wp[:, 1], wp[:, 0]
    ax.plot(wh, wv, "-o", color="tab:green", ms=4, lw=2, label=f"{PLANNER_LABELS[route.planner]} route")
    for n, (h, v, z) in enumerate(zip(wh, wv, wp[:, 2], strict=True), start=1):
        ax.annotate(f"{n} ({z:.0f} m)", (h, v), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("longitude [deg]" if geo else "y east [m]")
    ax.set_ylabel("latitude [deg]" if geo else "x north [m]")
    if geo:
        ax.set_aspect(1 / np.cos(np.radians(model.geo_origin[0])))
        ax.tick_params(axis="x", labelrotation=30)
    else:
        ax.set_aspect("equal")
    ax.set_title(f"Route over the chart - {model.source}")
    ax.legend(fontsize=7, loc="best")
    return fig
