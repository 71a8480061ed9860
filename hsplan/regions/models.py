"""The sphere models of Sec. IV-A: S_b (the base and all bodies rigid with it) and S_m (the
arm in the predefined posture), both in the base frame.

S_b comes from the robot config's ``region_spheres.base`` when given; otherwise, like S_m, it
is a cover of the collision meshes by spheres of radius at most ``region_spheres.max_radius``
(a sphere sticks out of a flat face by up to its radius, so the radius bounds how much wider
than the robot a model is). Models are tested against the scene two levels deep: coarse
spheres that contain groups of fine ones first, the fine ones only under a coarse hit.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.shapes import ShapeField
from hsplan.world.spheres import cover_geometry, group_spheres

#: Radius [m] of the coarse spheres grouping a model's fine spheres (measured fastest on the
#: six scenes: smaller groups cost more in the first stage than they save in the second).
COARSE_RADIUS = 0.3

_COVERS: weakref.WeakKeyDictionary[RobotModel, dict[float, list[tuple[np.ndarray, np.ndarray]]]] = (
    weakref.WeakKeyDictionary()
)


@dataclass(frozen=True)
class SphereModel:
    """Spheres in the base frame: centres (n, 3) [m], radii (n,) [m], grouped under coarse
    spheres (group (n,) index into coarse_centers / coarse_radii) that contain them."""

    centers: np.ndarray
    radii: np.ndarray
    group: np.ndarray
    coarse_centers: np.ndarray
    coarse_radii: np.ndarray

    @classmethod
    def of(cls, centers: np.ndarray, radii: np.ndarray) -> SphereModel:
        group, coarse_c, coarse_r = group_spheres(centers, radii, COARSE_RADIUS)
        order = np.argsort(group, kind="stable")
        return cls(centers[order], radii[order], group[order], coarse_c, coarse_r)

    @staticmethod
    def _place(local: np.ndarray, base: np.ndarray) -> np.ndarray:
        """World points for base poses: ``local`` (..., 3) with ``base`` (..., 3) broadcast."""
        c, s = np.cos(base[..., 2]), np.sin(base[..., 2])
        x, y = local[..., 0], local[..., 1]
        wx = base[..., 0] + c * x - s * y
        wy = base[..., 1] + s * x + c * y
        return np.stack([wx, wy, np.broadcast_to(local[..., 2], wx.shape)], axis=-1)

    def collides(
        self, checker: CollisionChecker, base: np.ndarray, shrink: float = 0.0
    ) -> np.ndarray:
        """Whether any sphere touches an obstacle, for each base pose (N, 3): bool (N,).

        ``shrink`` [m] is taken off every radius first: covers stick out of the bodies' faces
        by up to their radius, and a shrunk cover approximates the surface instead.
        """
        base = np.atleast_2d(base)
        out = np.zeros(len(base), dtype=bool)
        field = checker.field
        if not field.count or not len(self.radii):
            return out
        coarse = self._place(self.coarse_centers[None], base[:, None])  # (N, C, 3)
        hit = field.distances(coarse) <= self.coarse_radii[None, :, None] - shrink  # (N, C, O)
        pose, group, obstacle = np.nonzero(hit)
        if not len(pose):
            return out
        # Coarse hits of one pose, ranked; rank r is examined in round r, only for the poses
        # no earlier round found colliding (most colliding poses end in the first rounds).
        first_of_pose = np.searchsorted(pose, pose, side="left")
        rank = np.arange(len(pose)) - first_of_pose
        for r in range(int(rank.max()) + 1):
            pick = (rank == r) & ~out[pose]
            if not pick.any():
                continue
            out[self._fine_hits(field, base, pose[pick], group[pick], obstacle[pick], shrink)] = (
                True
            )
        return out

    def _fine_hits(
        self,
        field: ShapeField,
        base: np.ndarray,
        pose: np.ndarray,
        group: np.ndarray,
        obstacle: np.ndarray,
        shrink: float,
    ) -> np.ndarray:
        """Poses among ``pose`` where a fine sphere of ``group`` touches ``obstacle``."""
        starts = np.searchsorted(self.group, np.arange(len(self.coarse_radii)))
        counts = np.bincount(self.group, minlength=len(self.coarse_radii))
        n = counts[group]
        owner = np.repeat(np.arange(len(pose)), n)
        sphere = starts[group][owner] + np.arange(n.sum()) - (np.cumsum(n) - n)[owner]
        where = base[pose[owner]]
        c, s = np.cos(where[:, 2]), np.sin(where[:, 2])
        local = self.centers[sphere]
        touching = field.touching(
            where[:, 0] + c * local[:, 0] - s * local[:, 1],
            where[:, 1] + s * local[:, 0] + c * local[:, 1],
            local[:, 2],
            obstacle[owner],
            np.maximum(self.radii[sphere] - shrink, 0.0),
        )
        return pose[owner[touching]]


def _mesh_covers(robot: RobotModel, radius: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Covering spheres of every robot body in its parent-joint frame (cached per robot)."""
    per_robot = _COVERS.setdefault(robot, {})
    if radius not in per_robot:
        per_robot[radius] = [
            cover_geometry(g.geometry, np.asarray(g.placement.homogeneous), radius)
            for g in robot.geom_model.geometryObjects
        ]
    return per_robot[radius]


def sphere_models(
    checker: CollisionChecker,
    posture: np.ndarray,
    covers: list[tuple[np.ndarray, np.ndarray]] | None = None,
) -> tuple[SphereModel, SphereModel]:
    """(S_b, S_m) for a robot; S_m with the arm at ``posture`` [rad].

    ``covers`` are per-body covers in parent-joint frames precomputed with the reachability
    map (:meth:`ReachabilityMap.covers`); computed (and kept per robot) when not given.
    """
    robot = checker.robot
    config = robot.config.region_spheres
    if covers is None:
        covers = _mesh_covers(robot, config.max_radius)
    placements = robot.joint_placements(np.concatenate([np.zeros(3), posture])[None])[0]
    parts: dict[bool, list[tuple[np.ndarray, np.ndarray]]] = {True: [], False: []}
    for g, (centers, radii) in zip(robot.geom_model.geometryObjects, covers, strict=True):
        frame = placements[g.parentJoint]
        parts[g.parentJoint <= 1].append((centers @ frame[:3, :3].T + frame[:3, 3], radii))
    if config.base is not None:
        base = SphereModel.of(
            np.array([s.center for s in config.base], dtype=float),
            np.array([s.radius for s in config.base]),
        )
    else:
        base = SphereModel.of(
            np.concatenate([c for c, _ in parts[True]]), np.concatenate([r for _, r in parts[True]])
        )
    arm = SphereModel.of(
        np.concatenate([c for c, _ in parts[False]]), np.concatenate([r for _, r in parts[False]])
    )
    return base, arm
