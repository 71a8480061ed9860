"""How the base moves between two configurations: the robot's drive.

A **holonomic** base (the PR2's; the default) moves along the straight line between two
configurations, as every planner assumed before drives existed: the motion is
:func:`hsplan.robot.metric.interpolate` and its cost is Eq. 3.

A **differential** base (the TIAGo, a Fetch, a Stretch) cannot move sideways. Its motion from
``a`` to ``b`` is three pieces: turn in place towards ``b``'s position, drive straight to it,
turn in place to ``b``'s heading. It drives forwards or backwards, whichever turns less in
all; with less than :data:`IN_PLACE` metres between the positions it only turns. The arm
moves along the same progress, its share of each piece proportional to that piece's base
cost, which is the sharing that makes the motion shortest under Eq. 3: with ``L_i`` the
weighted base length of piece i and ``A`` the weighted arm distance, the pieces cost
``sum_i sqrt(L_i^2 + (A L_i / L)^2) = sqrt(L^2 + A^2)``, ``L = sum_i L_i``. That is at
least Eq. 3's straight distance (``L >= |(w_x dx, w_y dy)| + w_theta |wrap(dtheta)| >=``
its base part), so Eq. 3 stays an admissible heuristic and a valid nearest-neighbour metric.

A motion is given by its six corners (start, the first turn's middle, after the first turn,
after the drive, the second turn's middle, end; some pieces may have zero length) and the cumulative share of its cost at each corner
(:class:`Pieces`). The engine checks states along it, the planners cost edges by it, and a
returned path is expanded to its corners (:meth:`Drive.expand`), so that straight
interpolation between consecutive waypoints is itself drivable; :func:`drivable` checks that
independently.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from hsplan.robot.metric import difference, distance, wrap_angle

DriveKind = Literal["holonomic", "differential"]
#: A differential motion between positions closer than this [m] is one turn in place.
IN_PLACE = 1e-9
#: Tolerances of :func:`drivable`: heading change of a straight drive, and the angle between
#: its direction of travel and the heading (forwards or backwards) [rad]; a segment moving
#: the base less than ``DRIVABLE_XY`` [m] counts as a turn in place.
DRIVABLE_ANGLE = 1e-3
DRIVABLE_XY = 1e-6


@dataclass(frozen=True)
class Pieces:
    """Motions ``a[i] -> b[i]`` as corners and the cost share at each corner."""

    corners: np.ndarray  #: (n, k, dof): start, intermediate corners, end (wrapped)
    shares: np.ndarray  #: (n, k): cumulative share of the cost at each corner, 0 .. 1
    cost: np.ndarray  #: (n,): the motions' costs (Eq. 3 summed over the pieces)

    def at(self, owner: np.ndarray, t: np.ndarray, wraps: np.ndarray) -> np.ndarray:
        """The states of motions ``owner`` (m,) at cost shares ``t`` (m,) in [0, 1]."""
        shares = self.shares[owner]
        k = shares.shape[1]
        piece = np.clip((shares[:, 1:] <= t[:, None]).sum(axis=1), 0, k - 2)
        rows = np.arange(len(owner))
        lo, hi = shares[rows, piece], shares[rows, piece + 1]
        u = np.clip((t - lo) / np.maximum(hi - lo, 1e-300), 0.0, 1.0)
        p = self.corners[owner, piece]
        q = self.corners[owner, piece + 1]
        out = p + u[:, None] * difference(p, q, wraps)
        return np.where(wraps, wrap_angle(out), out)


class Drive:
    """A holonomic base: straight motions, Eq. 3 costs (the base class of every drive)."""

    kind: DriveKind = "holonomic"

    def __init__(self, weights: np.ndarray, wraps: np.ndarray) -> None:
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)

    @property
    def straight(self) -> bool:
        """Whether motions are the straight lines of the configuration space."""
        return True

    def cost(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The cost of each motion ``a[i] -> b[i]`` (n,), or of one pair (a float array)."""
        return distance(a, b, self.weights, self.wraps)

    def pieces(self, a: np.ndarray, b: np.ndarray) -> Pieces:
        a, b = np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float)
        corners = np.stack([a, b], axis=1)
        shares = np.tile([0.0, 1.0], (len(a), 1))
        return Pieces(corners, shares, self.cost(a, b))

    def expand(self, path: np.ndarray) -> np.ndarray:
        """The path with every motion's corners as waypoints (a holonomic path as it is)."""
        return np.asarray(path, dtype=float)


