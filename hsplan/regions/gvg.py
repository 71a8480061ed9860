"""The floor's generalized Voronoi graph (GVG), used to find narrow passages (Sec. IV-A).

"Avoiding obstacles in narrow passage": the GVG of the 2D workspace (x, y) is the set of
floor points equidistant to two or more distinct obstacles; its edges are traversed to find
the places where the base fits but the manipulator collides. Here the floor is a grid:

1. :func:`occupancy_grid` rasterises the obstacles met by a horizontal slab of heights,
2. :func:`generalized_voronoi` labels the obstacles (and the four room sides), computes the
   Euclidean distance transform of the free space with nearest-obstacle indices, keeps the
   free cells where the nearest obstacle changes (the ridges between two obstacles), thins
   them to one cell and turns them into a graph of junctions, endpoints and polylines.

All lengths in [m]; cell indices are (i, j) along (x, y).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hsplan.limits import check_grid
from hsplan.world.shapes import Shape

#: Slack [fraction of a cell] by which cell squares are shrunk in the overlap tests, so that an
#: obstacle face lying on a cell border (up to rounding) does not mark the cell beyond it.
_TOUCH = 1e-9
#: Sides of the prism circumscribing a tilted cylinder (vertical ones are exact discs).
_PRISM_SIDES = 32
#: The 8 neighbour offsets, in ring order (the bit order of the thinning look-up table).
_RING = ((-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1))


@dataclass(frozen=True, eq=False)
class FloorGrid:
    """A 2D occupancy grid of the floor: cell (i, j) is the square
    [x0 + i res, x0 + (i+1) res] x [y0 + j res, y0 + (j+1) res] [m]."""

    occupied: np.ndarray  #: (nx, ny) bool, True where an obstacle meets the slab over the cell
    x0: float  #: world x of cell (0, 0)'s lower corner [m]
    y0: float  #: world y of cell (0, 0)'s lower corner [m]
    resolution: float  #: cell edge [m]

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny)."""
        nx, ny = self.occupied.shape
        return int(nx), int(ny)

    def centers(self) -> np.ndarray:
        """World coordinates (nx, ny, 2) of the cell centres [m]."""
        nx, ny = self.shape
        xs = self.x0 + self.resolution * (np.arange(nx) + 0.5)
        ys = self.y0 + self.resolution * (np.arange(ny) + 0.5)
        return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """Integer indices (..., 2) of the cells holding the points xy (..., 2) [m].

        Points outside the grid are clipped to the nearest border cell.
        """
        xy = np.asarray(xy, dtype=float)
        origin = np.array([self.x0, self.y0])
        index = np.floor((xy - origin) / self.resolution).astype(np.int64)
        return np.clip(index, 0, np.array(self.shape) - 1)

    def world(self, ij: np.ndarray) -> np.ndarray:
        """World coordinates (..., 2) [m] of the centres of the cells ij (..., 2)."""
        origin = np.array([self.x0, self.y0])
        return origin + self.resolution * (np.asarray(ij, dtype=float) + 0.5)


@dataclass(frozen=True, eq=False)
class Voronoi:
    """The generalized Voronoi graph of a :class:`FloorGrid`'s free space.

    Two GVG cells are neighbours when 8-adjacent, except diagonal pairs that have a GVG cell
    4-adjacent to both (that step is two 4-steps; so the corner of a ridge or a junction is
    not a triangle of cells). ``vertices`` are the cells with 3 or more neighbours
    (junctions), exactly one (endpoints) or none (isolated cells); every other cell has
    exactly two. ``edges`` are polylines of indices into ``cells``, consecutive entries
    neighbours: each runs from a vertex to a vertex (possibly the same one) through cells of
    two neighbours, or, for a loop without any vertex, starts and ends at the same cell
    (first index repeated last); an isolated cell is the one-entry edge ``[v]``. Every
    neighbour pair is a consecutive pair of exactly one edge, so the edges cover every cell.
    """

    cells: np.ndarray  #: (m, 2) int cell indices (i, j), sorted lexicographically
    points: np.ndarray  #: (m, 2) world coordinates of the cell centres [m]
    clearance: np.ndarray  #: (m,) distance to the nearest obstacle or room side [m]
    vertices: np.ndarray  #: (k,) int indices into cells: junctions, endpoints, isolated cells
    edges: list[np.ndarray]  #: int polylines of indices into cells


