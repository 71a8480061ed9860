"""A compiled k-d tree for exact k-nearest neighbours in a box with periodic axes.

scipy's ``cKDTree`` handles periodic axes (``boxsize``) on a slower code path: in the
10-D space of a mobile manipulator with three wrapping axes it answers a k = 45 query about
3x slower than without them (85 vs 27 us at 18,000 points), which made nearest neighbours,
not collision checking, the largest cost of LazyPRM*. This module is that one kernel,
compiled with numba, with the periodic distance built into the node bounds.

Coordinates are already scaled (the metric is Euclidean in them) and periodic coordinates
lie in ``[0, period)``; ``period[j] == inf`` marks a non-periodic axis. Along every axis the
difference between two coordinates counts the short way round, ``min(|d|, period - |d|)``,
which an infinite period leaves as ``|d|``: one branch-free formula for both kinds.

The tree splits at the sliding midpoint of the widest side of each node's tight bounding box
(Maneewongvatana and Mount 1999, scipy's default) and keeps each node's tight box, so a node's
lower bound is the exact distance from the query to its box on the torus. Points appended
after the tree was built (the *tail*) are scanned by brute force in the same pass, so a query
sees every stored point. Ties in distance are broken by the smaller index, so results do not
depend on the tree's shape.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: ``split_dim`` of a leaf, which holds the points ``ordered[:, start:end]``.
LEAF = -1

#: A node is skipped only when its box is farther than the k-th best by this factor (on
#: squared distances): a box bound is summed differently from a point's distance and may
#: round a few ulps above it, and a point at an exact tie with a smaller index must still be
#: found.
SLACK = 1.0 + 1e-12


@njit(cache=True)
def _box_gap(q: float, lo: float, hi: float, period: float) -> float:
    """Distance along one axis from coordinate q to the interval [lo, hi] (period inf: none)."""
    if q < lo:
        return min(lo - q, q + period - hi)
    if q > hi:
        return min(q - hi, lo + period - q)
    return 0.0


@njit(cache=True)
def _box_distance2(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, period: np.ndarray) -> float:
    total = 0.0
    for j in range(len(q)):
        g = _box_gap(q[j], lo[j], hi[j], period[j])
        total += g * g
    return total


@njit(cache=True)
def _distance2(q: np.ndarray, p: np.ndarray, period: np.ndarray) -> float:
    """Squared distance (period inf on plain axes).

    Summed axis by axis in order, exactly as ``_leaf_distances2`` does, so that a point's
    distance does not depend on whether it sits in the tail or in a leaf.
    """
    total = 0.0
    for j in range(len(q)):
        d = abs(q[j] - p[j])
        d = min(d, period[j] - d)
        total += d * d
    return total


@njit(cache=True)
def _leaf_distances2(
    q: np.ndarray, ordered: np.ndarray, period: np.ndarray, s: int, e: int, out: np.ndarray
) -> None:
    """Squared distances from q to the points ``ordered[:, s:e]``, into ``out[: e - s]``.

    The inner loop runs over points, so it vectorises without reassociating any sum (no
    fastmath: the same arithmetic as ``_distance2``, and infinite periods stay exact).
    """
    out[: e - s] = 0.0
    for j in range(len(q)):
        qj, pj = q[j], period[j]
        for t in range(s, e):
            d = abs(qj - ordered[j, t])
            d = min(d, pj - d)
            out[t - s] += d * d


@njit(cache=True)
def _extreme(points: np.ndarray, perm: np.ndarray, s: int, e: int, axis: int, lowest: bool) -> int:
    """Position in ``perm[s:e]`` of the point lowest (or highest) along ``axis``."""
    best = s
    for t in range(s + 1, e):
        v, b = points[perm[t], axis], points[perm[best], axis]
        if (v < b) if lowest else (v > b):
            best = t
    return best


@njit(cache=True)
def build(points: np.ndarray, leafsize: int) -> tuple[np.ndarray, ...]:
    """Build the tree over ``points`` (n, d).

    Returns the node arrays, in this order: the points in leaf order, axis-major
    (``ordered[:, t]`` is point ``perm[t]``); ``perm``; each node's ``start`` and ``end`` in
    that order; its ``split_dim`` (``LEAF`` for a leaf); its ``left`` and ``right`` children;
    its box, ``lower`` and ``upper`` (n_nodes, d).
    """
    n, dim = points.shape
    perm = np.arange(n)
    cap = max(1, 2 * n)
    start = np.empty(cap, np.int64)
    end = np.empty(cap, np.int64)
    split_dim = np.empty(cap, np.int64)
    left = np.empty(cap, np.int64)
    right = np.empty(cap, np.int64)
    lower = np.empty((cap, dim))
    upper = np.empty((cap, dim))
    stack = np.empty(cap, np.int64)
    count = 1
    start[0], end[0] = 0, n
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top]
        s, e = start[node], end[node]
        for j in range(dim):
            lower[node, j] = np.inf
            upper[node, j] = -np.inf
        for t in range(s, e):
            p = perm[t]
            for j in range(dim):
                v = points[p, j]
                lower[node, j] = min(lower[node, j], v)
                upper[node, j] = max(upper[node, j], v)
        split_dim[node] = LEAF
        if e - s <= leafsize:
            continue
        axis, width = 0, -1.0
        for j in range(dim):
            if upper[node, j] - lower[node, j] > width:
                axis, width = j, upper[node, j] - lower[node, j]
        if width <= 0.0:
            continue  # all points coincide: one leaf, however many
        cut = 0.5 * (lower[node, axis] + upper[node, axis])
        i, k = s, e - 1
        while i <= k:  # points below the cut to the front
            if points[perm[i], axis] < cut:
                i += 1
            else:
                perm[i], perm[k] = perm[k], perm[i]
                k -= 1
        # Slide the cut to the nearest point when one side is empty (scipy's rule).
        if i == s:
            t = _extreme(points, perm, s, e, axis, True)
            perm[t], perm[s] = perm[s], perm[t]
            i = s + 1
        elif i == e:
            t = _extreme(points, perm, s, e, axis, False)
            perm[t], perm[e - 1] = perm[e - 1], perm[t]
            i = e - 1
        split_dim[node] = axis
        left[node], right[node] = count, count + 1
        start[count], end[count] = s, i
        start[count + 1], end[count + 1] = i, e
        stack[top], stack[top + 1] = count, count + 1
        top += 2
        count += 2
    ordered = np.empty((dim, n))  # axis-major, so that a leaf's distances vectorise
    for t in range(n):
        for j in range(dim):
            ordered[j, t] = points[perm[t], j]
    return (
        ordered,
        perm,
        start[:count],
        end[:count],
        split_dim[:count],
        left[:count],
        right[:count],
        lower[:count],
        upper[:count],
    )


def empty(dim: int) -> tuple[np.ndarray, ...]:
    """The node arrays of a tree over no points, in ``build``'s layout (all points in the tail)."""
    index = np.zeros(0, dtype=np.int64)
    box = np.zeros((0, dim))
    return np.zeros((dim, 0)), index, index, index, index, index, index, box, box


