"""Incremental shortest paths on the lazy roadmap: Lifelong Planning A* (Koenig et al. 2004).

The question: after the lazy search removed the invalid edges of its candidate path, or after
a batch of new vertices and edges arrived, what is the shortest start-goal path now? A fresh
A* answers it by searching the whole roadmap again; in a walled flat, where most candidate
paths run through a wall and each search finds one or two invalid edges, that repetition was
the engine's second largest cost. LPA* keeps the search's state between queries and repairs
only what the change touched.

Every vertex has ``g`` (its distance from the start as last expanded) and ``rhs`` (the
one-step lookahead: 0 at the start, else the best ``g(u) + c(u, v)`` over live neighbours u,
with ``parent`` the half-edge that achieves it). A vertex with ``g != rhs`` is *inconsistent*
and sits in a priority queue keyed ``(min(g, rhs) + h, min(g, rhs))``, h being the metric
distance to the nearest goal (consistent, so keys order expansions as A*'s f does). An edge
change only updates the ``rhs`` of its two end points; expansion makes a vertex consistent and
passes the change to its neighbours. A query expands until a consistent goal's key is at most
the queue's top key (then that goal's ``g`` is its true distance and the parent chain is a
shortest path, as in A*) or until the top key reaches the caller's bound (no path shorter than
the best one known). A change of goals changes h for every vertex, so it restarts the search.

The answer is the same as a fresh A*'s (same cost; with ties, possibly another path of that
cost); the tests compare both on random graphs with random removals and additions.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from numba import njit

from hsplan.planning.engine.graph import Roadmap, _grown, path_to

INF = np.inf
#: Relative tolerance under which two keys' first components tie.
TIE = 1e-9


@cache
def warm_up() -> None:
    """Compile (or load from numba's cache) the kernels, once per process."""
    graph = Roadmap()
    graph.add_vertices(3)
    search = IncrementalSearch(graph)
    search.add_vertices(np.zeros(3))
    ids = graph.connect(np.array([1, 2]), np.array([0, 1]), np.array([1.0, 1.0]))
    search.edges_added(ids)
    search.set_goals(np.array([2]), np.zeros(3))
    search.shortest_path(np.inf)
    graph.remove_edge(1)
    search.edge_removed(1)
    search.shortest_path(np.inf)


class IncrementalSearch:
    """LPA* from vertex 0 (the start) to a set of goal vertices, over a :class:`Roadmap`.

    The caller tells it every change: :meth:`add_vertices` (with their heuristic values),
    :meth:`edges_added`, :meth:`edge_removed` (after ``Roadmap.remove_edge``) and
    :meth:`set_goals` (goals and the heuristic of every vertex, which restarts the search).
    """

    def __init__(self, roadmap: Roadmap, start: int = 0) -> None:
        self.roadmap = roadmap
        self.start = start
        self.n = 0
        self.g = np.zeros(0)
        self.rhs = np.zeros(0)
        self.h = np.zeros(0)
        self.parent = np.zeros(0, dtype=np.int64)
        self.k1 = np.zeros(0)
        self.k2 = np.zeros(0)
        self.where = np.zeros(0, dtype=np.int64)
        self.heap = np.zeros(0, dtype=np.int64)
        self.is_goal = np.zeros(0, dtype=bool)
        self.goals = np.zeros(0, dtype=np.int64)
        self.size = np.zeros(1, dtype=np.int64)  #: heap size, in an array the kernels update
        self.expansions = 0  #: vertices expanded over the search's life
        self.restarts = 0  #: fresh searches after a broken parent chain (expected: none)

    def add_vertices(self, h: np.ndarray) -> None:
        """Append vertices ``n .. n + len(h) - 1`` with heuristic values ``h``."""
        count = len(h)
        needed = self.n + count
        if needed > len(self.g):
            capacity = max(needed, 2 * len(self.g), 1024)
            self.g = _grown(self.g, capacity)
            self.rhs = _grown(self.rhs, capacity)
            self.h = _grown(self.h, capacity)
            self.parent = _grown(self.parent, capacity)
            self.k1 = _grown(self.k1, capacity)
            self.k2 = _grown(self.k2, capacity)
            self.where = _grown(self.where, capacity)
            self.heap = _grown(self.heap, capacity)
            self.is_goal = _grown(self.is_goal, capacity)
        new = slice(self.n, needed)
        self.g[new] = INF
        self.rhs[new] = INF
        self.h[new] = h
        self.parent[new] = -1
        self.where[new] = -1
        first = self.n
        self.n = needed
        if first <= self.start < needed:
            self._reset()

    def set_goals(self, goals: np.ndarray, h: np.ndarray) -> None:
        """New goal vertices and the heuristic of every vertex (n,): restarts the search."""
        self.goals = np.asarray(goals, dtype=np.int64)
        self.is_goal[: self.n] = False
        self.is_goal[self.goals] = True
        self.h[: self.n] = h
        self._reset()

    def _reset(self) -> None:
        n = self.n
        self.g[:n] = INF
        self.rhs[:n] = INF
        self.parent[:n] = -1
        self.where[:n] = -1
        self.size[0] = 0
        self.rhs[self.start] = 0.0
        _update(self._state(), self.start)

    def _state(self) -> tuple[Any, ...]:
        r = self.roadmap
        return (
            r._head,
            r._to,
            r._following,
            r._cost,
            r._alive,
            self.g,
            self.rhs,
            self.h,
            self.parent,
            self.k1,
            self.k2,
            self.where,
            self.heap,
            self.size,
            np.int64(self.start),
        )

    def edges_added(self, edges: np.ndarray) -> None:
        """Edges just connected in the roadmap (their ids)."""
        _edges_added(self._state(), np.asarray(edges, dtype=np.int64))

    def edge_removed(self, edge: int) -> None:
        """An edge just removed from the roadmap."""
        _edge_removed(self._state(), edge)

    def shortest_path(self, bound: float = INF) -> tuple[list[int], list[int], float] | None:
        """The shortest path from the start to a goal costing less than ``bound``:
        (vertices, edges, cost), or None."""
        if len(self.goals) == 0:
            return None
        for _ in range(2):
            goal, expanded = _compute(self._state(), self.goals, self.is_goal, bound)
            self.expansions += expanded
            if goal < 0:
                return None
            vertices, edges = path_to(self.roadmap._to, self.parent[: self.n], goal, self.start)
            if len(vertices):
                return vertices.tolist(), edges.tolist(), float(self.g[goal])
            # A broken parent chain would mean an inconsistent vertex on the path (rounding
            # beyond TIE): search afresh rather than guess.
            self.restarts += 1
            self._reset()
        raise RuntimeError("LPA*: no parent chain to the start even after a fresh search")


# --- kernels ----------------------------------------------------------------------------------
# ``state`` is the tuple of _state(): the roadmap's forward star, then the search's arrays.


@njit(cache=True)
def _before(k1: np.ndarray, k2: np.ndarray, a: int, b: int) -> bool:
    if k1[a] != k1[b]:
        return k1[a] < k1[b]
    if k2[a] != k2[b]:
        return k2[a] < k2[b]
    return a < b


@njit(cache=True)
def _sift_up(heap, k1, k2, where, pos):
    v = heap[pos]
    while pos > 0:
        parent = (pos - 1) // 2
        if not _before(k1, k2, v, heap[parent]):
            break
        heap[pos] = heap[parent]
        where[heap[pos]] = pos
        pos = parent
    heap[pos] = v
    where[v] = pos


@njit(cache=True)
def _sift_down(heap, k1, k2, where, pos, size):
    v = heap[pos]
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _before(k1, k2, heap[child + 1], heap[child]):
            child += 1
        if not _before(k1, k2, heap[child], v):
            break
        heap[pos] = heap[child]
        where[heap[pos]] = pos
        pos = child
    heap[pos] = v
    where[v] = pos


@njit(cache=True)
def _queue_remove(heap, k1, k2, where, size, v):
    pos = where[v]
    where[v] = -1
    size[0] -= 1
    last = size[0]
    if pos == last:
        return
    moved = heap[last]
    heap[pos] = moved
    where[moved] = pos
    _sift_up(heap, k1, k2, where, pos)
    _sift_down(heap, k1, k2, where, where[moved], last)


@njit(cache=True)
def _queue_set(state, v):
    """Put v in the queue with its key if inconsistent, take it out otherwise."""
    g, rhs, h, k1, k2, where, heap, size = (
        state[5],
        state[6],
        state[7],
        state[9],
        state[10],
        state[11],
        state[12],
        state[13],
    )
    if g[v] == rhs[v]:
        if where[v] != -1:
            _queue_remove(heap, k1, k2, where, size, v)
        return
    m = min(g[v], rhs[v])
    k1[v] = m + h[v]
    k2[v] = m
    if where[v] == -1:
        pos = size[0]
        heap[pos] = v
        where[v] = pos
        size[0] += 1
        _sift_up(heap, k1, k2, where, pos)
    else:
        pos = where[v]
        _sift_up(heap, k1, k2, where, pos)
        _sift_down(heap, k1, k2, where, where[v], size[0])


@njit(cache=True)
def _update(state, v):
    """Recompute rhs(v) and its parent from all live neighbours, then requeue v."""
    head, to, following, cost, alive = state[0], state[1], state[2], state[3], state[4]
    g, rhs, parent, start = state[5], state[6], state[8], state[14]
    if v != start:
        best = INF
        via = -1
        h = head[v]
        while h != -1:
            if alive[h // 2]:
                value = g[to[h]] + cost[h // 2]
                if value < best:
                    best = value
                    via = h ^ 1  # the half-edge from the neighbour into v
            h = following[h]
        rhs[v] = best
        parent[v] = via
    _queue_set(state, v)


@njit(cache=True)
def _offer(state, v, value, via):
    """rhs(v) may drop to ``value`` through half-edge ``via``."""
    rhs, parent = state[6], state[8]
    if value < rhs[v]:
        rhs[v] = value
        parent[v] = via
        _queue_set(state, v)


@njit(cache=True)
def _edges_added(state, edges):
    to, cost, g = state[1], state[3], state[5]
    for e in edges:
        down, up = 2 * e, 2 * e + 1  # down: high -> low; up: low -> high
        high, low = to[up], to[down]
        if g[high] < INF:
            _offer(state, low, g[high] + cost[e], down)
        if g[low] < INF:
            _offer(state, high, g[low] + cost[e], up)


@njit(cache=True)
def _edge_removed(state, e):
    to, parent = state[1], state[8]
    low, high = to[2 * e], to[2 * e + 1]
    if parent[low] == 2 * e:  # low was reached from high through this edge
        _update(state, low)
    if parent[high] == 2 * e + 1:
        _update(state, high)


@njit(cache=True)
def _best_goal(g, rhs, goals):
    best, which = INF, -1
    for s in goals:
        if g[s] == rhs[s] and g[s] < best:
            best, which = g[s], s
    return which


@njit(cache=True)
def _compute(state, goals, is_goal, bound):
    """Expand until a consistent goal is at most the top key, or the top key reaches
    ``bound``. Returns (goal vertex or -1, vertices expanded)."""
    head, to, following, cost, alive = state[0], state[1], state[2], state[3], state[4]
    g, rhs, parent, k1, k2, heap, size = (
        state[5],
        state[6],
        state[8],
        state[9],
        state[10],
        state[12],
        state[13],
    )
    expanded = 0
    goal = _best_goal(g, rhs, goals)
    while True:
        if size[0] == 0:
            break
        u = heap[0]
        if goal >= 0:
            # The goal's key (g, g) is at most the top key. First components within rounding
            # of each other count as a tie: where the heuristic is exact along an edge into
            # the goal, f of its predecessor equals g of the goal up to an ulp, and the
            # predecessor (second component smaller) must be expanded first.
            gv = g[goal]
            if gv < k1[u] - TIE * (1.0 + gv) or (
                abs(gv - k1[u]) <= TIE * (1.0 + gv) and gv <= k2[u]
            ):
                break
        if k1[u] >= bound:
            return -1, expanded  # a consistent goal below the bound would have stopped us
        expanded += 1
        if g[u] > rhs[u]:
            g[u] = rhs[u]
            _queue_set(state, u)
            h = head[u]
            while h != -1:
                if alive[h // 2]:
                    _offer(state, to[h], g[u] + cost[h // 2], h)
                h = following[h]
        else:
            g[u] = INF
            _update(state, u)
            h = head[u]
            while h != -1:
                v = to[h]
                if parent[v] == h:
                    _update(state, v)
                h = following[h]
        # A goal can turn consistent without being expanded (a neighbour's update may
        # restore its rhs to its g): look at the goals after every expansion (at most a few
        # dozen).
        goal = _best_goal(g, rhs, goals)
    if goal >= 0 and g[goal] < bound:
        return goal, expanded
    return -1, expanded