# --------------------------------------------------------------------------------------------
# Occupancy


def occupancy_grid(
    shapes: Sequence[Shape],
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    resolution: float,
    z_range: tuple[float, float],
) -> FloorGrid:
    """Rasterise the obstacles met by the slab of heights ``z_range`` onto a floor grid.

    The grid starts at (x_range[0], y_range[0]) with square cells of side ``resolution``
    [m], enough of them to cover the ranges (the last row/column may stick out by less than
    a cell). A cell is occupied when the floor projection (footprint) of the part of an
    obstacle inside the slab z_lo <= z <= z_hi [m] (infinite bounds allowed) overlaps the
    cell's square; a footprint only touching the square's border, to within 1e-9 of a cell,
    does not count, so obstacles aligned with the grid are not grown by a cell.

    Footprints: a box (meshes come as their local bounding box) is clipped by the slab
    exactly, whatever its rotation, and its footprint is the convex hull of the clipped
    polyhedron's projected vertices; a sphere gives the disc of its slab section of largest
    radius; a vertical cylinder the disc of its radius when its height span meets the slab;
    a tilted cylinder is replaced by its circumscribed 32-sided prism, clipped like a box
    (conservative).
    """
    (x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi) = x_range, y_range, z_range
    if not resolution > 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    if not (x_lo < x_hi and y_lo < y_hi):
        raise ValueError(f"empty floor range x={x_range}, y={y_range}")
    if not z_lo <= z_hi:
        raise ValueError(f"z_range lower bound {z_lo} is above {z_hi}")
    nx = max(1, math.ceil((x_hi - x_lo) / resolution - 1e-9))
    ny = max(1, math.ceil((y_hi - y_lo) / resolution - 1e-9))
    check_grid(
        (nx, ny),
        "floor grid of the narrow-passage analysis",
        "use a coarser region_floor_resolution or a smaller workspace",
    )
    grid = FloorGrid(np.zeros((nx, ny), dtype=bool), float(x_lo), float(y_lo), float(resolution))
    # Boxes aligned with the world axes (walls, a map's cells) are rectangles on the floor:
    # marked all at once, as the voxels of an octree are; the others one by one.
    is_aligned = [s.kind == "box" and s.voxels is None and _axis_aligned(s) for s in shapes]
    aligned = [s for s, a in zip(shapes, is_aligned, strict=True) if a]
    if aligned:
        lower = np.array([s.pose[:3, 3] + s.center - s.half for s in aligned])
        upper = np.array([s.pose[:3, 3] + s.center + s.half for s in aligned])
        inside = (lower[:, 2] <= z_hi) & (upper[:, 2] >= z_lo)
        _mark_boxes(grid, lower[inside, :2], upper[inside, :2])
    for shape, a in zip(shapes, is_aligned, strict=True):
        if not a:
            _rasterise(grid, shape, float(z_lo), float(z_hi))
    return grid


def _axis_aligned(shape: Shape) -> bool:
    return bool(np.array_equal(np.asarray(shape.pose)[:3, :3], np.eye(3)))


