"""Scene obstacles as coal geometry, and point-to-shape distances in numpy.

The numpy side is the sphere pre-filter of the collision checker: for each obstacle it gives
a lower bound of the distance from a point to the obstacle (exact for boxes, spheres and
cylinders; a mesh is bounded by its local axis-aligned box).
"""

from __future__ import annotations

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
    path = Path(obstacle.file)
    if not path.is_absolute() and scene_dir is not None:
        path = scene_dir / path
    if not path.is_file():
        raise ConfigError(
            f"obstacle '{obstacle.name}': field 'file': mesh file {path} not found", source=source
        )
    try:
        loader = coal.MeshLoader()
        geometry = loader.load(str(path), np.asarray(obstacle.scale, dtype=float))
    except Exception as exc:  # coal raises several C++ exception types
        raise ConfigError(
            f"obstacle '{obstacle.name}': cannot load mesh {path}: {exc}", source=source
        ) from None
    geometry.computeLocalAABB()
    lo, hi = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
    return Shape(obstacle.name, geometry, pose, "box", 0.5 * (hi - lo), 0.5 * (hi + lo))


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

    def distances_columns(self, points: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Distance lower bounds of points (3, S, C) to the shape ``index[c]`` of column c.

        The (3, S, C) layout is the one :meth:`hsplan.world.bodies.BodySpheres.world`
        produces; the result has shape (S, C).
        """
        delta = points - self.origin[index].T[:, None, :]
        if self.axis_aligned:
            local = delta
        else:
            rt = self.rot_t[index].transpose(1, 2, 0)  # (3, 3, C)
            local = (
                rt[:, None, 0] * delta[0] + rt[:, None, 1] * delta[1] + rt[:, None, 2] * delta[2]
            )
        excess = np.maximum(np.abs(local) - self.half[index].T[:, None, :], 0.0)
        sq = excess[0] * excess[0] + excess[1] * excess[1] + excess[2] * excess[2]
        return np.sqrt(sq) - self.rho[index]
