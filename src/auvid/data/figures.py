"""One figure per test: the 6 velocities, 3 attitude angles, the fins, and the trajectory."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvid.data.schema import column_array  # noqa: E402

_PANELS = (("u", "m/s", 1.0), ("v", "m/s", 1.0), ("w", "m/s", 1.0),
           ("p", "deg/s", np.rad2deg(1.0)), ("q", "deg/s", np.rad2deg(1.0)),
           ("r", "deg/s", np.rad2deg(1.0)), ("phi", "deg", np.rad2deg(1.0)),
           ("theta", "deg", np.rad2deg(1.0)), ("psi", "deg", np.rad2deg(1.0)))


def plot_test(frame, title: str, path: Path, reference=None, dofs=None, dpi: int = 90) -> Path:
    """Plot one test table (schema columns); ``reference`` (e.g. the clean truth) is drawn over it."""
    from auvid.artifacts import save_figure

    fig, axes = plt.subplots(4, 3, figsize=(12, 10))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.94, wspace=0.28, hspace=0.32)
    t = column_array(frame, "t")
    for ax, (col, unit, scale) in zip(axes[:3].ravel(), _PANELS, strict=True):
        if col in frame.columns and (dofs is None or col not in "uvwpqr" or col in dofs):
            ax.plot(t, column_array(frame, col) * scale, lw=0.7, color="tab:blue",
                    label="measured" if reference is not None else col)
            if reference is not None:
                ax.plot(column_array(reference, "t"), column_array(reference, col) * scale, lw=1.0,
                        color="k", label="truth")
        else:
            ax.text(0.5, 0.5, f"{col}: not logged", ha="center", va="center", transform=ax.transAxes)
        ax.set_ylabel(f"{col} [{unit}]")
        ax.grid(alpha=0.3)
    if reference is not None:
        axes[0, 0].legend(loc="best", fontsize=8)
    ax = axes[3, 0]
    for col, style in (("delta1", "-"), ("delta2", "--")):
        ax.plot(t, np.rad2deg(column_array(frame, col)), style, label=col)
    ax.set_ylabel("fin [deg]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[3, 1]
    ax.plot(column_array(frame, "y"), column_array(frame, "x"), lw=1.0)
    ax.set_xlabel("y east [m]")
    ax.set_ylabel("x north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax = axes[3, 2]
    ax.plot(t, column_array(frame, "z"), lw=1.0)
    ax.invert_yaxis()
    ax.set_ylabel("z down [m]")
    ax.grid(alpha=0.3)
    for ax in axes[2:].ravel()[:3]:
        ax.set_xlabel("t [s]")
    axes[3, 0].set_xlabel("t [s]")
    axes[3, 2].set_xlabel("t [s]")
    fig.suptitle(title)
    return save_figure(fig, Path(path), dpi=dpi)