@njit(cache=True)
def _worse(d: float, i: int, d_ref: float, i_ref: int) -> bool:
    return d > d_ref or (d == d_ref and i > i_ref)


@njit(cache=True)
def _sift_root(heap_d: np.ndarray, heap_i: np.ndarray, size: int) -> None:
    """Restore the max-heap after its root was replaced."""
    d, i = heap_d[0], heap_i[0]
    pos = 0
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _worse(
            heap_d[child + 1], heap_i[child + 1], heap_d[child], heap_i[child]
        ):
            child += 1
        if not _worse(heap_d[child], heap_i[child], d, i):
            break
        heap_d[pos], heap_i[pos] = heap_d[child], heap_i[child]
        pos = child
    heap_d[pos], heap_i[pos] = d, i


@njit(cache=True)
def _offer(heap_d: np.ndarray, heap_i: np.ndarray, size: int, k: int, d: float, i: int) -> int:
    """Offer candidate (d, i) to a max-heap of the best ``k``; returns the new size."""
    if size < k:
        pos = size
        size += 1
        while pos > 0:  # sift up
            parent = (pos - 1) // 2
            if not _worse(d, i, heap_d[parent], heap_i[parent]):
                break
            heap_d[pos], heap_i[pos] = heap_d[parent], heap_i[parent]
            pos = parent
        heap_d[pos], heap_i[pos] = d, i
        return size
    if _worse(d, i, heap_d[0], heap_i[0]):
        return size
    heap_d[0], heap_i[0] = d, i
    _sift_root(heap_d, heap_i, size)
    return size


