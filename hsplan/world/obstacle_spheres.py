"""Robot-obstacle pairs whose coarse sphere covers may touch, for a batch: one compiled call.

The floor grid (:class:`hsplan.world.shapes.ReachGrid`) names, per state, the obstacles within
the robot's reach of where its base stands: the candidates (state, obstacle). For each body
and candidate, the body's coarse spheres are tested against the obstacle's distance lower
bound (:class:`hsplan.world.shapes.ShapeField`, a rounded box: exact for boxes and spheres,
the bounding box of cylinders and meshes); a body whose smallest clearance ``bound - radius``
is at most zero makes the pair (body, obstacle) a suspect of that state, with that
clearance. Covers contain their bodies and the bound never exceeds the true distance, so a
pair that is no suspect cannot collide. The arithmetic is the numpy reference's
(:func:`suspects_reference`) operation for operation, so both give the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hsplan.world.shapes import box_gap2


def suspects(
    centres: np.ndarray,
    radius: np.ndarray,
    segment_starts: np.ndarray,
    candidates: np.ndarray,
    obstacles: np.ndarray,
    field: tuple[np.ndarray, ...],
    pair_of: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(states, pairs, clearances) of the suspects, body by body (in the covers' storage
    order), candidate by candidate. ``centres`` (S, 3, N) are the coarse spheres' world
    centres [m], ``radius`` (S,) their radii, ``segment_starts`` (B,) each stored body's first
    sphere; ``candidates`` and ``obstacles`` (C,) the candidate states and obstacles;
    ``field`` the obstacles' (origin, rot_t, half, rho); ``pair_of`` (B, O) the pair number of
    each stored body and obstacle."""
    origin, rot_t, half, rho = field
    return _suspects(
        np.ascontiguousarray(centres),
        radius,
        segment_starts.astype(np.int64),
        candidates.astype(np.int64),
        obstacles.astype(np.int64),
        origin,
        rot_t,
        half,
        rho,
        pair_of.astype(np.int64),
    )


def suspects_reference(
    centres: np.ndarray,
    radius: np.ndarray,
    segment_starts: np.ndarray,
    candidates: np.ndarray,
    obstacles: np.ndarray,
    field: tuple[np.ndarray, ...],
    pair_of: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`suspects` in numpy (the filter's former code, the tests' oracle)."""
    origin, rot_t, half, rho = field
    points = np.take(centres, candidates, axis=2)  # (S, 3, C)
    delta = points - origin[obstacles].T
    rt = rot_t[obstacles]
    x, y, z = delta[:, 0], delta[:, 1], delta[:, 2]
    x, y, z = (
        rt[..., 0, 0] * x + rt[..., 0, 1] * y + rt[..., 0, 2] * z,
        rt[..., 1, 0] * x + rt[..., 1, 1] * y + rt[..., 1, 2] * z,
        rt[..., 2, 0] * x + rt[..., 2, 1] * y + rt[..., 2, 2] * z,
    )
    sq = np.zeros(x.shape)
    for coordinate, h in (
        (x, half[obstacles, 0]),
        (y, half[obstacles, 1]),
        (z, half[obstacles, 2]),
    ):
        excess = np.maximum(np.abs(coordinate) - h, 0.0)
        sq += excess * excess
    dist = np.sqrt(sq) - rho[obstacles] - radius[:, None]
    body_clearance = np.minimum.reduceat(dist, segment_starts, axis=0)  # (B, C)
    stored, hit = np.nonzero(body_clearance <= 0.0)
    return candidates[hit], pair_of[stored, obstacles[hit]], body_clearance[stored, hit]


@njit(cache=True)
def _suspects(
    centres, radius, starts, candidates, obstacles, origin, rot_t, half, rho, pair_of
):  # pragma: no cover
    spheres = centres.shape[0]
    bodies = starts.shape[0]
    count = candidates.shape[0]
    out_state = np.empty(bodies * count, dtype=np.int64)
    out_pair = np.empty(bodies * count, dtype=np.int64)
    out_clearance = np.empty(bodies * count)
    m = 0
    for b in range(bodies):
        stop = starts[b + 1] if b + 1 < bodies else spheres
        for c in range(count):
            n, o = candidates[c], obstacles[c]
            best = np.inf
            for s in range(starts[b], stop):
                dx = centres[s, 0, n] - origin[o, 0]
                dy = centres[s, 1, n] - origin[o, 1]
                dz = centres[s, 2, n] - origin[o, 2]
                gap = np.sqrt(box_gap2(rot_t, half, o, dx, dy, dz)) - rho[o] - radius[s]
                if gap < best:
                    best = gap
            if best <= 0.0:
                out_state[m] = n
                out_pair[m] = pair_of[b, o]
                out_clearance[m] = best
                m += 1
    return out_state[:m], out_pair[:m], out_clearance[:m]
