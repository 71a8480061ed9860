"""Time-optimal timing of a path under velocity and acceleration limits, with TOPP-RA.

The path's edges joined by bounded-deviation blends (:mod:`hsplan.trajectory.blend`) are the
geometry; TOPP-RA (Pham and Pham 2018, the ``toppra`` package) finds the fastest motion along
it under per-entry velocity and acceleration limits (:mod:`hsplan.robot.limits`), from
rest to rest. Why these choices:

- *toppra, not ruckig*: a planned path is a sequence of waypoints to be followed exactly;
  ruckig times one state-to-state motion (waypoints need its paid version) and does not stay
  on a given geometry. toppra takes any geometric path with its derivatives, so the motion is
  the checked geometry itself; its output (``ParametrizeConstAccel``) evaluates that geometry
  at s(t), so every sample lies on it.
- *Blends, checked, else stops*: the blends leave the checked edges, so their states are
  collision-checked at the verification resolution; a blend that collides is halved (up to
  four times) and then replaced by a stop at the waypoint (zero velocity there, the edges
  exactly), which is always safe because the edges passed the final re-check.
- *Checked again as sampled*: toppra enforces the limits at its grid points; the samples
  are evaluated on a grid four times denser than ``rate`` and, where they exceed a limit by
  rounding between grid points, the whole motion is slowed uniformly (velocities / k,
  accelerations / k^2) until none does. Every reported sample is then collision-checked.
- *Differential bases stop to turn*: a blend between a turn in place and a drive (or two
  drives) would move the base sideways, so there the corner is a stop; blends where only the
  arm changes direction stay. A sample moving such a base sideways is an error.

Stretches between stops are timed separately (each from rest to rest) and joined.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hsplan.errors import HsplanError
from hsplan.lazy import toppra_imports
from hsplan.limits import MAX_TRAJECTORY_SAMPLES
from hsplan.robot.drive import DriveKind
from hsplan.robot.metric import difference, wrap_angle
from hsplan.trajectory.blend import BlendedPath, Corners, blend_states, corners

with toppra_imports():  # plotting and interpolators hsplan never calls, deferred
    import toppra.algorithm
    import toppra.constraint

#: Largest blend deviation from a corner (Euclidean, [m] and [rad] alike).
DEFAULT_DEVIATION = 0.1
#: Times a colliding blend is halved before the corner becomes a stop.
TIGHTENINGS = 4
#: Path-parameter spacing of TOPP-RA's grid, and the most grid points of one stretch.
GRID_STEP = 0.01
MAX_GRID = 4_000
#: How much denser than ``rate`` the limits are checked on the samples.
CHECK_FACTOR = 4
#: Largest sideways speed of a differential base's sample [m/s]: rounding only (a drive
#: within 1e-3 rad of its heading at 0.5 m/s moves sideways at most 5e-4 m/s).
LATERAL_TOLERANCE = 1e-3


class TrajectoryError(HsplanError):
    """A path could not be timed (TOPP-RA found no parameterization of a single edge, or the
    samples collide where the path does not)."""


class SampleCollision(TrajectoryError):
    """A sample of the motion collides although blends and edges passed their checks: the
    path grazes an obstacle between its checked states (a contact thinner than the
    verification resolution), which only denser states reveal."""


@dataclass(frozen=True)
class TimingSpace:
    """What timing needs of a problem: the checker, the metric and the limits."""

    are_free: Callable[[np.ndarray], np.ndarray]  #: (n, dof) -> (n,) bool
    weights: np.ndarray
    wraps: np.ndarray
    resolution: float  #: check step of blends [metric units]: the verification resolution
    velocity: np.ndarray  #: (dof,) applied velocity limits
    acceleration: np.ndarray  #: (dof,) applied acceleration limits
    #: The base's drive: a differential base stops wherever its base motion changes (a turn
    #: into a drive, one drive into another), so it never moves sideways.
    drive: DriveKind = "holonomic"


@dataclass(frozen=True)
class Timed:
    """A sampled trajectory (wrapped positions) and how it was made."""

    time: np.ndarray  #: (n,) [s]
    positions: np.ndarray  #: (n, dof)
    velocities: np.ndarray
    accelerations: np.ndarray
    duration: float  #: [s]
    rate: float  #: [Hz] the samples were taken at (lower than asked for a very long motion)
    stops: int  #: corners where the motion comes to rest (beyond start and goal)
    blends: int  #: corners passed through on a blend
    slowdown: float  #: the uniform slow-down applied after TOPP-RA (1: none)


def time_path(
    path: np.ndarray,
    space: TimingSpace,
    rate: float,
    deviation: float = DEFAULT_DEVIATION,
) -> Timed:
    """The fastest rest-to-rest motion along ``path`` (k, dof, wrapped waypoints, valid at
    ``space.resolution``) with blends of at most ``deviation``, sampled at ``rate`` [Hz]."""
    logging.getLogger("toppra").setLevel(logging.ERROR)
    path = np.asarray(path, dtype=float)
    points = _unwrapped(path, space.wraps)
    if len(points) == 1:
        zero = np.zeros((1, points.shape[1]))
        return Timed(np.zeros(1), points.copy(), zero, zero.copy(), 0.0, rate, 0, 0, 1.0)
    c = corners(points, deviation)
    if space.drive == "differential":
        c = Corners(c.points, c.lengths, c.directions, np.where(_base_turns(c), 0.0, c.half))
    c = _free_blends(c, space)
    try:
        timed = _sampled(c, space, rate)
    except SampleCollision:
        # Only blends can collide where the edges do not: time it again with stops alone.
        c = Corners(c.points, c.lengths, c.directions, np.zeros_like(c.half))
        timed = _sampled(c, space, rate)
    timed.positions[0] = path[0]
    timed.positions[-1] = path[-1]
    return timed


def _base_turns(c: Corners) -> np.ndarray:
    """The corners (k - 2,) where the base's direction of motion in (x, y, theta) changes: a
    blend there would mix a turn with a drive, or two drives, and move the base sideways."""
    base = c.directions[:, :3]
    norm = np.linalg.norm(base, axis=1)
    unit = np.where(norm[:, None] > 1e-12, base / np.maximum(norm, 1e-300)[:, None], 0.0)
    return np.linalg.norm(unit[1:] - unit[:-1], axis=1) > 1e-9


def lateral_speed(positions: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """The base's sideways speed (n,) [m/s]: its planar velocity across its heading."""
    theta = positions[:, 2]
    return np.abs(-np.sin(theta) * velocities[:, 0] + np.cos(theta) * velocities[:, 1])


