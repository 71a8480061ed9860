"""Certain collisions of the robot's base with solid obstacles: a cheap edge pre-filter.

The question: which roadmap edges certainly collide, before anything is collision-checked?
In a walled flat most of the edges a k-nearest rule proposes run through a wall; a lazy
planner would find each one invalid only when it lies on a candidate path, at the price of a
graph search each. Walls and furniture bodies are solid from the floor up, so a point of the
base's collision mesh that lies strictly inside one of them is a collision whatever the arm
does, and a floor raster answers that in a few lookups.

- :class:`SolidFloor` rasterises the floor (2.5 cm cells). A cell is *solid* over the heights
  ``(lo, hi)`` when its whole square, times those heights, lies inside one box or cylinder
  obstacle standing upright (shrunk by a 1 mm margin); other obstacles are never solid.
- The *base points* are vertices of the collision meshes rigid with the base (the extreme ones
  in 16 horizontal directions), in the base frame.
- A base pose is *certainly colliding* when a base point, placed by it, falls in a solid cell
  between the cell's heights. Such a point is a vertex of the base's mesh strictly inside an
  obstacle, so the triangles around it intersect the obstacle and coal's exact check of that
  robot-obstacle pair reports a collision: the verdict agrees with the exact check.

:meth:`SolidFloor.blocked_edges` applies this to states of edges, the very states the edge
check would visit (``t = i / m`` at the edge resolution, every ``stride``-th), so an edge it
rejects is one the edge check would find invalid.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
from numba import njit

from hsplan.limits import MAX_GRID_CELLS
from hsplan.world.edt import distance_to_solid
from hsplan.world.shapes import Shape

#: Obstacles are shrunk by this much [m] before a cell counts as inside them.
MARGIN = 1e-3


@dataclass(frozen=True)
class SolidFloor:
    """Solid floor cells and the base points tested against them."""

    x0: float
    y0: float
    resolution: float  #: cell edge [m]
    lo: np.ndarray  #: (nx, ny) lower height of the solid column [m] (inf: not solid)
    hi: np.ndarray  #: (nx, ny) upper height [m]
    points: np.ndarray  #: (k, 3) base points in the base frame [m]
    clear: np.ndarray  #: (nx, ny) distance from the cell centre to the nearest solid cell [m]

    @property
    def solid_cells(self) -> int:
        return int(np.isfinite(self.lo).sum())

    @classmethod
    def build(
        cls,
        shapes: list[Shape],
        base_points: np.ndarray,
        resolution: float = 0.025,
    ) -> SolidFloor:
        """The raster over the footprints of ``shapes`` (world frame)."""
        points = np.asarray(base_points, dtype=float).reshape(-1, 3)
        solid = [s for s in shapes if _upright_solid(s)]
        if not solid or not len(points):
            empty = np.full((1, 1), np.inf)
            return cls(0.0, 0.0, resolution, empty, -empty, points, empty)
        # Padded by the points' reach, so that a base centre off the raster is clear.
        pad = float(np.hypot(points[:, 0], points[:, 1]).max()) + 2 * resolution
        corners = np.concatenate([s.footprint for s in solid])
        x0, y0 = corners.min(axis=0) - pad
        nx, ny = (np.ceil((corners.max(axis=0) + pad - (x0, y0)) / resolution)).astype(int)
        if int(nx) * int(ny) > MAX_GRID_CELLS:
            # Obstacles spread over kilometres: the filter is an accelerator, so go without.
            empty = np.full((1, 1), np.inf)
            return cls(0.0, 0.0, resolution, empty, -empty, points, empty)
        lo = np.full((nx, ny), np.inf)
        hi = np.full((nx, ny), -np.inf)
        for shape in solid:
            _rasterise(shape, x0, y0, resolution, lo, hi)
        clear = distance_to_solid(np.isfinite(lo)) * resolution
        return cls(float(x0), float(y0), resolution, lo, hi, points, clear)

    def certainly_colliding(self, poses: np.ndarray) -> np.ndarray:
        """Whether each base pose (n, 3) = (x, y, theta) puts a base point inside a solid."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        return _poses_blocked(poses, *self._kernel_args())

    def blocked_edges(
        self, a: np.ndarray, b: np.ndarray, steps: np.ndarray, stride: int
    ) -> np.ndarray:
        """Whether each edge a[i] -> b[i] (configurations, base first) has a certainly
        colliding state among its interior states ``t = j / steps[i]``, j a multiple of
        ``stride``."""
        return _edges_blocked(
            np.ascontiguousarray(a[:, :3]),
            np.ascontiguousarray(b[:, :3]),
            np.asarray(steps, dtype=np.int64),
            int(stride),
            *self._kernel_args(),
            self.reach,  # type: ignore[call-arg]
        )

    def _kernel_args(self) -> tuple[object, ...]:
        reach = self.reach
        # A centre whose cell is farther than this from every solid cell is clear: no point
        # reaches a solid cell (the centre may sit anywhere in its cell).
        skip = reach + 1.5 * self.resolution
        return (self.points, self.x0, self.y0, self.resolution, self.lo, self.hi, self.clear, skip)

    @property
    def reach(self) -> float:
        """The farthest base point from the base axis [m]."""
        return float(np.hypot(self.points[:, 0], self.points[:, 1]).max(initial=0.0))


