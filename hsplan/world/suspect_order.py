"""The order in which a batch's suspects meet the exact check: by state, most overlapping first.

The filter hands its suspects (state, pair) to coal grouped by state and, within a state, by
increasing clearance of the pair's spheres, so that a colliding state tends to stop at its
first exact check. ``np.lexsort((clearance, state))`` is that order (the reference); a batch
holds a few suspects per state, so a counting sort by state and an insertion sort within
each state, both stable, give the same permutation in linear time.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def by_state(state: np.ndarray, clearance: np.ndarray, states: int) -> np.ndarray:
    """The permutation that sorts suspects by ``state`` (0 .. states - 1), then by
    ``clearance``, ties in their given order: ``np.lexsort((clearance, state))``."""
    return _by_state(state.astype(np.int64), clearance.astype(np.float64), states)


def by_state_reference(state: np.ndarray, clearance: np.ndarray, states: int) -> np.ndarray:
    """:func:`by_state` by numpy's lexsort."""
    return np.lexsort((clearance, state))


@njit(cache=True)
def _by_state(state, clearance, states):  # pragma: no cover
    m = state.shape[0]
    first = np.zeros(states + 1, dtype=np.int64)
    for i in range(m):
        first[state[i] + 1] += 1
    for s in range(states):
        first[s + 1] += first[s]
    fill = first[:-1].copy()
    order = np.empty(m, dtype=np.int64)
    for i in range(m):
        order[fill[state[i]]] = i
        fill[state[i]] += 1
    for s in range(states):
        for k in range(first[s] + 1, first[s + 1]):
            item = order[k]
            key = clearance[item]
            j = k - 1
            while j >= first[s] and clearance[order[j]] > key:
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = item
    return order
