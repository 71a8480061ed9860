"""The lazy roadmap: vertices, edges with cached validity, and A* search."""

from __future__ import annotations

from functools import cache

import numpy as np
from numba import njit


@cache
def warm_up() -> None:
    """Compile (or load from numba's cache) the roadmap's kernels, once per process.

    The engine calls this before its clock starts, so that a budget measures planning only.
    """
    graph = Roadmap()
    graph.add_vertices(3)
    graph.connect(np.array([1, 2]), np.array([0, 1]), np.array([1.0, 1.0]))
    graph.shortest_path(0, np.array([False, False, True]), np.zeros(3))
    sets = Components()
    sets.add(3)
    sets.union_edges(np.array([1]), np.array([0]))
    sets.find(1)


class Roadmap:
    """An undirected graph whose edges are assumed free until checked (LazyPRM).

    Stored as a forward star in flat arrays, so that growing it and searching it are compiled
    loops: edge ``e`` has half-edges ``2e`` (from its higher to its lower vertex) and ``2e + 1``
    (back); ``head[v]`` is v's latest half-edge and ``following[h]`` the one added before it.
    A removed edge stays in the arrays, marked dead.
    """

    def __init__(self) -> None:
        self._head = np.zeros(0, dtype=np.int64)
        self._to = np.zeros(0, dtype=np.int64)
        self._following = np.zeros(0, dtype=np.int64)
        self._cost = np.zeros(0)
        self._alive = np.zeros(0, dtype=bool)
        self._checked = np.zeros(0, dtype=bool)  #: known valid
        self._fine = np.zeros(0, dtype=bool)  #: confirmed at the verification resolution too
        self._edges = 0  #: edges ever added (dead ones included)
        self.edge_count = 0  #: live edges
        self.expansions = 0  #: vertices expanded by shortest_path, over the roadmap's life

    def add_vertices(self, count: int) -> None:
        self._head = np.concatenate([self._head, np.full(count, -1, dtype=np.int64)])

    def connect(self, high: np.ndarray, low: np.ndarray, costs: np.ndarray) -> np.ndarray:
        """Add unchecked edges (high[i], low[i]) with their costs; returns their edge ids.

        Each pair must be new to the graph and appear once (LazyPRM* adds edges from vertices
        that have just been added).
        """
        count = len(high)
        needed = self._edges + count
        if needed > len(self._cost):
            # A quarter spare: a recalled roadmap's edges arrive in one call, and the start's
            # and goals' next would otherwise copy them all again.
            capacity = max(needed + needed // 4, 2 * len(self._cost), 1024)
            self._to = _grown(self._to, 2 * capacity)
            self._following = _grown(self._following, 2 * capacity)
            self._cost = _grown(self._cost, capacity)
            self._alive = _grown(self._alive, capacity)
            self._checked = _grown(self._checked, capacity)
            self._fine = _grown(self._fine, capacity)
        ids = np.arange(self._edges, needed)
        self._cost[ids] = costs
        self._alive[ids] = True  # slots past self._edges were never used: unchecked already
        _link(self._head, self._to, self._following, self._edges, high, low)
        self._edges = needed
        self.edge_count += count
        return ids

    def endpoints(self, edge: int) -> tuple[int, int]:
        """The edge's lower and higher vertex."""
        return int(self._to[2 * edge]), int(self._to[2 * edge + 1])

    def remove_edge(self, edge: int) -> None:
        if self._alive[edge]:
            self._alive[edge] = False
            self.edge_count -= 1

    def is_checked(self, edge: int) -> bool:
        return bool(self._checked[edge])

    def mark_valid(self, edge: int) -> None:
        self._checked[edge] = True

    def mark_valid_many(self, edges: np.ndarray) -> None:
        self._checked[np.asarray(edges, dtype=np.int64)] = True

    def is_fine(self, edge: int) -> bool:
        return bool(self._fine[edge])

    def mark_fine(self, edge: int) -> None:
        self._fine[edge] = True

    def mark_fine_many(self, edges: np.ndarray) -> None:
        self._fine[np.asarray(edges, dtype=np.int64)] = True

    def costs(self, edges: np.ndarray) -> np.ndarray:
        """The edges' costs as the search sees them."""
        return self._cost[np.asarray(edges, dtype=np.int64)].copy()

    def set_costs(self, edges: np.ndarray, costs: np.ndarray) -> None:
        """New costs of existing edges (a search over the roadmap must be told)."""
        self._cost[np.asarray(edges, dtype=np.int64)] = costs

    def edge_table(
        self,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every edge ever added: its lower and higher vertex, whether it is alive (removed
        edges are dead), known valid, confirmed at the verification resolution, and its cost."""
        n = self._edges
        return (
            self._to[0 : 2 * n : 2].copy(),
            self._to[1 : 2 * n : 2].copy(),
            self._alive[:n].copy(),
            self._checked[:n].copy(),
            self._fine[:n] & self._checked[:n],
            self._cost[:n].copy(),
        )

    def incident(self, v: int) -> list[int]:
        """The live edges of v."""
        out = []
        h = int(self._head[v])
        while h != -1:
            if self._alive[h // 2]:
                out.append(h // 2)
            h = int(self._following[h])
        return out

    def neighbours(self, v: int) -> dict[int, float]:
        """Live neighbours of v and the costs of their edges."""
        out = {}
        h = int(self._head[v])
        while h != -1:
            if self._alive[h // 2]:
                out[int(self._to[h])] = float(self._cost[h // 2])
            h = int(self._following[h])
        return out

    def shortest_path(
        self, start: int, goals: np.ndarray, heuristic: np.ndarray, bound: float = np.inf
    ) -> tuple[list[int], list[int], float] | None:
        """A* from ``start`` to the nearest goal over live edges: (vertices, edges, cost).

        ``goals`` is a boolean mask over vertices. ``heuristic`` must be consistent
        (``h[u] <= cost(u, v) + h[v]`` on every edge, as the metric distance to the nearest goal
        is), because closed vertices are never reopened. Paths costing ``bound`` or more are
        pruned (the caller's best solution so far). None if no goal is reachable below
        ``bound``.
        """
        vertices, edges, cost, expanded = _astar(
            self._head,
            self._to,
            self._following,
            self._cost,
            self._alive,
            np.asarray(heuristic, dtype=float),
            np.asarray(goals, dtype=bool),
            start,
            bound,
        )
        self.expansions += int(expanded)
        if len(vertices) == 0:
            return None
        return vertices.tolist(), edges.tolist(), float(cost)


def _grown(array: np.ndarray, size: int) -> np.ndarray:
    out = np.zeros(size, dtype=array.dtype)
    out[: len(array)] = array
    return out


@njit(cache=True)
def _link(
    head: np.ndarray,
    to: np.ndarray,
    following: np.ndarray,
    first: int,
    high: np.ndarray,
    low: np.ndarray,
) -> None:
    for i in range(len(high)):
        down, up = 2 * (first + i), 2 * (first + i) + 1
        to[down], following[down], head[high[i]] = low[i], head[high[i]], down
        to[up], following[up], head[low[i]] = high[i], head[low[i]], up


@njit(cache=True)
def _astar(
    head: np.ndarray,
    to: np.ndarray,
    following: np.ndarray,
    cost: np.ndarray,
    alive: np.ndarray,
    heuristic: np.ndarray,
    goals: np.ndarray,
    start: int,
    bound: float,
) -> tuple[np.ndarray, np.ndarray, float, int]:
    """A* with an indexed binary heap (decrease-key), keyed by (f, vertex); also returns the
    number of vertices expanded."""
    n = len(head)
    g = np.full(n, np.inf)
    via = np.full(n, -1, np.int64)  # the half-edge a vertex was reached by
    closed = np.zeros(n, np.bool_)
    heap = np.empty(n, np.int64)
    key = np.empty(n)
    where = np.full(n, -1, np.int64)  # position in the heap, -1 if not in it
    expanded = 0
    g[start] = 0.0
    key[start] = heuristic[start]
    heap[0], where[start], size = start, 0, 1
    while size > 0:
        u = heap[0]
        size -= 1
        where[u] = -1
        if size > 0:
            heap[0] = heap[size]
            where[heap[0]] = 0
            _sift_down(heap, key, where, 0, size)
        if key[u] >= bound:
            break
        if goals[u]:
            vertices, edges = path_to(to, via, u, start)
            return vertices, edges, g[u], expanded
        closed[u] = True
        expanded += 1
        h = head[u]
        while h != -1:
            v = to[h]
            if alive[h // 2] and not closed[v]:
                new = g[u] + cost[h // 2]
                if new < g[v]:
                    g[v] = new
                    via[v] = h
                    key[v] = new + heuristic[v]
                    if where[v] == -1:
                        heap[size], where[v] = v, size
                        size += 1
                    _sift_up(heap, key, where, where[v])
            h = following[h]
    return np.empty(0, np.int64), np.empty(0, np.int64), np.inf, expanded


@njit(cache=True)
def path_to(
    to: np.ndarray, via: np.ndarray, goal: int, start: int
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and edges from ``start`` to ``goal`` following ``via`` (the half-edge each
    vertex was reached by) back from the goal; empty arrays if the chain does not lead there."""
    count = 1
    v = goal
    while v != start:
        if via[v] == -1 or count > len(via):
            return np.empty(0, np.int64), np.empty(0, np.int64)
        v = to[via[v] ^ 1]
        count += 1
    vertices = np.empty(count, np.int64)
    edges = np.empty(count - 1, np.int64)
    v = goal
    for i in range(count - 1, 0, -1):
        vertices[i] = v
        edges[i - 1] = via[v] // 2
        v = to[via[v] ^ 1]
    vertices[0] = v
    return vertices, edges


@njit(cache=True)
def _before(key: np.ndarray, a: int, b: int) -> bool:
    return key[a] < key[b] or (key[a] == key[b] and a < b)


@njit(cache=True)
def _sift_up(heap: np.ndarray, key: np.ndarray, where: np.ndarray, pos: int) -> None:
    v = heap[pos]
    while pos > 0:
        parent = (pos - 1) // 2
        if not _before(key, v, heap[parent]):
            break
        heap[pos] = heap[parent]
        where[heap[pos]] = pos
        pos = parent
    heap[pos], where[v] = v, pos


@njit(cache=True)
def _sift_down(heap: np.ndarray, key: np.ndarray, where: np.ndarray, pos: int, size: int) -> None:
    v = heap[pos]
    while True:
        child = 2 * pos + 1
        if child >= size:
            break
        if child + 1 < size and _before(key, heap[child + 1], heap[child]):
            child += 1
        if not _before(key, heap[child], v):
            break
        heap[pos] = heap[child]
        where[heap[pos]] = pos
        pos = child
    heap[pos], where[v] = v, pos


class Components:
    """Connected components of a growing graph (union-find, compiled).

    A component is named by its smallest vertex. Edge removals are not undone: the
    connectivity it reports is optimistic, which is what a lazy planner wants before it
    searches.
    """

    def __init__(self) -> None:
        self._parent = np.zeros(1024, dtype=np.int64)
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def add(self, count: int = 1) -> None:
        """Append ``count`` isolated vertices."""
        needed = self._size + count
        if needed > len(self._parent):
            self._parent = _grown(self._parent, max(needed, 2 * len(self._parent)))
        self._parent[self._size : needed] = np.arange(self._size, needed)
        self._size = needed

    def find(self, v: int) -> int:
        """The smallest vertex of v's component."""
        return int(_find(self._parent, v))

    def union_edges(self, us: np.ndarray, vs: np.ndarray) -> None:
        """Merge the components that the edges (us[i], vs[i]) join."""
        _union_edges(self._parent, np.asarray(us, dtype=np.int64), np.asarray(vs, dtype=np.int64))

    @property
    def labels(self) -> np.ndarray:
        """Every vertex's component, as its smallest vertex (n,)."""
        return np.array([self.find(v) for v in range(self._size)], dtype=np.int64)


@njit(cache=True)
def _find(parent: np.ndarray, v: int) -> int:
    while parent[v] != v:  # path halving
        parent[v] = parent[parent[v]]
        v = parent[v]
    return v


@njit(cache=True)
def _union_edges(parent: np.ndarray, us: np.ndarray, vs: np.ndarray) -> None:
    for e in range(len(us)):
        ru, rv = _find(parent, us[e]), _find(parent, vs[e])
        if ru != rv:  # the larger root joins the smaller, so a root is its smallest vertex
            parent[max(ru, rv)] = min(ru, rv)
