"""Occupancy maps as obstacles: the occupied cells of a map merged into few boxes.

A map of a building has thousands of occupied cells; each as its own box would make the
collision checker's candidate lists long. Cells are merged into axis-aligned rectangles (in
the map's frame) that cover exactly the occupied cells, no more: runs of occupied cells
along each column of the map, then identical runs of neighbouring columns into one
rectangle. Straight walls become one box each; a scanned map's ragged walls and clutter
become a box per irregularity. Each rectangle is a box obstacle from the floor to the map's
height, so everything that knows boxes (the exact check, the sphere pre-filter, the solid
floor raster, the regions' floor grid, the plot and the replay) takes maps as they are.

Measured on a 30 m x 15 m map of 5 cm cells: merged boxes against coal's height field and
octree, see the README (boxes: the checker's pre-filter bounds each exactly, and the exact
check stays a box test).
"""

from __future__ import annotations

import numpy as np

from hsplan.world.mapfile import OccupancyMap


def merge_cells(occupied: np.ndarray) -> np.ndarray:
    """Rectangles (K, 4) = (i0, i1, j0, j1), half open, whose union is exactly the True
    cells of the (nx, ny) mask, pairwise disjoint."""
    mask = np.asarray(occupied, dtype=bool)
    nx, ny = mask.shape
    if not mask.any():
        return np.zeros((0, 4), dtype=np.int64)
    # Runs along j in every column i: starts and ends of True stretches.
    padded = np.zeros((nx, ny + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    step = np.diff(padded, axis=1)
    si, sj = np.nonzero(step == 1)  # run starts (row-major: by column, then j)
    ei, ej = np.nonzero(step == -1)  # run ends, in the same order
    assert np.array_equal(si, ei)
    # Identical runs (same j0, j1) of consecutive columns are one rectangle.
    order = np.lexsort((si, ej, sj))
    i, j0, j1 = si[order], sj[order], ej[order]
    new = np.ones(len(i), dtype=bool)
    new[1:] = (j0[1:] != j0[:-1]) | (j1[1:] != j1[:-1]) | (i[1:] != i[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.append(first[1:], len(i)) - 1
    return np.column_stack([i[first], i[last] + 1, j0[first], j1[first]]).astype(np.int64)


def map_boxes(
    grid: OccupancyMap, height: float, unknown_occupied: bool
) -> tuple[np.ndarray, np.ndarray, float]:
    """The map's occupied cells as boxes: centres (K, 3) and sizes (K, 3) [m] in the world
    frame, and the yaw [rad] of every box (the map's)."""
    rect = merge_cells(grid.occupied(unknown_occupied))
    res = grid.resolution
    x0, y0, yaw = grid.origin
    # The two orientations (strips along the map's y, or along its x) merge differently:
    # keep whichever gives fewer boxes.
    other = merge_cells(grid.occupied(unknown_occupied).T)[:, [2, 3, 0, 1]]
    if len(other) < len(rect):
        rect = other
    lo = rect[:, [0, 2]] * res
    hi = rect[:, [1, 3]] * res
    centre_map = 0.5 * (lo + hi)
    c, s = np.cos(yaw), np.sin(yaw)
    centres = np.column_stack(
        [
            x0 + c * centre_map[:, 0] - s * centre_map[:, 1],
            y0 + s * centre_map[:, 0] + c * centre_map[:, 1],
            np.full(len(rect), 0.5 * height),
        ]
    )
    sizes = np.column_stack([hi - lo, np.full(len(rect), height)])
    return centres, sizes, float(yaw)
