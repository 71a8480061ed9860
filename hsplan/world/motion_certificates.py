"""Certified-free base motions: the states of an edge check that a clearance proves free.

A state's *clearance* is a lower bound of the distance from the robot to every obstacle: its
coarse spheres (which contain every body) against the obstacles' rounded boxes (which contain
every obstacle: the filter's own primitives), capped at :data:`MARGIN`, which a floor lookup
of its own (:class:`~hsplan.world.shapes.ReachGrid` grown by the margin) guarantees for every
obstacle it does not list. While the arm holds still, the robot moves rigidly: along a
straight motion from ``q`` to ``q'`` no point moves farther than ``|dxy| + r |dtheta|``, ``r``
the farthest any point lies from the base's vertical axis (the coarse spheres' horizontal
reach), and the self pairs keep the verdict of the motion's ends. So a segment whose two end
states clear the obstacles by more than half that bound is free at every state between
them: every such state lies within half the segment of one of its ends. An edge check need
not look at those states (adaptive collision checking with distance bounds: Schwarzer, Saha
and Latombe, "Adaptive dynamic collision checking for single and multiple articulated robots
in complex environments", IEEE T-RO 2005). Every state it does not prove free is checked as
before, so the verdicts do not change, only the work.

Only motions whose arm holds still are certified (a harmonious base stage's edges, in
:math:`R_b` at the predefined posture, and a decoupled plan's base stage): bounding the self
pairs' distance as the arm moves needs the fine spheres (200,000 sphere pairs on the PR2),
which cost more than the states they would save.

:meth:`Certifier.clearances` is compiled; :func:`clearances_reference` is its numpy reference.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

from hsplan.robot.model import RobotModel
from hsplan.world.bodies import BodySpheres
from hsplan.world.shapes import ReachGrid, ShapeField, box_gap2

#: Clearance [m] up to which obstacles are looked at: those farther from every point of the
#: robot count as this far.
MARGIN = 0.25
#: Clearance [m] a certificate keeps over the motion's bound, for rounding (as the certified
#: tables' margin, :data:`hsplan.world.certify.DISTANCE_MARGIN`).
SLACK = 1e-5


class Certifier:
    """Certificates of straight motions in one checker's world (:meth:`free_segments`)."""

    def __init__(
        self,
        robot: RobotModel,
        coarse: BodySpheres,
        field: ShapeField,
        anchors: Callable[[np.ndarray], np.ndarray],
        height: float,
        reach: float,
    ) -> None:
        """Certificates for ``robot`` covered by the spheres ``coarse`` among the obstacles
        of ``field``; ``anchors`` gives the floor positions (N, 2) of the reach sphere's centre
        for base poses (N, 3), which lies at ``height`` and holds the robot within ``reach``
        (:meth:`~hsplan.world.collision.CollisionChecker.reach_anchors`)."""
        self.robot = robot
        self.field = field
        self._coarse = coarse
        self._radius = np.ascontiguousarray(coarse.radius)
        self._anchors = anchors
        self._grid = ReachGrid(field, height, reach + MARGIN)

    def clearances(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per state (N,): a lower bound [m] of its distance to the obstacles (at most
        :data:`MARGIN`), and the farthest [m] any point of the robot lies from the base's
        vertical axis."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        state, obstacle = self._grid.pairs(self._anchors(qs[:, :3]))
        return _placed_clearances(self.robot, self._coarse, self.field, qs, state, obstacle)

    def free_segments(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Whether every state of each straight motion ``u[i] -> v[i]`` (N, dof) is proved
        collision-free by the clearances of its two ends (False wherever the arm moves).
        The motion is ``u + t (v - u)``: angles are not wrapped, so that ``v - u`` is how far
        each turns."""
        u, v = np.atleast_2d(u), np.atleast_2d(v)
        still = np.all(u[:, 3:] == v[:, 3:], axis=1)
        free = np.zeros(len(u), dtype=bool)
        rows = np.flatnonzero(still)
        if not len(rows):
            return free
        clear, spread = self.clearances(np.concatenate([u[rows], v[rows]]))
        n = len(rows)
        delta = np.abs(v[rows] - u[rows])
        # The arm holds still: both ends have the same spread (one posture).
        bound = (
            np.hypot(delta[:, 0], delta[:, 1]) + np.maximum(spread[:n], spread[n:]) * delta[:, 2]
        )
        free[rows] = np.minimum(clear[:n], clear[n:]) > 0.5 * bound + SLACK
        return free


def clearance_to(
    robot: RobotModel,
    coarse: BodySpheres,
    field: ShapeField,
    qs: np.ndarray,
    obstacles: np.ndarray,
) -> np.ndarray:
    """A lower bound (N,) [m] of each state's distance to the obstacles ``obstacles`` (rows
    of ``field``) alone, at most :data:`MARGIN`: 0 or less where the robot's coarse spheres
    touch one (what a roadmap recalled in a world where they were added or moved must look
    at again: :func:`hsplan.planning.changes.refresh`)."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    obstacles = np.asarray(obstacles, dtype=np.int64)
    n = len(qs)
    if not n or not len(obstacles):
        return np.full(n, MARGIN)
    state = np.repeat(np.arange(n, dtype=np.int64), len(obstacles))
    return _placed_clearances(robot, coarse, field, qs, state, np.tile(obstacles, n))[0]


def _placed_clearances(
    robot: RobotModel,
    coarse: BodySpheres,
    field: ShapeField,
    qs: np.ndarray,
    state: np.ndarray,
    obstacle: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled clearances of states ``qs`` (N, dof) against the (state, obstacle)
    candidate pairs, and each state's spread from the base axis."""
    placements = robot.joint_placements(qs)
    return _clearances(
        np.ascontiguousarray(coarse.world(placements).transpose(2, 0, 1)),  # (N, S, 3)
        np.ascontiguousarray(coarse.radius),
        np.ascontiguousarray(placements[:, 1, :2, 3]),
        state.astype(np.int64),
        obstacle.astype(np.int64),
        field.origin,
        field.rot_t,
        field.half,
        field.rho,
        float(MARGIN),
    )


def clearances_reference(certifier: Certifier, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Certifier.clearances` in numpy, every obstacle against every coarse sphere
    (what the tests compare the compiled kernel with)."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    placements = certifier.robot.joint_placements_reference(qs)
    centres = certifier._coarse.world_reference(placements)  # (S, 3, N)
    field = certifier.field
    n = len(qs)
    clear = np.full(n, MARGIN)
    if field.count:
        points = np.transpose(centres, (2, 0, 1)).reshape(-1, 3)  # (N * S, 3)
        dist = field.distances(points).reshape(n, -1, field.count)  # (N, S, O)
        dist = dist - certifier._radius[None, :, None]
        clear = np.minimum(clear, dist.min(axis=(1, 2)))
    axis = placements[:, 1, :2, 3].T  # (2, N)
    horizontal = np.linalg.norm(centres[:, :2, :] - axis[None], axis=1)  # (S, N)
    spread = (horizontal + certifier._radius[:, None]).max(axis=0)
    return clear, spread


@njit(cache=True)
def _clearances(
    centres, radius, axis, cand_state, cand_obstacle, origin, rot_t, half, rho, margin
):  # pragma: no cover
    n, spheres = centres.shape[0], centres.shape[1]
    clear = np.full(n, margin)
    for c in range(cand_state.shape[0]):
        k, o = cand_state[c], cand_obstacle[c]
        best = clear[k]
        for s in range(spheres):
            dx = centres[k, s, 0] - origin[o, 0]
            dy = centres[k, s, 1] - origin[o, 1]
            dz = centres[k, s, 2] - origin[o, 2]
            reach = best + rho[o] + radius[s]  # nearer than this improves on best
            if reach > 0.0:
                g2 = box_gap2(rot_t, half, o, dx, dy, dz)
                if g2 < reach * reach:
                    best = np.sqrt(g2) - rho[o] - radius[s]
        clear[k] = best
    spread = np.zeros(n)
    for k in range(n):
        far = 0.0
        for s in range(spheres):
            dx = centres[k, s, 0] - axis[k, 0]
            dy = centres[k, s, 1] - axis[k, 1]
            r = np.sqrt(dx * dx + dy * dy) + radius[s]
            if r > far:
                far = r
        spread[k] = far
    return clear, spread