def base_points(
    geometries: list[tuple[coal.CollisionGeometry, np.ndarray]], directions: int = 16
) -> np.ndarray:
    """Vertices (k, 3) of the base's collision meshes that are extreme in ``directions``
    horizontal directions, in the base frame; ``geometries`` are (geometry, 4x4 placement in
    the base frame) pairs. Primitive boxes contribute their corners."""
    vertices = []
    for geometry, placement in geometries:
        if isinstance(geometry, coal.BVHModelBase):
            local = np.asarray(geometry.vertices(), dtype=float)
        elif isinstance(geometry, coal.Box):
            half = np.asarray(geometry.halfSide, dtype=float)
            local = np.array(np.meshgrid(*[(-h, h) for h in half], indexing="ij")).reshape(3, -1).T
        else:
            continue
        vertices.append(local @ placement[:3, :3].T + placement[:3, 3])
    if not vertices:
        return np.zeros((0, 3))
    every = np.concatenate(vertices)
    angles = 2 * np.pi * np.arange(directions) / directions
    reach = every[:, :2] @ np.stack([np.cos(angles), np.sin(angles)])
    return np.unique(every[np.argmax(reach, axis=0)], axis=0)


def _upright_solid(shape: Shape) -> bool:
    upright = abs(abs(shape.pose[2, 2]) - 1.0) < 1e-9
    return upright and isinstance(shape.geometry, (coal.Box, coal.Cylinder))


def _rasterise(
    shape: Shape, x0: float, y0: float, res: float, lo: np.ndarray, hi: np.ndarray
) -> None:
    """Mark the cells whose whole square lies inside the upright box or cylinder ``shape``."""
    foot = shape.footprint
    i0, j0 = np.floor((foot.min(axis=0) - (x0, y0)) / res).astype(int)
    i1, j1 = np.ceil((foot.max(axis=0) - (x0, y0)) / res).astype(int)
    i0, j0 = max(i0, 0), max(j0, 0)
    i1, j1 = min(i1, lo.shape[0]), min(j1, lo.shape[1])
    if i1 <= i0 or j1 <= j0:
        return
    rot, centre = shape.pose[:3, :3], shape.pose[:3, 3]
    box = isinstance(shape.geometry, coal.Box)
    half = np.asarray(shape.geometry.halfSide)[:2] - MARGIN if box else np.zeros(2)
    radius = 0.0 if box else float(shape.geometry.radius) - MARGIN
    inside = _inside_cells(
        i0,
        i1,
        j0,
        j1,
        x0,
        y0,
        res,
        np.ascontiguousarray(rot[:2, :2]),
        centre[:2].copy(),
        box,
        half,
        radius,
    )
    if isinstance(shape.geometry, coal.Box):
        half_z = float(shape.geometry.halfSide[2])
    else:
        half_z = float(shape.geometry.halfLength)
    bottom, top = centre[2] - half_z + MARGIN, centre[2] + half_z - MARGIN
    cells_lo, cells_hi = lo[i0:i1, j0:j1], hi[i0:i1, j0:j1]
    taller = inside & (top - bottom > cells_hi - cells_lo)  # keep the tallest solid column
    cells_lo[taller] = bottom
    cells_hi[taller] = top


def inside_cells_reference(i0, i1, j0, j1, x0, y0, res, rot, centre, box, half, radius):
    """:func:`_inside_cells` in numpy (what the tests compare the compiled one with)."""
    ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
    inside = np.ones(ii.shape, dtype=bool)
    for di in (0, 1):
        for dj in (0, 1):
            corner = np.stack([x0 + (ii + di) * res, y0 + (jj + dj) * res], axis=-1)
            local = (corner - centre) @ rot
            if box:
                inside &= np.all(np.abs(local) < half, axis=-1)
            else:
                inside &= np.hypot(local[..., 0], local[..., 1]) < radius
    return inside