@njit(cache=True, parallel=True)
def query(
    tree: tuple[np.ndarray, ...],
    n_tree: int,
    tail: np.ndarray,
    period: np.ndarray,
    queries: np.ndarray,
    k: int,
    radius: float = np.inf,
) -> tuple[np.ndarray, np.ndarray]:
    """The k nearest stored points to each query: indices and distances, (m, k) each.

    ``tree`` is what ``build`` returned for points ``0 .. n_tree - 1``; ``tail`` holds the
    points ``n_tree, n_tree + 1, ...``, scanned by brute force. Rows are sorted by distance,
    then index; ``1 <= k <=`` the points stored (``NearestNeighbors`` ensures both). Only
    points within ``radius`` count (and prune the descent); a row with fewer than k of them
    ends in index -1, distance inf.
    """
    ordered, perm, start, end, split_dim, left, right, lower, upper = tree
    m = queries.shape[0]
    out_i = np.empty((m, k), np.int64)
    out_d = np.empty((m, k))
    n_nodes = len(start)
    widest = 0  # the largest leaf (more than leafsize only where points coincide)
    for node in range(n_nodes):
        if split_dim[node] == LEAF:
            widest = max(widest, end[node] - start[node])
    within = radius * radius  # points farther than the radius are never offered
    reach = within * SLACK  # nor are boxes farther than it visited
    for r in prange(m):  # queries are independent: one thread each, same results
        heap_d = np.empty(k)
        heap_i = np.empty(k, np.int64)
        stack = np.empty(max(1, n_nodes), np.int64)
        stack_d = np.empty(max(1, n_nodes))
        scratch = np.empty(widest)
        q = queries[r]
        size = 0
        for t in range(len(tail)):
            d = _distance2(q, tail[t], period)
            if d <= within:
                size = _offer(heap_d, heap_i, size, k, d, n_tree + t)
        top = 0
        if n_nodes > 0:
            stack[0] = 0
            stack_d[0] = _box_distance2(q, lower[0], upper[0], period)
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if stack_d[top] > (heap_d[0] * SLACK if size == k else reach):
                continue
            if split_dim[node] == LEAF:
                first = start[node]
                _leaf_distances2(q, ordered, period, first, end[node], scratch)
                for t in range(first, end[node]):
                    d = scratch[t - first]
                    if (size < k and d <= within) or (size == k and d <= heap_d[0]):
                        size = _offer(heap_d, heap_i, size, k, d, perm[t])
                continue
            a, b = left[node], right[node]
            da = _box_distance2(q, lower[a], upper[a], period)
            db = _box_distance2(q, lower[b], upper[b], period)
            if da > db:
                a, b, da, db = b, a, db, da
            worst = heap_d[0] * SLACK if size == k else reach
            if db <= worst:  # the farther child first, so that the nearer is popped next
                stack[top], stack_d[top] = b, db
                top += 1
            if da <= worst:
                stack[top], stack_d[top] = a, da
                top += 1
        _drain(heap_d, heap_i, size, k, out_d[r], out_i[r])
    return out_i, out_d


