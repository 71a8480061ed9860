"""Self pairs whose coarse sphere covers touch, for a batch of states: one compiled call.

A varying self pair (two robot bodies a joint moves relative to each other, not in a
certified table) is a *suspect* of a state when some coarse sphere of one body meets some
coarse sphere of the other: ``|c_i - c_j| <= r_i + r_j + PAD``. The checker lays the sphere
pairs out contiguous by self pair (``starts``); per state and pair, the suspect's clearance
is the smallest ``|c_i - c_j| - (r_i + r_j)`` over its touching sphere pairs, by which the
checker orders its exact checks (most overlapping first). Covers contain their bodies, so a
pair that is no suspect cannot collide. :func:`suspects_reference` is the numpy version the
tests compare :func:`suspects` with.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Spheres this close [m] count as touching (float64 round-off is ~1e-15 m here).
PAD = 1e-9


def suspects(
    centres: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    reach: np.ndarray,
    starts: np.ndarray,
    pair_ids: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(states, pairs, clearances) of the suspects, for sphere centres (S, 3, N) [m], the
    sphere pairs (``first[k]``, ``second[k]``) with contact distances ``reach`` (K,) [m],
    the block of each self pair's sphere pairs (``starts``, (P,)) and its pair number."""
    return _suspects(np.ascontiguousarray(centres), first, second, reach, starts, pair_ids)


def suspects_reference(
    centres: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    reach: np.ndarray,
    starts: np.ndarray,
    pair_ids: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`suspects` in numpy, sorted by (pair, state) as :func:`suspects` returns them."""
    delta = centres[first] - centres[second]  # (K, 3, N)
    d2 = (delta * delta).sum(axis=1)
    touching = d2 <= ((reach + PAD) ** 2)[:, None]
    clearance = np.where(touching, np.sqrt(d2) - reach[:, None], np.inf)
    block = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(first))))
    best = np.full((len(starts), centres.shape[2]), np.inf)
    np.minimum.at(best, block, clearance)
    pair, state = np.nonzero(np.isfinite(best))
    return state, pair_ids[pair], best[pair, state]


@njit(cache=True)
def _suspects(centres, first, second, reach, starts, pair_ids):  # pragma: no cover
    n = centres.shape[2]
    blocks = starts.shape[0]
    spheres = first.shape[0]
    best = np.empty(n)
    out_state = np.empty(blocks * n, dtype=np.int64)
    out_pair = np.empty(blocks * n, dtype=np.int64)
    out_clearance = np.empty(blocks * n)
    m = 0
    for b in range(blocks):
        stop = starts[b + 1] if b + 1 < blocks else spheres
        best[:] = np.inf
        for k in range(starts[b], stop):
            i, j = first[k], second[k]
            limit = reach[k] + PAD
            limit2 = limit * limit
            for s in range(n):
                dx = centres[i, 0, s] - centres[j, 0, s]
                dy = centres[i, 1, s] - centres[j, 1, s]
                dz = centres[i, 2, s] - centres[j, 2, s]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 <= limit2:
                    gap = np.sqrt(d2) - reach[k]
                    if gap < best[s]:
                        best[s] = gap
        for s in range(n):
            if best[s] < np.inf:
                out_state[m] = s
                out_pair[m] = pair_ids[b]
                out_clearance[m] = best[s]
                m += 1
    return out_state[:m], out_pair[:m], out_clearance[:m]
