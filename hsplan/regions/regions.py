"""Manipulation regions R_m over the base grid R (Sec. IV-A), as one reusable product.

R_m = the inverse-reachability cells of the target pose p_goal (the base there can reach it)
plus the narrow-passage cells found along the floor's generalized Voronoi graph. Everything
else is R_b. :func:`compute_regions` builds them; :func:`save_regions` / :func:`load_regions`
store them so that planners and ``hsplan regions`` share one result.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hsplan.config.scene import Workspace
from hsplan.errors import ConfigError
from hsplan.io import write_atomic
from hsplan.regions import gvg, models
from hsplan.regions.grid import BaseGrid
from hsplan.regions.gvg import generalized_voronoi, occupancy_grid
from hsplan.regions.inverse import InverseReachability, region_inverse_reachability
from hsplan.regions.models import base_cover, sphere_models
from hsplan.regions.narrow import narrow_passage_cells
from hsplan.regions.reachability import ReachabilityMap
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker

#: Cell labels (bit flags) of the saved grid.
REACHABLE = 1
NARROW = 2
REGIONS_FORMAT = 1


#: The ranges of the region parameters (shared with the harmonious planner's ``region_*``).
GridCell = Annotated[float, Field(ge=0.01, le=10.0)]
HeadingCell = Annotated[float, Field(ge=0.01, le=float(2 * np.pi))]
FloorCell = Annotated[float, Field(ge=0.005, le=1.0)]
Probes = Annotated[int, Field(gt=0, le=1000)]
Headings = Annotated[int, Field(gt=0, le=64)]


class RegionParams(BaseModel):
    """Grid and analysis settings (the paper's 0.1 m and 30 degree cells by default)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    resolution: GridCell = Field(default=0.1, description="Base grid cell in x and y [m].")
    theta_resolution: HeadingCell = Field(
        default=float(np.pi / 6), description="Base grid cell in theta [rad]."
    )
    floor_resolution: FloorCell = Field(default=0.05, description="GVG floor grid cell [m].")
    probes: Probes = Field(default=8, description="Base poses looked up per grid cell.")
    headings: Headings = Field(
        default=2, description="Random headings tried per heading cell along the GVG."
    )
    seed: int = Field(default=0, ge=0, description="Seed of probes and GVG headings.")


@dataclass(frozen=True)
class ManipulationRegions:
    """R_m on the base grid, with what it was computed from."""

    scene: str
    grid: BaseGrid
    labels: np.ndarray  #: (nx, ny, nt) uint8: REACHABLE | NARROW bits; 0 is R_b
    scores: np.ndarray  #: (nx, ny, nt) inverse reachability scores
    target: np.ndarray  #: p_goal, 4x4 world
    gvg_points: np.ndarray  #: (m, 2) [m]
    gvg_edges: list[np.ndarray]  #: polylines of indices into gvg_points
    gvg_clearance: np.ndarray  #: (m,) [m]
    timings: dict[str, float] = field(default_factory=dict)  #: per step [s]
    inverse: InverseReachability | None = None

    @property
    def manipulation(self) -> np.ndarray:
        """Boolean (nx, ny, nt): the cells of R_m."""
        return self.labels > 0

    def summary(self) -> dict[str, object]:
        """Cell counts and timings, JSON-ready."""
        return {
            "scene": self.scene,
            "grid": {
                "x0": self.grid.x0,
                "y0": self.grid.y0,
                "resolution": self.grid.resolution,
                "theta_cells": self.grid.nt,
                "shape": list(self.grid.shape),
            },
            "cells": int(self.grid.size),
            "manipulation_cells": int(self.manipulation.sum()),
            "reachability_cells": int(((self.labels & REACHABLE) > 0).sum()),
            "narrow_passage_cells": int(((self.labels & NARROW) > 0).sum()),
            "both": int((self.labels == REACHABLE | NARROW).sum()),
            "base_cells": int((self.labels == 0).sum()),
            "gvg_points": len(self.gvg_points),
            "gvg_edges": len(self.gvg_edges),
            "timings_s": self.timings,
        }


@dataclass(frozen=True)
class RegionInputs:
    """What region identification reads: the robot, its checker (the obstacles), the base's
    workspace bounds, the target pose and the predefined arm posture q_pre. A
    :class:`~hsplan.problem.Problem` gives them with
    :meth:`~hsplan.problem.Problem.region_inputs`."""

    name: str  #: the scene's name, recorded with the regions
    robot: RobotModel
    checker: CollisionChecker
    workspace: Workspace
    goal_pose: np.ndarray  #: p_goal, 4x4 in the world frame
    predefined: np.ndarray  #: q_pre [rad]
    #: the poses whose inverse reachability makes R_m: (goal_pose,) for an exact target, the
    #: representatives of a target region (:meth:`~hsplan.robot.targets.TargetRegion.representatives`)
    targets: tuple[np.ndarray, ...] = ()


def warm_up() -> None:
    """What region identification computes once per process (the sphere-model kernel, the
    thinning table), done before a planner's clock starts as for the engine's kernels."""
    models.warm_up()
    gvg.simple_table()


def base_free_cells(
    robot: RobotModel,
    checker: CollisionChecker,
    grid: BaseGrid,
    cells: np.ndarray,
    covers: list[tuple[np.ndarray, np.ndarray]] | None = None,
) -> np.ndarray:
    """Whether the armless robot (bodies rigid with the base) is free at each cell centre.

    Exact coal checks of those bodies against the obstacles within reach, at the cells where
    their sphere cover touches something; ``cells`` (N, 3) indices. ``covers`` as for
    :func:`~hsplan.regions.models.sphere_models`.
    """
    parents = [g.parentJoint for g in checker.geom_model.geometryObjects]
    rigid = [k for k in range(checker.n_robot) if parents[k] <= 1]
    centers = grid.centers()[cells[:, 0], cells[:, 1], cells[:, 2]]
    free = np.ones(len(cells), dtype=bool)
    if not len(cells) or not checker.shapes:
        return free
    # Per cell, only the obstacles within the robot's reach of it, and only at the cells
    # where the cover of the bodies rigid with the base touches something.
    touching = base_cover(checker, covers).collides(checker, centers)
    pose, obstacle = checker.obstacles_near(centers)
    keep = touching[pose]
    pose, obstacle = pose[keep], obstacle[keep]
    q = np.concatenate([np.zeros(3), np.clip(0.0, robot.arm_lower, robot.arm_upper)])
    bounds = np.flatnonzero(np.diff(pose)) + 1
    for rows in np.split(np.arange(len(pose)), bounds) if len(pose) else ():
        n = int(pose[rows[0]])
        q[:3] = centers[n]
        checker.place(q)
        free[n] = not any(
            checker.body_hits_obstacle(k, o) for o in obstacle[rows].tolist() for k in rigid
        )
    return free


def compute_regions(
    inputs: RegionInputs, reach: ReachabilityMap, params: RegionParams | None = None
) -> ManipulationRegions:
    """R_m for a target pose, predefined posture and obstacles."""
    params = params or RegionParams()
    rng = np.random.default_rng(params.seed)
    timings: dict[str, float] = {}
    ws = inputs.workspace
    grid = BaseGrid.cover(ws.x, ws.y, params.resolution, params.theta_resolution)

    start = perf_counter()
    targets = inputs.targets or (inputs.goal_pose,)
    inverse = region_inverse_reachability(reach, grid, targets, probes=params.probes, rng=rng)
    timings["inverse_reachability"] = perf_counter() - start

    start = perf_counter()
    covers = reach.covers() if len(reach.cover_counts) == inputs.robot.geom_model.ngeoms else None
    s_b, s_m = sphere_models(inputs.checker, inputs.predefined, covers)
    timings["sphere_models"] = perf_counter() - start

    start = perf_counter()
    candidates = np.argwhere(inverse.scores > 0)
    free = base_free_cells(inputs.robot, inputs.checker, grid, candidates, covers)
    blocked = candidates[~free]
    scores = inverse.scores.copy()
    scores[blocked[:, 0], blocked[:, 1], blocked[:, 2]] = 0.0
    base_blocked = np.zeros(grid.shape, dtype=bool)
    base_blocked[blocked[:, 0], blocked[:, 1], blocked[:, 2]] = True
    inverse = InverseReachability(grid, scores, base_blocked)
    timings["base_collision"] = perf_counter() - start

    start = perf_counter()
    low = float(min((s_b.centers[:, 2] - s_b.radii).min(), (s_m.centers[:, 2] - s_m.radii).min()))
    high = float(max((s_b.centers[:, 2] + s_b.radii).max(), (s_m.centers[:, 2] + s_m.radii).max()))
    floor = occupancy_grid(
        inputs.checker.shapes, ws.x, ws.y, params.floor_resolution, (max(low, 0.0), high)
    )
    timings["occupancy"] = perf_counter() - start

    start = perf_counter()
    voronoi = generalized_voronoi(floor)
    timings["gvg"] = perf_counter() - start

    start = perf_counter()
    narrow = narrow_passage_cells(
        inputs.checker,
        grid,
        voronoi.points,
        s_b,
        s_m,
        rng,
        voronoi.clearance,
        headings=params.headings,
        base_shrink=inputs.robot.config.region_spheres.max_radius,
    )
    timings["narrow_passages"] = perf_counter() - start

    labels = np.zeros(grid.shape, dtype=np.uint8)
    labels[scores > 0] |= REACHABLE
    labels[narrow] |= NARROW
    timings["total"] = sum(timings.values())
    return ManipulationRegions(
        inputs.name,
        grid,
        labels,
        scores,
        inputs.goal_pose.copy(),
        voronoi.points,
        [np.asarray(e) for e in voronoi.edges],
        voronoi.clearance,
        timings,
        inverse,
    )


def save_regions(
    regions: ManipulationRegions, path: str | Path, *, create_parent: bool = False
) -> Path:
    """Write the regions (atomically) as a compressed .npz with a JSON header."""
    g = regions.grid
    meta = {
        "format": REGIONS_FORMAT,
        "scene": regions.scene,
        "grid": [g.x0, g.y0, g.resolution, g.nx, g.ny, g.nt],
        "timings": regions.timings,
        "labels": {
            "0": "base region R_b",
            str(REACHABLE): "reachability",
            str(NARROW): "narrow passage",
        },
    }
    lengths = np.array([len(e) for e in regions.gvg_edges], dtype=np.int64)
    edges = np.concatenate(regions.gvg_edges) if regions.gvg_edges else np.zeros(0, np.int64)
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        meta=np.array(json.dumps(meta)),
        labels=regions.labels,
        scores=regions.scores.astype(np.float32),
        target=regions.target,
        gvg_points=regions.gvg_points,
        gvg_clearance=regions.gvg_clearance,
        gvg_edge_lengths=lengths,
        gvg_edges=edges,
    )
    return write_atomic(path, buffer.getvalue(), create_parent=create_parent)


def load_regions(path: str | Path) -> ManipulationRegions:
    """Read regions written by :func:`save_regions`; a clear error if it is not such a file."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("format") != REGIONS_FORMAT:
                raise ConfigError(
                    f"regions file format {meta.get('format')} is not {REGIONS_FORMAT}", source=path
                )
            x0, y0, res, nx, ny, nt = meta["grid"]
            grid = BaseGrid(float(x0), float(y0), float(res), int(nx), int(ny), int(nt))
            lengths = data["gvg_edge_lengths"]
            edges = np.split(data["gvg_edges"], np.cumsum(lengths)[:-1]) if len(lengths) else []
            labels, scores = data["labels"], data["scores"].astype(float)
            if labels.shape != grid.shape or scores.shape != grid.shape:
                raise ConfigError("regions file: grid and arrays disagree", source=path)
            return ManipulationRegions(
                meta["scene"],
                grid,
                labels,
                scores,
                data["target"],
                data["gvg_points"],
                list(edges),
                data["gvg_clearance"],
                dict(meta.get("timings", {})),
            )
    except FileNotFoundError:
        raise ConfigError("regions file not found", source=path) from None
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(
            f"not a readable hsplan regions file ({type(exc).__name__})", source=path
        ) from None
