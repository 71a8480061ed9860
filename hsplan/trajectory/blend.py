"""The geometry a trajectory follows: the path's straight edges joined by parabolic blends.

A piecewise-linear path can only be followed exactly by stopping at every corner. As
time-optimal trajectory generation does (Kunz and Stilman 2012, circular blends; here the
parabola of a quadratic Bezier curve, which is simpler to evaluate and as smooth at the joins),
each corner ``C`` between the unit directions ``u0`` (in) and ``u1`` (out) is replaced by

    B(tau) = (1 - tau)^2 Pa + 2 tau (1 - tau) C + tau^2 Pb,   Pa = C - l u0,  Pb = C + l u1,

with the path parameter ``s`` running over ``2 l`` across it (``tau = (s - s_a) / 2 l``), so
that dq/ds is ``u0`` where the blend starts and ``u1`` where it ends: the geometry is C1 and
its second derivative ``(u1 - u0) / 2 l`` is constant inside a blend. The blend's largest
deviation from the corner, at ``tau = 1/2``, is ``l |u1 - u0| / 4``: ``l`` is chosen so that
it is at most ``deviation`` and so that neighbouring blends never overlap (``l`` at most half
of either edge). A corner with ``l = 0`` is a stop: the trajectory comes to rest there.

Coordinates are the path's with the wrapping entries unwrapped (continuous across +-pi), and
lengths are Euclidean in them ([m] and [rad] alike), which is what the time parameterization
differentiates. Blends leave the checked edges, so :func:`blend_states` gives the states to
collision-check on each blend.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hsplan.lazy import toppra_imports
from hsplan.robot.metric import distance

with toppra_imports():  # plotting and interpolators hsplan never calls, deferred
    from toppra.interpolator import AbstractGeometricPath


@dataclass(frozen=True)
class Corners:
    """The corners of a path (k waypoints: k - 2 corners) and how they are blended."""

    points: np.ndarray  #: (k, dof) unwrapped waypoints
    lengths: np.ndarray  #: (k - 1,) Euclidean edge lengths
    directions: np.ndarray  #: (k - 1, dof) unit edge directions
    half: np.ndarray  #: (k - 2,) blend half-lengths l; 0: stop at that corner


def corners(points: np.ndarray, deviation: float) -> Corners:
    """The largest blends of deviation at most ``deviation`` that do not overlap."""
    delta = np.diff(points, axis=0)
    lengths = np.linalg.norm(delta, axis=1)
    directions = delta / lengths[:, None]
    turn = np.linalg.norm(directions[1:] - directions[:-1], axis=1)
    room = 0.5 * np.minimum(lengths[:-1], lengths[1:])
    with np.errstate(divide="ignore"):
        bound = np.where(turn > 1e-12, 4.0 * deviation / turn, np.inf)
    return Corners(points, lengths, directions, np.minimum(room, bound))


def blend_states(c: Corners, weights: np.ndarray, resolution: float) -> list[np.ndarray]:
    """For each corner, states (m, dof) along its blend no farther apart than
    ``resolution`` under the Eq. 3 metric (no states for a stop)."""
    out = []
    for j, half in enumerate(c.half.tolist()):
        if half <= 0:
            out.append(np.zeros((0, c.points.shape[1])))
            continue
        centre = c.points[j + 1]
        a = centre - half * c.directions[j]
        b = centre + half * c.directions[j + 1]
        wraps = np.zeros(len(weights), dtype=bool)
        # The curve lies in the triangle (a, centre, b) and is no longer than its two legs.
        legs = float(distance(a, centre, weights, wraps) + distance(centre, b, weights, wraps))
        steps = max(2, int(np.ceil(legs / resolution)))
        tau = np.linspace(0.0, 1.0, steps + 1)[:, None]
        out.append((1 - tau) ** 2 * a + 2 * tau * (1 - tau) * centre + tau**2 * b)
    return out


class BlendedPath(AbstractGeometricPath):
    """A stretch of the path between two stops, as toppra's geometric path: ``s`` in
    [0, length], position and its first and second derivatives in ``s``."""

    def __init__(self, c: Corners, first: int, last: int) -> None:
        """Waypoints ``first`` .. ``last`` of ``c`` (both stops, or the path's ends); the
        corners strictly between them are blended."""
        starts: list[float] = []
        kinds: list[int] = []
        data: list[tuple[Any, ...]] = []
        s = 0.0
        half_at = np.concatenate([[0.0], c.half, [0.0]])  # per waypoint; 0 at the ends
        for i in range(first, last):
            begin = half_at[i] if i > first else 0.0
            end = half_at[i + 1] if i + 1 < last else 0.0
            span = c.lengths[i] - begin - end
            if span > 0:
                starts.append(s)
                kinds.append(0)
                data.append((c.points[i] + begin * c.directions[i], c.directions[i], span))
                s += span
            if i + 1 < last and end > 0:
                centre = c.points[i + 1]
                a = centre - end * c.directions[i]
                starts.append(s)
                kinds.append(1)
                data.append((a, centre, end, c.directions[i], c.directions[i + 1]))
                s += 2 * end
        self._starts = np.asarray(starts)
        self._kinds = kinds
        self._data = data
        self._length = s
        self._dof = c.points.shape[1]
        self.breaks = np.append(self._starts, s)  #: where the pieces join (s values)

    @property
    def dof(self) -> int:
        return self._dof

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self._length])

    @property
    def length(self) -> float:
        return self._length

    def __call__(self, path_positions: float | np.ndarray, order: int = 0) -> np.ndarray:
        scalar = np.ndim(path_positions) == 0
        s = np.clip(np.atleast_1d(np.asarray(path_positions, dtype=float)), 0.0, self._length)
        piece = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._kinds) - 1)
        out = np.empty((len(s), self._dof))
        for k in np.unique(piece).tolist():
            mask = piece == k
            local = s[mask] - self._starts[k]
            out[mask] = self._evaluate(k, local, order)
        return out[0] if scalar else out

    def _evaluate(self, k: int, local: np.ndarray, order: int) -> np.ndarray:
        if self._kinds[k] == 0:
            origin, direction, _ = self._data[k]
            if order == 0:
                return origin + local[:, None] * direction
            if order == 1:
                return np.broadcast_to(direction, (len(local), self._dof))
            return np.zeros((len(local), self._dof))
        a, centre, half, u0, u1 = self._data[k]
        tau = (local / (2 * half))[:, None]
        if order == 0:
            b = centre + half * u1
            return (1 - tau) ** 2 * a + 2 * tau * (1 - tau) * centre + tau**2 * b
        if order == 1:
            return (1 - tau) * u0 + tau * u1
        return np.broadcast_to((u1 - u0) / (2 * half), (len(local), self._dof))