def _unwrapped(path: np.ndarray, wraps: np.ndarray) -> np.ndarray:
    """Waypoints continuous across +-pi (each step the short way round), with the second
    copy of a repeated waypoint dropped (the ends are kept)."""
    steps = difference(path[:-1], path[1:], wraps)
    points = np.concatenate([path[:1], path[:1] + np.cumsum(steps, axis=0)])
    moves = np.linalg.norm(steps, axis=1) > 1e-12
    if not moves.any():
        return points[:1]
    # One copy of each repeat stays (the first; the goal itself at the end), so that no
    # corner is skipped by joining its neighbours with an edge nobody checked.
    keep = np.ones(len(points), dtype=bool)
    keep[1:-1] = moves[:-1]
    keep[len(points) - 2] &= bool(moves[-1]) or len(points) == 2
    return points[keep]


def _free_blends(c: Corners, space: TimingSpace) -> Corners:
    """The blends with every colliding one halved, and stopped after TIGHTENINGS halvings."""
    half = c.half.copy()
    for attempt in range(TIGHTENINGS + 1):
        current = Corners(c.points, c.lengths, c.directions, half)
        states = blend_states(current, space.weights, space.resolution)
        sizes = np.array([len(s) for s in states])
        if sizes.sum() == 0:
            return current
        stacked = np.concatenate([s for s in states if len(s)])
        free = np.asarray(space.are_free(np.where(space.wraps, wrap_angle(stacked), stacked)))
        owner = np.repeat(np.arange(len(states)), sizes)
        bad = np.unique(owner[~free])
        if len(bad) == 0:
            return current
        half[bad] = 0.0 if attempt == TIGHTENINGS else half[bad] / 2
    return Corners(c.points, c.lengths, c.directions, half)


