"""Scene obstacles as coal geometry, and point-to-shape distances in numpy.

The numpy side is the sphere pre-filter of the collision checker: for each obstacle it gives
a lower bound of the distance from a point to the obstacle (exact for boxes, spheres and
cylinders; a mesh is bounded by its local axis-aligned box).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np

from hsplan.config.scene import (
    BoxObstacle,
    CylinderObstacle,
    MeshObstacle,
    Obstacle,
    SphereObstacle,
)
from hsplan.errors import ConfigError
from hsplan.io import not_a_file


@dataclass(frozen=True)
class Shape:
    """An obstacle ready for checking: coal geometry, world pose, and its filter primitive."""

    name: str
    geometry: coal.CollisionGeometry
    pose: np.ndarray  #: 4x4 world pose of the shape frame
    kind: str  #: filter primitive: "box", "sphere" or "cylinder"
    half: np.ndarray  #: box half extents / (radius, radius, half length) / (radius, 0, 0)
    center: np.ndarray  #: filter primitive centre in the shape frame (mesh AABB centre)

    @property
    def footprint(self) -> np.ndarray:
        """Corners (4, 2) of the shape's bounding box projected on the floor [m]."""
        hx, hy = (self.half[0], self.half[1]) if self.kind != "sphere" else (self.half[0],) * 2
        local = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]]) + self.center
        return (local @ self.pose[:3, :3].T + self.pose[:3, 3])[:, :2]


def build_shape(
    obstacle: Obstacle, scene_dir: Path | None = None, source: Path | None = None
) -> Shape:
    """Turn a validated scene obstacle into a :class:`Shape`."""
    pose = np.eye(4)
    pose[:3, :3] = obstacle.rotation()
    pose[:3, 3] = obstacle.position
    zero = np.zeros(3)
    if isinstance(obstacle, BoxObstacle):
        half = 0.5 * np.asarray(obstacle.size)
        return Shape(obstacle.name, coal.Box(*obstacle.size), pose, "box", half, zero)
    if isinstance(obstacle, SphereObstacle):
        r = obstacle.radius
        return Shape(obstacle.name, coal.Sphere(r), pose, "sphere", np.array([r, 0.0, 0.0]), zero)
    if isinstance(obstacle, CylinderObstacle):
        half = np.array([obstacle.radius, obstacle.radius, 0.5 * obstacle.length])
        geometry = coal.Cylinder(obstacle.radius, obstacle.length)
        return Shape(obstacle.name, geometry, pose, "cylinder", half, zero)
    assert isinstance(obstacle, MeshObstacle)
    path = obstacle.resolve(scene_dir)
    where = f"obstacle '{obstacle.name}': field 'file': mesh file {path}"
    if not path.is_file():
        raise ConfigError(f"{where} {not_a_file(path)}", source=source)
    try:
        loader = coal.MeshLoader()
        geometry = loader.load(str(path), np.asarray(obstacle.scale, dtype=float))
    except Exception as exc:  # coal raises several C++ exception types
        raise ConfigError(
            f"{where} cannot be loaded: {_loader_message(exc)}", source=source
        ) from None
    if not getattr(geometry, "num_tris", 0):
        raise ConfigError(f"{where} has no triangles", source=source)
    geometry.computeLocalAABB()
    lo, hi = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
    return Shape(obstacle.name, geometry, pose, "box", 0.5 * (hi - lo), 0.5 * (hi + lo))


def _loader_message(exc: Exception) -> str:
    """coal's loader error in one line: its 'message:' part without the C++ location."""
    text = str(exc)
    if "message:" in text:
        text = text.split("message:", 1)[1]
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("Hint")]
    return "; ".join(lines) or type(exc).__name__


