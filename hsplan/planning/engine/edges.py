"""Collision checks of roadmap edges that stop at the first collision.

An edge a -> b is valid when its interior states, spaced no farther apart than the
resolution (the states of :func:`hsplan.robot.metric.edge_points`: ``t = i / m`` for
``i = 1 .. m - 1``, ``m = ceil(length / resolution)``), are all free. Checking them from one
end to the other wastes most of the work on an invalid edge: a wall is usually met somewhere
in the middle. Here the states are visited in bisection order (van der Corput, as OMPL's
discrete motion validator does), level by level: level 1 is the state nearest the middle,
level 2 the quarter points, and so on, each level halving the gaps left by the ones before
it. With ``S`` the power of two at or above ``m``, level ``l`` holds the interior indices
that are odd multiples of ``S / 2^l``; over all levels every interior index is visited
exactly once, so a valid edge costs exactly what it cost before and the verdict is the same
for every edge.

Edges are checked together, one batch of the collision checker per level across all of
them, so that the batched checker stays busy while each edge stops at its first colliding
state. With ``abort=True`` (the lazy search's candidate path) the whole check stops at the
end of the first level that finds any edge invalid: the path is dead, and the edges not yet
decided are left unknown for a later search rather than checked to the end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hsplan.robot.drive import Drive
from hsplan.robot.metric import difference, distance, wrap_angle

#: Verdicts of :func:`check_edges`.
VALID, INVALID, UNKNOWN = 1, 0, -1
#: With ``certify``, :func:`check_edges` asks for certificates of pieces of this many states.
CERTIFY_STRIDE = 4


@dataclass(frozen=True)
class EdgeCheck:
    """The outcome of :func:`check_edges` for a batch of edges."""

    verdicts: np.ndarray  #: (n,) VALID, INVALID or UNKNOWN (abandoned by ``abort``)
    states_checked: int  #: interior states collision-checked
    states_saved: int  #: interior states of the invalid edges left unchecked by early exit
    #: interior states of the levels visited that a clearance certificate proved free (not
    #: checked; ``certify``)
    states_certified: int = 0


def interior_counts(
    a: np.ndarray, b: np.ndarray, resolution: float, weights: np.ndarray, wraps: np.ndarray
) -> np.ndarray:
    """Number of steps ``m`` of each edge (n,): ``m - 1`` interior states to check."""
    return steps_of(np.atleast_1d(distance(a, b, weights, wraps)), resolution)


def steps_of(length: np.ndarray, resolution: float) -> np.ndarray:
    """Steps ``m`` of edges of metric ``length`` (n,) at ``resolution`` (as edge_points)."""
    return np.maximum(1, np.ceil(length / resolution)).astype(np.int64)


def bisection_level(steps: np.ndarray, level: int) -> tuple[np.ndarray, np.ndarray]:
    """The interior states of level ``level`` (>= 1) of edges with ``steps`` (n,) steps.

    Returns ``(owner, index)``: for each state, its edge and its index ``i`` in ``1 .. m-1``.
    """
    span = np.left_shift(1, np.ceil(np.log2(np.maximum(steps, 1))).astype(np.int64))
    span = np.where(span < steps, span * 2, span)  # guard against log2 rounding down
    offset = span >> level
    stride = span >> (level - 1)
    count = np.where(offset > 0, -(-(steps - offset) // np.maximum(stride, 1)), 0)
    count = np.maximum(count, 0)
    owner = np.repeat(np.arange(len(steps)), count)
    first = np.cumsum(count) - count
    rank = np.arange(len(owner)) - np.repeat(first, count)
    return owner, offset[owner] + rank * stride[owner]


def levels(steps: np.ndarray) -> int:
    """Bisection levels needed to visit every interior state of every edge."""
    top = int(steps.max(initial=1))
    return max(0, int(np.ceil(np.log2(top)))) if top > 1 else 0


def check_edges(
    are_free: Callable[[np.ndarray], np.ndarray],
    a: np.ndarray,
    b: np.ndarray,
    resolution: float,
    weights: np.ndarray,
    wraps: np.ndarray,
    *,
    abort: bool = False,
    drive: Drive | None = None,
    certify: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    stride: int = CERTIFY_STRIDE,
) -> EdgeCheck:
    """Check the edges ``a[i] -> b[i]`` (n, dof) at ``resolution`` (metric units), in
    bisection order, each edge stopping at its first colliding state.

    The end points are not checked (roadmap vertices are checked when they are added). With
    a ``drive`` that does not move straight (a differential base), an edge is that drive's
    motion, its states spaced along the motion's cost.

    ``certify(u, v)`` (straight edges only) says which straight motions ``u[i] -> v[i]`` are
    free at every state (:meth:`hsplan.world.motion_certificates.Certifier.free_segments`):
    each edge is cut at every ``stride``-th state, and the states of a certified piece (its
    ends included) are not checked. A certificate proves a state free, so the verdicts are
    those of the full check.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    b = np.atleast_2d(np.asarray(b, dtype=float))
    n = len(a)
    pieces = None if drive is None or drive.straight or n == 0 else drive.pieces(a, b)
    if pieces is None:
        steps = interior_counts(a, b, resolution, weights, wraps)
    else:
        steps = steps_of(pieces.cost, resolution)
    verdicts = np.full(n, VALID, dtype=np.int64)
    if n == 0:
        return EdgeCheck(verdicts, 0, 0)
    delta = difference(a, b, wraps)
    inv_steps = 1.0 / steps
    alive = np.ones(n, dtype=bool)  # not yet found invalid
    reached = np.zeros(n, dtype=np.int64)  # states of the levels visited, certified or not
    covered = None
    certified = 0  # states of the visited levels a certificate proved free, not checked
    if certify is not None and pieces is None:
        covered, first_piece = _certified(certify, a, delta, steps, inv_steps, stride)
    total = 0
    depth = levels(steps)
    for level in range(1, depth + 1):
        owner, index = bisection_level(steps, level)
        keep = alive[owner]
        np.add.at(reached, owner[keep], 1)
        if covered is not None:
            sure = keep & _is_covered(covered, first_piece, owner, index, steps, stride)
            certified += int(sure.sum())
            keep &= ~sure
        owner, index = owner[keep], index[keep]
        if len(owner) == 0:
            continue
        # The same arithmetic as edge_points (linspace: i * (1 / m)), so the states and
        # hence the verdicts are those of a full check.
        t = index * inv_steps[owner]
        if pieces is None:
            states = a[owner] + t[:, None] * delta[owner]
            states = np.where(wraps, wrap_angle(states), states)
        else:
            states = pieces.at(owner, t, wraps)
        free = are_free(states)
        total += len(states)
        hit = np.unique(owner[~free])
        alive[hit] = False
        if abort and len(hit):
            break
    else:
        level = depth
    verdicts[~alive] = INVALID
    if abort and level < depth:
        # Edges still alive with levels left are undecided (those whose states left are all
        # certified too: the verdicts are the full check's).
        pending = alive & (reached < steps - 1)
        verdicts[pending] = UNKNOWN
    saved = int(((steps - 1) - reached)[~alive].sum())
    return EdgeCheck(verdicts, total, saved, certified)