def _rasterise(grid: FloorGrid, shape: Shape, z_lo: float, z_hi: float) -> None:
    """Mark in ``grid.occupied`` (in place) the cells under ``shape``'s slab section."""
    if shape.voxels is not None:  # an octree: its voxels, not its whole bounding box
        inside = (shape.voxels[:, 0, 2] <= z_hi) & (shape.voxels[:, 1, 2] >= z_lo)
        _mark_boxes(grid, shape.voxels[inside, 0, :2], shape.voxels[inside, 1, :2])
        return
    rotation = np.asarray(shape.pose, dtype=float)[:3, :3]
    origin = rotation @ np.asarray(shape.center, dtype=float) + np.asarray(shape.pose)[:3, 3]
    half = np.asarray(shape.half, dtype=float)
    if shape.kind == "sphere":
        r = float(half[0])
        gap = max(z_lo - origin[2], origin[2] - z_hi, 0.0)
        if gap <= r:
            _mark_disc(grid, origin[:2], math.sqrt(r * r - gap * gap))
        return
    if shape.kind == "cylinder" and abs(rotation[2, 2]) >= 1.0 - 1e-12:
        if origin[2] - half[2] <= z_hi and origin[2] + half[2] >= z_lo:
            _mark_disc(grid, origin[:2], float(half[0]))
        return
    if shape.kind == "box":
        local, edges = _box_polyhedron(half)
    elif shape.kind == "cylinder":
        local, edges = _prism_polyhedron(float(half[0]), float(half[2]))
    else:
        raise ValueError(f"shape '{shape.name}': unknown kind '{shape.kind}'")
    footprint = _slab_section(local @ rotation.T + origin, edges, z_lo, z_hi)
    if len(footprint):
        _mark_polygon(grid, _convex_hull(footprint))