class Differential(Drive):
    """A differential base: turn in place, drive straight (forwards or backwards), turn."""

    kind: DriveKind = "differential"

    @property
    def straight(self) -> bool:
        return False

    def cost(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        single = np.ndim(a) == 1 and np.ndim(b) == 1
        cost = self.pieces(a, b).cost
        return cost[0] if single else cost

    def pieces(self, a: np.ndarray, b: np.ndarray) -> Pieces:
        """The motions ``a[i] -> b[i]``. A roadmap edge is checked one way and may be driven
        the other, so a motion is the reverse of the opposite one, exactly, ties included
        (forwards and backwards turning alike, a turn of exactly pi): it is made from the
        lexicographically smaller end and reversed where that end is ``b``."""
        a, b = np.broadcast_arrays(np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float))
        delta = b - a
        first = np.argmax(delta != 0, axis=1)
        swap = delta[np.arange(len(a)), first] < 0
        if not swap.any():
            return self._pieces(a, b)
        made = self._pieces(np.where(swap[:, None], b, a), np.where(swap[:, None], a, b))
        corners = np.where(swap[:, None, None], made.corners[:, ::-1], made.corners)
        shares = np.where(swap[:, None], 1.0 - made.shares[:, ::-1], made.shares)
        return Pieces(corners, shares, made.cost)

    def _pieces(self, a: np.ndarray, b: np.ndarray) -> Pieces:
        w = self.weights
        dxy = b[:, :2] - a[:, :2]
        drive = np.sqrt((w[0] * dxy[:, 0]) ** 2 + (w[1] * dxy[:, 1]) ** 2)
        moving = np.hypot(dxy[:, 0], dxy[:, 1]) >= IN_PLACE
        forward = np.arctan2(dxy[:, 1], dxy[:, 0])
        heading = np.where(moving, forward, a[:, 2])
        turns = np.abs(wrap_angle(heading - a[:, 2])) + np.abs(wrap_angle(b[:, 2] - heading))
        back = wrap_angle(forward + np.pi)
        back_turns = np.abs(wrap_angle(back - a[:, 2])) + np.abs(wrap_angle(b[:, 2] - back))
        heading = np.where(moving & (back_turns < turns), back, heading)
        heading = wrap_angle(heading)
        r1 = wrap_angle(heading - a[:, 2])
        r2 = wrap_angle(b[:, 2] - heading)
        # Five pieces: each turn in two halves (a turn of exactly pi would otherwise read as
        # -pi both ways round, and be checked on one half-circle and driven on the other),
        # and the drive.
        half1, half2 = w[2] * np.abs(r1) / 2, w[2] * np.abs(r2) / 2
        lengths = np.stack([half1, half1, drive, half2, half2], axis=1)  # (n, 5)
        base = lengths.sum(axis=1)
        arm_delta = difference(a[:, 3:], b[:, 3:], self.wraps[3:])
        arm = np.sqrt(((w[3:] * arm_delta) ** 2).sum(axis=1))
        cost = np.sqrt(base**2 + arm**2)
        # The arm's share of each piece: proportional to its base length; all of it in the
        # last piece when the base does not move.
        still = base <= 0.0
        arm_share = np.where(
            still[:, None], [0.0, 0.0, 0.0, 0.0, 1.0], lengths / np.where(still, 1.0, base)[:, None]
        )
        arm_at = np.cumsum(arm_share, axis=1)  # after each piece
        corners = np.empty((len(a), 6, a.shape[1]))
        corners[:, 0] = a
        corners[:, 5] = b
        places = (
            (a[:, :2], a[:, 2] + r1 / 2),
            (a[:, :2], heading),
            (b[:, :2], heading),
            (b[:, :2], heading + r2 / 2),
        )
        for j, (xy, theta) in enumerate(places, start=1):
            corners[:, j, :2] = xy
            corners[:, j, 2] = wrap_angle(theta)
            arm_j = a[:, 3:] + arm_at[:, j - 1, None] * arm_delta
            corners[:, j, 3:] = np.where(self.wraps[3:], wrap_angle(arm_j), arm_j)
        piece_costs = np.sqrt(lengths**2 + (arm_share * arm[:, None]) ** 2)
        shares = np.zeros((len(a), 6))
        shares[:, 1:] = np.cumsum(piece_costs, axis=1) / np.where(cost > 0, cost, 1.0)[:, None]
        shares[:, 5] = 1.0
        return Pieces(corners, shares, cost)

    def expand(self, path: np.ndarray) -> np.ndarray:
        path = np.asarray(path, dtype=float)
        if len(path) < 2:
            return path
        corners = self.pieces(path[:-1], path[1:]).corners  # (n, 6, dof)
        # A turn's middle is kept only where the turn is (about) pi: elsewhere the straight
        # segment across it is the same turn.
        turn1 = np.abs(wrap_angle(corners[:, 2, 2] - corners[:, 0, 2]))
        turn2 = np.abs(wrap_angle(corners[:, 5, 2] - corners[:, 3, 2]))
        ambiguous = np.pi - 1e-9
        keep = np.ones(corners.shape[:2], dtype=bool)[:, :5]
        keep[:, 1] = turn1 >= ambiguous
        keep[:, 4] = turn2 >= ambiguous
        flat = np.concatenate([corners[:, :5][keep], path[-1:]])
        # Zero-length pieces leave a corner equal to the one before it: dropped.
        steps = distance(flat[:-1], flat[1:], self.weights, self.wraps)
        return flat[np.concatenate([[True], steps > 1e-12])]


def make_drive(kind: DriveKind, weights: np.ndarray, wraps: np.ndarray) -> Drive:
    """The drive ``kind`` over the robot's metric."""
    return Differential(weights, wraps) if kind == "differential" else Drive(weights, wraps)


def drivable(
    path: np.ndarray,
    kind: DriveKind,
    *,
    angle: float = DRIVABLE_ANGLE,
    planar: float = DRIVABLE_XY,
) -> int | None:
    """The first segment of ``path`` (waypoints, straight interpolation between them) that a
    base of drive ``kind`` cannot follow, or None. Any segment is drivable by a holonomic
    base; a differential base's segment must turn in place (its position moves less than
    ``planar``) or drive straight along its heading, forwards or backwards (the heading
    changes by at most ``angle`` and the direction of travel is within ``angle`` of it)."""
    path = np.asarray(path, dtype=float)
    if kind == "holonomic" or len(path) < 2:
        return None
    dxy = path[1:, :2] - path[:-1, :2]
    run = np.hypot(dxy[:, 0], dxy[:, 1])
    turn = np.abs(wrap_angle(path[1:, 2] - path[:-1, 2]))
    travel = np.arctan2(dxy[:, 1], dxy[:, 0])
    off = np.abs(wrap_angle(travel - path[:-1, 2]))
    off = np.minimum(off, np.pi - off)  # backwards drives too
    ok = (run < planar) | ((turn <= angle) & (off <= angle))
    bad = np.flatnonzero(~ok)
    return int(bad[0]) if len(bad) else None