def _certified(
    certify: Callable[[np.ndarray, np.ndarray], np.ndarray],
    a: np.ndarray,
    delta: np.ndarray,
    steps: np.ndarray,
    inv_steps: np.ndarray,
    stride: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Which pieces of the edges a certificate proves free: a flat (pieces,) mask, piece
    ``k`` of edge ``e`` (states ``k * stride`` to ``min((k + 1) * stride, m)``) at
    ``first_piece[e] + k``; and ``first_piece`` (n,)."""
    pieces = -(-steps // stride)
    first_piece = np.cumsum(pieces) - pieces
    owner = np.repeat(np.arange(len(steps)), pieces)
    k = np.arange(int(pieces.sum())) - first_piece[owner]
    lo = k * stride
    hi = np.minimum(lo + stride, steps[owner])
    # The states the check would visit there (edge_points' arithmetic), not wrapped: v - u
    # is then the piece's motion, whichever way round the edge goes.
    u = a[owner] + (lo * inv_steps[owner])[:, None] * delta[owner]
    v = a[owner] + (hi * inv_steps[owner])[:, None] * delta[owner]
    return np.asarray(certify(u, v), dtype=bool), first_piece


def _is_covered(
    covered: np.ndarray,
    first_piece: np.ndarray,
    owner: np.ndarray,
    index: np.ndarray,
    steps: np.ndarray,
    stride: int,
) -> np.ndarray:
    """Whether interior state ``index`` of edge ``owner`` lies in a certified piece (a cut
    state: either piece it ends)."""
    k = index // stride
    pieces = -(-steps[owner] // stride)
    inside = covered[first_piece[owner] + np.minimum(k, pieces - 1)]
    at_cut = (index % stride == 0) & (k > 0)
    before = covered[first_piece[owner] + np.maximum(k - 1, 0)]
    return inside | (at_cut & before)