def _box_polyhedron(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8, 3) and edges (12, 2) of the box of half extents ``half`` at the origin."""
    signs = np.array([[(k >> b) & 1 for b in range(3)] for k in range(8)]) * 2.0 - 1.0
    edges = [(k, k | (1 << b)) for k in range(8) for b in range(3) if not k & (1 << b)]
    return signs * half, np.array(edges)


def _prism_polyhedron(radius: float, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """The prism circumscribing the cylinder of axis z: vertices (2n, 3), edges (3n, 2)."""
    n = _PRISM_SIDES
    angles = 2.0 * np.pi * np.arange(n) / n
    rho = radius / math.cos(math.pi / n)
    ring = np.column_stack([rho * np.cos(angles), rho * np.sin(angles)])
    vertices = np.vstack(
        [np.column_stack([ring, np.full(n, z)]) for z in (-half_length, half_length)]
    )
    k = np.arange(n)
    edges = np.vstack(
        [
            np.column_stack([k, (k + 1) % n]),
            np.column_stack([k, k + n]),
            n + np.column_stack([k, (k + 1) % n]),
        ]
    )
    return vertices, edges


def _slab_section(vertices: np.ndarray, edges: np.ndarray, z_lo: float, z_hi: float) -> np.ndarray:
    """Floor projections (p, 2) of the vertices of a convex polyhedron clipped by a slab.

    The clipped polyhedron's vertices are the polyhedron's vertices inside the slab and the
    crossings of its edges with the slab's two planes; empty when the slab misses it.
    """
    z = vertices[:, 2]
    points = [vertices[(z >= z_lo) & (z <= z_hi), :2]]
    a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
    for plane in (z_lo, z_hi):
        if not math.isfinite(plane):
            continue
        cross = (a[:, 2] - plane) * (b[:, 2] - plane) < 0.0
        if cross.any():
            t = (plane - a[cross, 2]) / (b[cross, 2] - a[cross, 2])
            points.append(a[cross, :2] + t[:, None] * (b[cross, :2] - a[cross, :2]))
    return np.vstack(points)


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (h, 2) of 2D points (Andrew's monotone chain).

    Degenerate inputs give one point or the two ends of a segment.
    """
    unique = np.unique(np.round(points, 12), axis=0)
    if len(unique) <= 2:
        return unique
    pts = [tuple(p) for p in unique.tolist()]

    def turn(o: tuple[float, ...], a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, ...]] = []
    for p in pts:
        while len(lower) >= 2 and turn(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, ...]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and turn(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _window(
    grid: FloorGrid, lo: np.ndarray, hi: np.ndarray
) -> tuple[slice, slice, np.ndarray, np.ndarray] | None:
    """Cell slices around the world box [lo, hi] (one cell of margin) and their centres."""
    nx, ny = grid.shape
    res = grid.resolution
    i0 = max(0, math.floor((lo[0] - grid.x0) / res) - 1)
    i1 = min(nx - 1, math.floor((hi[0] - grid.x0) / res) + 1)
    j0 = max(0, math.floor((lo[1] - grid.y0) / res) - 1)
    j1 = min(ny - 1, math.floor((hi[1] - grid.y0) / res) + 1)
    if i0 > i1 or j0 > j1:
        return None
    xs = grid.x0 + res * (np.arange(i0, i1 + 1) + 0.5)
    ys = grid.y0 + res * (np.arange(j0, j1 + 1) + 0.5)
    cx, cy = np.meshgrid(xs, ys, indexing="ij")
    return slice(i0, i1 + 1), slice(j0, j1 + 1), cx, cy


def _mark_disc(grid: FloorGrid, center: np.ndarray, radius: float) -> None:
    """Mark the cells whose (slightly shrunk) square meets the disc (center [m], radius [m])."""
    window = _window(grid, center - radius, center + radius)
    if window is None:
        return
    si, sj, cx, cy = window
    half = grid.resolution * (0.5 - _TOUCH)
    dx = np.maximum(np.abs(cx - center[0]) - half, 0.0)
    dy = np.maximum(np.abs(cy - center[1]) - half, 0.0)
    grid.occupied[si, sj] |= dx * dx + dy * dy <= radius * radius


def _mark_polygon(grid: FloorGrid, hull: np.ndarray) -> None:
    """Mark the cells whose (slightly shrunk) square meets the convex polygon ``hull`` (h, 2).

    Separating axis test: the square and the polygon overlap iff their projections overlap
    on x, on y and on every polygon edge normal.
    """
    window = _window(grid, hull.min(axis=0), hull.max(axis=0))
    if window is None:
        return
    si, sj, cx, cy = window
    half = grid.resolution * (0.5 - _TOUCH)
    axes = [np.array([1.0, 0.0]), np.array([0.0, 1.0])]
    if len(hull) >= 2:
        sides = np.roll(hull, -1, axis=0) - hull
        axes += [np.array([s[1], -s[0]]) for s in sides if np.any(s != 0.0)]
    inside = np.ones(cx.shape, dtype=bool)
    for axis in axes:
        center = axis[0] * cx + axis[1] * cy
        reach = half * (abs(axis[0]) + abs(axis[1]))
        proj = hull @ axis
        inside &= (center + reach >= proj.min()) & (center - reach <= proj.max())
    grid.occupied[si, sj] |= inside


def _mark_boxes(grid: FloorGrid, lower: np.ndarray, upper: np.ndarray) -> None:
    """Mark the cells whose (slightly shrunk) square meets one of the axis-aligned rectangles
    [lower[k], upper[k]] (K, 2) [m]: the voxels of an octree, all at once."""
    if not len(lower):
        return
    nx, ny = grid.occupied.shape
    origin = np.array([grid.x0, grid.y0])
    first = np.ceil((lower - origin) / grid.resolution - 1.0 + _TOUCH).astype(np.int64)
    last = np.floor((upper - origin) / grid.resolution - _TOUCH).astype(np.int64)
    first = np.maximum(first, 0)
    last = np.minimum(last, (nx - 1, ny - 1))
    keep = np.all(last >= first, axis=1)
    first, last = first[keep], last[keep] + 1
    if not len(first):
        return
    # Rectangles of any size at once: +1 / -1 at their corners, summed along both axes.
    corners = np.zeros((nx + 1, ny + 1), dtype=np.int32)
    np.add.at(corners, (first[:, 0], first[:, 1]), 1)
    np.add.at(corners, (first[:, 0], last[:, 1]), -1)
    np.add.at(corners, (last[:, 0], first[:, 1]), -1)
    np.add.at(corners, (last[:, 0], last[:, 1]), 1)
    grid.occupied[corners.cumsum(axis=0).cumsum(axis=1)[:nx, :ny] > 0] = True


# --------------------------------------------------------------------------------------------
# Generalized Voronoi graph


def generalized_voronoi(grid: FloorGrid, *, min_clearance: float = 0.0) -> Voronoi:
    """The generalized Voronoi graph of the free cells of ``grid``.

    Obstacles are the 8-connected components of occupied cells plus the four room sides
    (the cells just outside the grid, each side its own obstacle). The Euclidean distance
    transform of the free space (on the grid padded by one cell of room side) gives every
    cell its nearest obstacle cell. The ridge is where the nearest obstacle changes: for
    every pair of 4-adjacent cells with different nearest obstacles, the free one of the two
    nearer the bisector of the two obstacle cells is kept (on a tie the one of lower (i, j),
    so a ridge between parallel walls an even number of cells apart keeps its lower side).
    The ridge is then thinned to one cell by removing, lowest clearance first, cells that
    are simple (their removal changes neither the 8-connectivity of the ridge nor the
    4-connectivity of its complement) and not endpoints; cells of clearance below
    ``min_clearance`` [m] are dropped last. The clearance of a cell is its centre's distance
    to the nearest obstacle cell's centre minus half a cell [m] (exact for axis-aligned
    walls, at most 0.21 cell above the distance to the occupied squares otherwise).

    The graph (see :class:`Voronoi`) links 8-adjacent GVG cells.
    """
    from scipy import ndimage  # ~0.2-0.4 s: imported by the commands that find passages only

    occupied = np.asarray(grid.occupied, dtype=bool)
    nx, ny = occupied.shape
    blocked = np.ones((nx + 2, ny + 2), dtype=bool)
    blocked[1:-1, 1:-1] = occupied
    labels = np.zeros(blocked.shape, dtype=np.int64)
    inner, count = ndimage.label(occupied, structure=np.ones((3, 3), dtype=bool))
    labels[1:-1, 1:-1] = inner
    labels[0, :] = count + 1  # x below the grid (corners never are a strict nearest cell)
    labels[-1, :] = count + 2  # x above
    labels[1:-1, 0] = count + 3  # y below
    labels[1:-1, -1] = count + 4  # y above
    free = ~blocked
    distance, feature = ndimage.distance_transform_edt(free, return_indices=True)
    nearest = labels[feature[0], feature[1]]
    ridge = _ridge(free, nearest, feature)
    _thin(ridge, distance)

    cells = np.argwhere(ridge[1:-1, 1:-1])
    clearance = (distance[cells[:, 0] + 1, cells[:, 1] + 1] - 0.5) * grid.resolution
    keep = clearance >= min_clearance
    cells, clearance = cells[keep], clearance[keep]
    vertices, edges = _graph(cells, (nx, ny))
    return Voronoi(cells, grid.world(cells), clearance, vertices, edges)


def _ridge(free: np.ndarray, nearest: np.ndarray, feature: np.ndarray) -> np.ndarray:
    """Free cells on the border between regions of different nearest obstacles, one side."""
    ridge = np.zeros(free.shape, dtype=bool)
    coords = np.indices(free.shape).astype(float)
    fx, fy = feature.astype(float)
    for axis in (0, 1):
        p = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        q = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        differ = (nearest[p] != nearest[q]) & (free[p] | free[q])
        px, py, qx, qy = coords[0][p], coords[1][p], coords[0][q], coords[1][q]
        # How much farther each cell is from the other side's obstacle than from its own.
        excess_p = np.hypot(px - fx[q], py - fy[q]) - np.hypot(px - fx[p], py - fy[p])
        excess_q = np.hypot(qx - fx[p], qy - fy[p]) - np.hypot(qx - fx[q], qy - fy[q])
        take_p = differ & free[p] & (~free[q] | (excess_p <= excess_q + 1e-9))
        take_q = differ & free[q] & ~take_p
        ridge[p] |= take_p
        ridge[q] |= take_q
    return ridge


@functools.cache
def simple_table() -> np.ndarray:
    """For each 8-neighbourhood code (bit b set: neighbour _RING[b] in the set), whether the
    centre is a simple point: one 8-component of neighbours, one 4-component of background
    4-adjacent to the centre."""
    from scipy import ndimage

    table = np.zeros(256, dtype=bool)
    four = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
    for code in range(256):
        patch = np.zeros((3, 3), dtype=bool)
        for bit, (di, dj) in enumerate(_RING):
            patch[1 + di, 1 + dj] = bool(code >> bit & 1)
        _, fg = ndimage.label(patch, structure=np.ones((3, 3), dtype=bool))
        background = ~patch
        background[1, 1] = False
        bg_labels, _ = ndimage.label(background, structure=four)
        touching = {int(bg_labels[1 + di, 1 + dj]) for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1))}
        touching.discard(0)
        table[code] = fg == 1 and len(touching) == 1
    return table


