"""Narrow-passage cells of R_m (Sec. IV-A): walk the GVG of the floor with the sphere models.

At every GVG point, for every heading cell, S_b (the base) and S_m (the arm in the predefined
posture) are placed at random headings inside the cell (stratified: one in each of
``headings`` equal slices of the cell); where S_b is free but S_m collides, the base can be
there but the arm has to change posture: that (x, y, theta) cell is a narrow-passage cell.
S_b is tested with its spheres shrunk by the cover radius, so that it approximates the base's
surface rather than bulging past it (a tight passage would otherwise look blocked); S_m is
tested as the full cover.
"""

from __future__ import annotations

import numpy as np

from hsplan.regions.grid import BaseGrid
from hsplan.regions.models import SphereModel
from hsplan.world.collision import CollisionChecker


def narrow_passage_cells(
    checker: CollisionChecker,
    grid: BaseGrid,
    points: np.ndarray,
    base_model: SphereModel,
    arm_model: SphereModel,
    rng: np.random.Generator,
    clearance: np.ndarray | None = None,
    *,
    headings: int = 2,
    base_shrink: float = 0.0,
) -> np.ndarray:
    """Boolean (nx, ny, nt): cells where S_b is free and S_m collides along the GVG ``points``.

    ``points`` (m, 2) are GVG points [m] in the world frame, walked at the base grid's
    resolution (one point per x-y cell). With ``clearance`` (m,) [m], the distance from each
    point to the nearest obstacle on the floor, points farther from every obstacle than the
    arm model reaches are skipped: S_m cannot touch anything there.
    """
    marked = np.zeros(grid.shape, dtype=bool)
    if not len(points):
        return marked
    keep = np.ones(len(points), dtype=bool)
    if clearance is not None:
        reach = float(
            (np.hypot(arm_model.centers[:, 0], arm_model.centers[:, 1]) + arm_model.radii).max()
        )
        keep &= clearance <= reach
    xy_cells = grid.cell_of(np.column_stack([points, np.zeros(len(points))]))[:, :2]
    _, first = np.unique(xy_cells[keep], axis=0, return_index=True)
    points = points[np.flatnonzero(keep)[np.sort(first)]]
    if not len(points):
        return marked
    nt, m = grid.nt, headings
    slots = np.arange(nt * m)  # slot s: cell s // m, slice s % m
    jitter = rng.random((len(points), nt * m))
    theta = -np.pi + grid.theta_resolution * ((slots // m) + ((slots % m) + jitter) / m)
    poses = np.column_stack(
        [np.repeat(points[:, 0], nt * m), np.repeat(points[:, 1], nt * m), theta.ravel()]
    )
    # S_b only where S_m collides: the arm's model is the smaller one, and off the passages
    # it rarely touches anything.
    arm_hits = arm_model.collides(checker, poses)
    hits = np.zeros(len(poses), dtype=bool)
    hits[arm_hits] = ~base_model.collides(checker, poses[arm_hits], shrink=base_shrink)
    cells = grid.cell_of(poses[hits])
    # A hit marks the cell of its own heading (its random heading lies in that cell).
    k = np.tile(slots // m, len(points))[hits]
    marked[cells[:, 0], cells[:, 1], k] = True
    return marked
