"""Top-down plots of a planning result (the paper's Fig. 1 style)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon, Rectangle

from hsplan.io import write_atomic
from hsplan.planning.result import PlanResult
from hsplan.problem import Problem


def plot_plan(problem: Problem, result: PlanResult, path: str | Path, *, cell: float = 0.1) -> Path:
    """Write a PNG: room, obstacle footprints, sample density, base trajectory, start, goal.

    ``cell`` [m] is the heat map's grid size.
    """
    ws = problem.scene.workspace
    fig, ax = plt.subplots(figsize=(8, 8 * (ws.y[1] - ws.y[0]) / (ws.x[1] - ws.x[0]) + 0.6))
    xy = result._vertex_xy
    if xy is not None and len(xy):
        bins = [np.arange(ws.x[0], ws.x[1] + cell, cell), np.arange(ws.y[0], ws.y[1] + cell, cell)]
        density, xe, ye = np.histogram2d(xy[:, 0], xy[:, 1], bins=bins)
        image = ax.imshow(
            density.T,
            origin="lower",
            extent=(xe[0], xe[-1], ye[0], ye[-1]),
            cmap="Greens",
            alpha=0.8,
            interpolation="nearest",
        )
        fig.colorbar(image, ax=ax, shrink=0.7, label=f"roadmap vertices per {cell:g} m cell")
    ax.add_patch(
        Rectangle((ws.x[0], ws.y[0]), ws.x[1] - ws.x[0], ws.y[1] - ws.y[0], fill=False, lw=1.5)
    )
    for shape in problem.checker.shapes:
        ax.add_patch(Polygon(shape.footprint, closed=True, color="0.35", alpha=0.7))
    if result.path is not None:
        waypoints = np.asarray(result.path.waypoints)
        ax.plot(waypoints[:, 0], waypoints[:, 1], "-", color="tab:blue", lw=2, label="base path")
        ax.quiver(
            waypoints[:, 0],
            waypoints[:, 1],
            np.cos(waypoints[:, 2]),
            np.sin(waypoints[:, 2]),
            color="tab:blue",
            angles="xy",
            scale=25,
            width=0.004,
        )
    ax.plot(*problem.start[:2], "o", color="tab:green", ms=10, label="start")
    ax.plot(*problem.goal[:2], "s", color="tab:red", ms=9, label="goal base")
    ax.plot(*problem.goal_pose[:2, 3], "*", color="tab:orange", ms=14, label="target end effector")
    ax.set_xlim(ws.x[0] - 0.1, ws.x[1] + 0.1)
    ax.set_ylim(ws.y[0] - 0.1, ws.y[1] + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    status = result.status.value
    cost = f", cost {result.final_cost:.2f}" if result.final_cost is not None else ""
    ax.set_title(f"{result.scene}: {result.planner}, seed {result.seed}: {status}{cost}")
    ax.legend(loc="upper left", fontsize=8)
    from io import BytesIO

    buffer = BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return write_atomic(path, buffer.getvalue())