def _codes(mask: np.ndarray) -> np.ndarray:
    """8-neighbourhood codes of the interior cells of ``mask`` (shape minus 2 per axis)."""
    h, w = mask.shape
    code = np.zeros((h - 2, w - 2), dtype=np.int64)
    for bit, (di, dj) in enumerate(_RING):
        code |= mask[1 + di : h - 1 + di, 1 + dj : w - 1 + dj].astype(np.int64) << bit
    return code


def _thin(ridge: np.ndarray, distance: np.ndarray) -> None:
    """Thin ``ridge`` (in place; its outer ring must be empty) to one cell where possible.

    Repeatedly removes the simple non-endpoint cells, lowest ``distance`` first (ties by
    (i, j)), re-checking each against the current ridge, until none is left.
    """
    table = simple_table()
    popcount = np.array([bin(c).count("1") for c in range(256)])
    while True:
        code = _codes(ridge)
        candidate = ridge[1:-1, 1:-1] & table[code] & (popcount[code] >= 2)
        ci, cj = np.nonzero(candidate)
        if not len(ci):
            return
        ci, cj = ci + 1, cj + 1
        order = np.lexsort((cj, ci, distance[ci, cj]))
        removed = 0
        for i, j in zip(ci[order].tolist(), cj[order].tolist(), strict=True):
            c = 0
            for bit, (di, dj) in enumerate(_RING):
                if ridge[i + di, j + dj]:
                    c |= 1 << bit
            if table[c] and popcount[c] >= 2:
                ridge[i, j] = False
                removed += 1
        if not removed:
            return