class ShapeField:
    """Vectorised point-to-obstacle distance lower bounds for a fixed set of shapes.

    Every obstacle is bounded by a rounded box (a box of half extents ``h`` grown by a radius
    ``rho``): exact for boxes (rho = 0) and spheres (h = 0), the bounding box for cylinders
    and the local bounding box for meshes. One formula keeps the numpy work per call small.
    """

    def __init__(self, shapes: list[Shape]) -> None:
        self.shapes = shapes
        self.count = len(shapes)
        # World -> primitive frame: p_local = R^T (p - origin).
        self.rot_t = np.array([s.pose[:3, :3].T for s in shapes]).reshape(-1, 3, 3)
        self.origin = np.array([s.pose[:3, :3] @ s.center + s.pose[:3, 3] for s in shapes]).reshape(
            -1, 3
        )
        half, rho = [], []
        for shape in shapes:
            if shape.kind == "sphere":
                half.append(np.zeros(3))
                rho.append(float(shape.half[0]))
            else:
                half.append(np.asarray(shape.half, dtype=float))
                rho.append(0.0)
        self.half = np.array(half).reshape(-1, 3)
        self.rho = np.array(rho)
        self.axis_aligned = bool(np.allclose(self.rot_t, np.eye(3), atol=0.0, rtol=0.0))

    def _local(self, delta: np.ndarray, rot_t: np.ndarray) -> np.ndarray:
        if self.axis_aligned:
            return delta
        # R^T delta written out: numpy's batched tiny matmuls are slower than three axpys.
        return (
            delta[..., 0, None] * rot_t[..., 0]
            + delta[..., 1, None] * rot_t[..., 1]
            + delta[..., 2, None] * rot_t[..., 2]
        )

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distance lower bounds from points (..., 3) to every shape: shape (..., count) [m].

        Negative or zero for a point inside a shape.
        """
        local = self._local(np.asarray(points)[..., None, :] - self.origin, self.rot_t)
        excess = np.maximum(np.abs(local) - self.half, 0.0)
        return np.sqrt((excess * excess).sum(axis=-1)) - self.rho

    def distances_to(self, points: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Distance lower bounds from points (M, 3) to the shapes ``index`` (M,): shape (M,)."""
        local = self._local(points - self.origin[index], self.rot_t[index])
        excess = np.maximum(np.abs(local) - self.half[index], 0.0)
        return np.sqrt((excess * excess).sum(axis=-1)) - self.rho[index]

    def _squared_excess(
        self, x: np.ndarray, y: np.ndarray, z: np.ndarray, index: np.ndarray
    ) -> np.ndarray:
        """Squared distance to the boxes ``index`` of offsets (x, y, z) = point - origin [m],
        coordinate by coordinate (broadcasting; the index arrays' shape is the last axes')."""
        if not self.axis_aligned:
            rt = self.rot_t[index]  # local_i = sum_j rt[i, j] delta_j
            x, y, z = (
                rt[..., 0, 0] * x + rt[..., 0, 1] * y + rt[..., 0, 2] * z,
                rt[..., 1, 0] * x + rt[..., 1, 1] * y + rt[..., 1, 2] * z,
                rt[..., 2, 0] * x + rt[..., 2, 1] * y + rt[..., 2, 2] * z,
            )
        half = self.half[index]
        sq = np.zeros(np.broadcast_shapes(x.shape, y.shape, z.shape))
        for coordinate, h in ((x, half[..., 0]), (y, half[..., 1]), (z, half[..., 2])):
            excess = np.maximum(np.abs(coordinate) - h, 0.0)
            sq += excess * excess
        return sq

    def distances_columns(self, points: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Distance lower bounds of points (S, 3, C) to the shape ``index[c]`` of column c.

        The (S, 3, C) layout is the one :meth:`hsplan.world.bodies.BodySpheres.world`
        produces; the result has shape (S, C) [m].
        """
        delta = points - self.origin[index].T  # (S, 3, C)
        sq = self._squared_excess(delta[:, 0], delta[:, 1], delta[:, 2], index)
        return np.sqrt(sq) - self.rho[index]


class ReachGrid:
    """Which obstacles a robot standing somewhere on the floor may reach: a table lookup.

    The robot fits in its reach sphere (radius ``reach`` [m]) whose centre, the anchor, moves
    in the horizontal plane at ``height`` [m]. Square floor cells of side ``cell`` [m] list
    the obstacles whose distance lower bound from the cell's centre (at that height) is at
    most ``reach`` plus the cell's half diagonal. The lower bound being 1-Lipschitz (it is the
    exact distance to a convex primitive), no anchor in a cell is within reach of an obstacle
    the cell does not list; outside the grid no obstacle is within reach. Replaces a distance
    computation to every obstacle by one index computation.
    """

    def __init__(
        self,
        field: ShapeField,
        height: float,
        reach: float,
        cell: float = 0.05,
        max_cells: int = 512,
    ) -> None:
        self.count = field.count
        if not field.count:
            self.lower, self.cell, self.shape = np.zeros(2), 1.0, (0, 0)
            self._x0 = self._y0 = 0.0
            self.mask = np.zeros((1, 0), dtype=bool)
            self._pattern_of: list[int] = [0]
            self._patterns: list[tuple[int, ...]] = [()]
            return
        # Bounding sphere of each primitive around its origin: the grid's extent.
        bound = np.linalg.norm(field.half, axis=1) + field.rho
        margin = reach + 2.0 * cell
        lower = (field.origin[:, :2] - bound[:, None]).min(axis=0) - margin
        upper = (field.origin[:, :2] + bound[:, None]).max(axis=0) + margin
        cell = max(cell, float((upper - lower).max()) / max_cells)
        nx, ny = np.ceil((upper - lower) / cell).astype(int).tolist()
        slack = reach + cell * np.sqrt(0.5)  # reach plus the half diagonal of a cell
        near = np.zeros((nx, ny, field.count), dtype=bool)
        for o in range(field.count):
            # Only the cells within the obstacle's bounding circle plus the margin can be
            # within reach of it.
            lo = np.floor((field.origin[o, :2] - bound[o] - margin - lower) / cell).astype(int)
            hi = np.ceil((field.origin[o, :2] + bound[o] + margin - lower) / cell).astype(int)
            (x0, y0), (x1, y1) = np.maximum(lo, 0), np.minimum(hi, (nx, ny))
            gx = lower[0] + cell * (np.arange(x0, x1) + 0.5)
            gy = lower[1] + cell * (np.arange(y0, y1) + 0.5)
            points = np.stack(np.meshgrid(gx, gy, [height], indexing="ij"), axis=-1).reshape(-1, 3)
            d = field.distances_to(points, np.full(len(points), o))
            near[x0:x1, y0:y1, o] = (d <= slack).reshape(x1 - x0, y1 - y0)
        # The last row stands for "outside the grid": nothing within reach.
        self.mask = np.vstack(
            [near.reshape(nx * ny, field.count), np.zeros((1, field.count), bool)]
        )
        self.lower, self.cell, self.shape = lower, cell, (nx, ny)
        self._x0, self._y0 = float(lower[0]), float(lower[1])
        # Few distinct obstacle sets occur: python tuples of them for the one-state lookup
        # (rows packed to bytes, so that finding the distinct ones is a 1-D sort).
        packed = np.packbits(self.mask, axis=1)
        rows = np.ascontiguousarray(packed).view(np.dtype((np.void, packed.shape[1]))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        self._patterns = [tuple(np.flatnonzero(self.mask[i]).tolist()) for i in first]
        self._pattern_of = inverse.ravel().tolist()

    def candidates(self, x: float, y: float) -> tuple[int, ...]:
        """Obstacles possibly within reach of an anchor at (x, y) [m] (python floats)."""
        nx, ny = self.shape
        ix = math.floor((x - self._x0) / self.cell)
        iy = math.floor((y - self._y0) / self.cell)
        if 0 <= ix < nx and 0 <= iy < ny:
            return self._patterns[self._pattern_of[ix * ny + iy]]
        return self._patterns[self._pattern_of[-1]]

    def lookup(self, xy: np.ndarray) -> np.ndarray:
        """(N, count) mask of the obstacles possibly within reach of anchors xy (N, 2) [m]."""
        nx, ny = self.shape
        index = np.floor((xy - self.lower) / self.cell).astype(np.int64)
        ix, iy = index[:, 0], index[:, 1]
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        return np.take(self.mask, np.where(inside, ix * ny + iy, nx * ny), axis=0)