@njit(cache=True, parallel=True)
def query_split(
    tree: tuple[np.ndarray, ...],
    n_tree: int,
    tail: np.ndarray,
    period: np.ndarray,
    queries: np.ndarray,
    member: np.ndarray,
    k_in: int,
    k_out: int,
    radius: float = np.inf,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The ``k_in`` nearest stored points with ``member`` True and the ``k_out`` nearest with
    it False, to each query, in one descent: indices and distances (m, k_in), (m, k_out).

    ``member`` (stored points,) splits the points in two sets. Each set keeps its own heap;
    a box is skipped only when it is farther than both sets' k-th best, so each set's answer
    is exactly what :func:`query` over that set alone returns (rows sorted by distance, then
    index; -1 / inf where a set has fewer points within ``radius``). The descent is
    :func:`query`'s, with two heaps: kept apart so that the hot single-set query pays for no
    set test.
    """
    ordered, perm, start, end, split_dim, left, right, lower, upper = tree
    m = queries.shape[0]
    in_i = np.empty((m, k_in), np.int64)
    in_d = np.empty((m, k_in))
    out_i = np.empty((m, k_out), np.int64)
    out_d = np.empty((m, k_out))
    n_nodes = len(start)
    widest = 0
    for node in range(n_nodes):
        if split_dim[node] == LEAF:
            widest = max(widest, end[node] - start[node])
    within = radius * radius
    reach = within * SLACK
    for r in prange(m):
        heap_d = np.empty((2, max(k_in, k_out, 1)))
        heap_i = np.empty((2, max(k_in, k_out, 1)), np.int64)
        size = np.zeros(2, np.int64)
        ks = np.array([k_out, k_in])
        stack = np.empty(max(1, n_nodes), np.int64)
        stack_d = np.empty(max(1, n_nodes))
        scratch = np.empty(widest)
        q = queries[r]
        for t in range(len(tail)):
            d = _distance2(q, tail[t], period)
            s = 1 if member[n_tree + t] else 0
            if ks[s] > 0 and d <= within:
                size[s] = _offer(heap_d[s], heap_i[s], size[s], ks[s], d, n_tree + t)
        top = 0
        if n_nodes > 0:
            stack[0] = 0
            stack_d[0] = _box_distance2(q, lower[0], upper[0], period)
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            worst = _split_bound(heap_d, size, ks, reach)
            if stack_d[top] > worst:
                continue
            if split_dim[node] == LEAF:
                first = start[node]
                _leaf_distances2(q, ordered, period, first, end[node], scratch)
                for t in range(first, end[node]):
                    d = scratch[t - first]
                    p = perm[t]
                    s = 1 if member[p] else 0
                    k = ks[s]
                    if (size[s] < k and d <= within) or (
                        k > 0 and size[s] == k and d <= heap_d[s, 0]
                    ):
                        size[s] = _offer(heap_d[s], heap_i[s], size[s], k, d, p)
                continue
            a, b = left[node], right[node]
            da = _box_distance2(q, lower[a], upper[a], period)
            db = _box_distance2(q, lower[b], upper[b], period)
            if da > db:
                a, b, da, db = b, a, db, da
            worst = _split_bound(heap_d, size, ks, reach)
            if db <= worst:
                stack[top], stack_d[top] = b, db
                top += 1
            if da <= worst:
                stack[top], stack_d[top] = a, da
                top += 1
        _drain(heap_d[1], heap_i[1], size[1], k_in, in_d[r], in_i[r])
        _drain(heap_d[0], heap_i[0], size[0], k_out, out_d[r], out_i[r])
    return in_i, in_d, out_i, out_d


@njit(cache=True)
def _split_bound(heap_d: np.ndarray, size: np.ndarray, ks: np.ndarray, reach: float) -> float:
    """The farthest a box may be and still matter to either set (squared)."""
    worst = 0.0
    for s in range(2):
        if ks[s] == 0:
            continue
        bound = heap_d[s, 0] * SLACK if size[s] == ks[s] else reach
        worst = max(worst, bound)
    return worst


@njit(cache=True)
def _drain(
    heap_d: np.ndarray, heap_i: np.ndarray, size: int, k: int, out_d: np.ndarray, out_i: np.ndarray
) -> None:
    """Heap sort into rows sorted by distance, then index (the worst goes last), padded
    with inf / -1."""
    for t in range(size, k):
        out_d[t], out_i[t] = np.inf, -1
    for t in range(size - 1, -1, -1):
        out_d[t], out_i[t] = np.sqrt(heap_d[0]), heap_i[0]
        if t > 0:
            heap_d[0], heap_i[0] = heap_d[t], heap_i[t]
            _sift_root(heap_d, heap_i, t)