@njit(cache=True)
def _inside_cells(i0, i1, j0, j1, x0, y0, res, rot, centre, box, half, radius):
    """Which cells [i0, i1) x [j0, j1) lie inside an upright box (``half``: half extents) or
    cylinder (``radius``) footprint centred on ``centre``, turned by ``rot`` (2x2): a square is
    inside a convex footprint iff its four corners are."""
    inside = np.ones((i1 - i0, j1 - j0), dtype=np.bool_)
    for i in range(i0, i1):
        for j in range(j0, j1):
            for di in range(2):
                for dj in range(2):
                    px = x0 + (i + di) * res - centre[0]
                    py = y0 + (j + dj) * res - centre[1]
                    lx = px * rot[0, 0] + py * rot[1, 0]  # (p - c) @ rot
                    ly = px * rot[0, 1] + py * rot[1, 1]
                    if box:
                        ok = abs(lx) < half[0] and abs(ly) < half[1]
                    else:
                        ok = np.hypot(lx, ly) < radius
                    if not ok:
                        inside[i - i0, j - j0] = False
    return inside


@njit(cache=True)
def _margin(x, y, x0, y0, res, clear, skip):
    """How far [m] the base may move (points included) from (x, y) before a base point could
    enter a solid cell; <= 0 where the points must be tested."""
    nx, ny = clear.shape
    i = int(np.floor((x - x0) / res))
    j = int(np.floor((y - y0) / res))
    if not (0 <= i < nx and 0 <= j < ny):
        # Off the raster, which is padded by more than the points' reach around every solid
        # cell: the base may move at least as far as the raster's edge.
        gx = max(x0 - x, 0.0, x - (x0 + nx * res))
        gy = max(y0 - y, 0.0, y - (y0 + ny * res))
        return np.hypot(gx, gy)
    return clear[i, j] - skip


@njit(cache=True)
def _points_inside(x, y, theta, points, x0, y0, res, lo, hi):
    nx, ny = lo.shape
    c, s = np.cos(theta), np.sin(theta)
    for k in range(points.shape[0]):
        px, py, pz = points[k, 0], points[k, 1], points[k, 2]
        i = int(np.floor((x + c * px - s * py - x0) / res))
        j = int(np.floor((y + s * px + c * py - y0) / res))
        if 0 <= i < nx and 0 <= j < ny and lo[i, j] < pz < hi[i, j]:
            return True
    return False


@njit(cache=True)
def _poses_blocked(poses, points, x0, y0, res, lo, hi, clear, skip):
    out = np.zeros(poses.shape[0], np.bool_)
    for n in range(poses.shape[0]):
        x, y, theta = poses[n, 0], poses[n, 1], poses[n, 2]
        if _margin(x, y, x0, y0, res, clear, skip) <= 0.0:
            out[n] = _points_inside(x, y, theta, points, x0, y0, res, lo, hi)
    return out


@njit(cache=True)
def _edges_blocked(a, b, steps, stride, points, x0, y0, res, lo, hi, clear, skip, reach):
    out = np.zeros(a.shape[0], np.bool_)
    for e in range(a.shape[0]):
        m = steps[e]
        dx, dy = b[e, 0] - a[e, 0], b[e, 1] - a[e, 1]
        dt = (b[e, 2] - a[e, 2] + np.pi) % (2 * np.pi) - np.pi  # the short way round
        inv = 1.0 / m
        # Bound on how far any base point moves per state step [m].
        speed = (np.hypot(dx, dy) + reach * abs(dt)) * inv
        i = stride
        while i < m:
            t = i * inv
            x, y, theta = a[e, 0] + t * dx, a[e, 1] + t * dy, a[e, 2] + t * dt
            room = _margin(x, y, x0, y0, res, clear, skip)
            if room > 0.0:
                # Every state until the points could have moved ``room`` is clear too.
                ahead = room / speed if speed > 0.0 else np.inf
                i += stride * max(1, int(min(ahead, m) // stride))
                continue
            if _points_inside(x, y, theta, points, x0, y0, res, lo, hi):
                out[e] = True
                break
            i += stride
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) the floor kernels, once per process: planners
    call this before their clock starts."""
    lo = np.full((4, 4), np.inf)
    hi = np.full((4, 4), -np.inf)
    lo[1, 1], hi[1, 1] = 0.0, 1.0
    clear = np.full((4, 4), 0.1)
    floor = SolidFloor(0.0, 0.0, 0.1, lo, hi, np.array([[0.05, 0.0, 0.1]]), clear)
    floor.certainly_colliding(np.array([[0.15, 0.15, 0.0]]))
    distance_to_solid(np.eye(2, dtype=bool))
    a = np.zeros((1, 4))
    b = np.array([[0.3, 0.3, 0.5, 0.0]])
    floor.blocked_edges(a, b, np.array([6]), 1)
    _inside_cells(0, 1, 0, 1, 0.0, 0.0, 0.1, np.eye(2), np.zeros(2), True, np.ones(2), 0.0)
    _inside_cells(0, 1, 0, 1, 0.0, 0.0, 0.1, np.eye(2), np.zeros(2), False, np.ones(2), 1.0)