def _stretch(c: Corners, first: int, last: int, space: TimingSpace) -> list[Any]:
    """TOPP-RA on waypoints first .. last; a stretch it cannot time is split at its corners."""
    geometry = BlendedPath(c, first, last)
    n = min(MAX_GRID, max(8, int(np.ceil(geometry.length / GRID_STEP))))
    grid = np.unique(np.concatenate([np.linspace(0, geometry.length, n + 1), geometry.breaks]))
    grid[0], grid[-1] = 0.0, geometry.length
    velocity = np.column_stack([-space.velocity, space.velocity])
    acceleration = np.column_stack([-space.acceleration, space.acceleration])
    algorithm = toppra.algorithm.TOPPRA(
        [
            toppra.constraint.JointVelocityConstraint(velocity),
            toppra.constraint.JointAccelerationConstraint(acceleration),
        ],
        geometry,
        gridpoints=grid,
        parametrizer="ParametrizeConstAccel",
    )
    timed = algorithm.compute_trajectory(0.0, 0.0)
    if timed is not None and np.isfinite(timed.duration) and timed.duration > 0:
        return [timed]
    if last - first > 1:  # stop at every corner of the stretch instead
        return [piece for i in range(first, last) for piece in _stretch(c, i, i + 1, space)]
    raise TrajectoryError(
        f"TOPP-RA found no timing of edge {first} of the path under the robot's limits"
    )


def _sampled(c: Corners, space: TimingSpace, rate: float) -> Timed:
    stops = [0, *(np.flatnonzero(c.half <= 0) + 1).tolist(), len(c.points) - 1]
    pieces = [p for a, b in itertools.pairwise(stops) for p in _stretch(c, a, b, space)]
    durations = np.array([float(p.duration) for p in pieces])
    ends = np.cumsum(durations)
    total = float(ends[-1])
    # Slow down uniformly where the dense samples exceed a limit (module docstring).
    dense = _evaluate(pieces, ends, _times(total, rate * CHECK_FACTOR))
    k = max(
        1.0,
        float(np.max(np.abs(dense[1]) / space.velocity)),
        float(np.sqrt(np.max(np.abs(dense[2]) / space.acceleration))),
    )
    if k > 1.0:
        k *= 1.0 + 1e-9
    rate = min(rate, (MAX_TRAJECTORY_SAMPLES - 1) / max(total * k, 1e-12))
    times = _times(total * k, rate)
    positions, velocities, accelerations = _evaluate(pieces, ends, times / k)
    velocities /= k
    accelerations /= k * k
    velocities[0] = velocities[-1] = 0.0
    positions = np.where(space.wraps, wrap_angle(positions), positions)
    free = np.asarray(space.are_free(positions))
    if not free.all():
        raise SampleCollision(
            f"the trajectory's sample at {times[np.argmin(free)]:.3f} s collides: the path "
            "grazes an obstacle between its checked states"
        )
    if space.drive == "differential":
        sideways = lateral_speed(positions, velocities)
        if sideways.max(initial=0.0) > LATERAL_TOLERANCE:
            raise TrajectoryError(
                f"the trajectory's sample at {times[np.argmax(sideways)]:.3f} s moves the "
                f"differential base sideways at {sideways.max():.2g} m/s"
            )
    blends = int((c.half > 0).sum())
    return Timed(
        times,
        positions,
        velocities,
        accelerations,
        total * k,
        rate,
        len(c.half) - blends,
        blends,
        k,
    )


def _times(duration: float, rate: float) -> np.ndarray:
    """Sample times from 0 to ``duration`` at ``rate``, the end included."""
    times = np.arange(0.0, duration, 1.0 / rate)
    if len(times) == 0 or duration - times[-1] > 1e-9:
        times = np.append(times, duration)
    else:
        times[-1] = duration
    return times


def _evaluate(pieces: list, ends: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, ...]:
    """Positions, velocities and accelerations (n, dof) of the joined pieces at ``times``."""
    which = np.minimum(np.searchsorted(ends, times, side="right"), len(pieces) - 1)
    starts = ends - np.array([float(p.duration) for p in pieces])
    dof = pieces[0].dof
    out = [np.empty((len(times), dof)) for _ in range(3)]
    for k in np.unique(which).tolist():
        mask = which == k
        local = np.clip(times[mask] - starts[k], 0.0, float(pieces[k].duration))
        for order in range(3):
            out[order][mask] = pieces[k](local, order)
    return tuple(out)