def _graph(cells: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Vertices and polylines of the 8-adjacency graph of ``cells`` (see :class:`Voronoi`)."""
    m = len(cells)
    index = np.full((shape[0] + 2, shape[1] + 2), -1, dtype=np.int64)
    index[cells[:, 0] + 1, cells[:, 1] + 1] = np.arange(m)
    ci, cj = cells[:, 0] + 1, cells[:, 1] + 1
    columns = []
    for di, dj in _RING:
        column = index[ci + di, cj + dj]
        if di and dj:  # a diagonal step with a GVG cell at the corner is two 4-steps
            column = np.where((index[ci + di, cj] >= 0) | (index[ci, cj + dj] >= 0), -1, column)
        columns.append(column)
    neighbours_arr = np.stack(columns, axis=1).reshape(m, len(_RING))
    degree = (neighbours_arr >= 0).sum(axis=1)
    # Each row's neighbours in ring order: the valid entries first (a stable sort of the
    # validity flags), cut to the row's degree.
    order = np.argsort(neighbours_arr < 0, axis=1, kind="stable")
    packed = np.take_along_axis(neighbours_arr, order, axis=1).tolist()
    neighbours = [row[:d] for row, d in zip(packed, degree.tolist(), strict=True)]
    is_vertex = degree != 2
    vertices = np.flatnonzero(is_vertex)
    used: set[tuple[int, int]] = set()
    covered = np.zeros(m, dtype=bool)
    edges: list[np.ndarray] = []

    def walk(start: int, first: int) -> list[int]:
        path, prev, cur = [start, first], start, first
        used.add((min(start, first), max(start, first)))
        while not is_vertex[cur] and cur != start:
            a, b = neighbours[cur]
            nxt = b if a == prev else a
            used.add((min(cur, nxt), max(cur, nxt)))
            path.append(nxt)
            prev, cur = cur, nxt
        return path

    for v in vertices.tolist():
        if degree[v] == 0:
            edges.append(np.array([v], dtype=np.int64))
        for u in neighbours[v]:
            if (min(u, v), max(u, v)) not in used:
                edges.append(np.array(walk(v, u), dtype=np.int64))
    for edge in edges:
        covered[edge] = True
    for s in np.flatnonzero(~covered).tolist():  # loops made of two-neighbour cells only
        if not covered[s]:
            loop = np.array(walk(s, neighbours[s][0]), dtype=np.int64)
            covered[loop] = True
            edges.append(loop)
    return vertices, edges
