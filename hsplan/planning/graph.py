"""The lazy roadmap: vertices, edges with cached validity, and A* search."""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np


class Roadmap:
    """An undirected graph whose edges are assumed free until checked (LazyPRM)."""

    def __init__(self) -> None:
        self.adjacency: list[dict[int, float]] = []
        self.checked: set[tuple[int, int]] = set()  #: edges known valid
        self.edge_count = 0

    def add_vertex(self) -> int:
        self.adjacency.append({})
        return len(self.adjacency) - 1

    def add_edge(self, u: int, v: int, cost: float) -> bool:
        """Add an unchecked edge; False if it exists already or is a self-loop."""
        if u == v or v in self.adjacency[u]:
            return False
        self.adjacency[u][v] = cost
        self.adjacency[v][u] = cost
        self.edge_count += 1
        return True

    def remove_edge(self, u: int, v: int) -> None:
        if self.adjacency[u].pop(v, None) is not None:
            del self.adjacency[v][u]
            self.edge_count -= 1

    def is_checked(self, u: int, v: int) -> bool:
        return (min(u, v), max(u, v)) in self.checked

    def mark_valid(self, u: int, v: int) -> None:
        self.checked.add((min(u, v), max(u, v)))

    def shortest_path(
        self, start: int, goals: set[int], heuristic: Sequence[float], bound: float = np.inf
    ) -> tuple[list[int], float] | None:
        """A* from ``start`` to the nearest of ``goals``; None if none is reachable below bound.

        ``heuristic[v]`` must not overestimate the cost from v to the nearest goal; paths
        costing ``bound`` or more are pruned (the caller's best solution so far).
        """
        h = heuristic
        g: dict[int, float] = {start: 0.0}
        parent: dict[int, int] = {start: -1}
        heap = [(h[start], 0.0, start)]
        closed: set[int] = set()
        adjacency = self.adjacency
        while heap:
            f, cost, u = heapq.heappop(heap)
            if u in closed:
                continue
            if f >= bound:
                return None
            if u in goals:
                path = [u]
                while parent[path[-1]] != -1:
                    path.append(parent[path[-1]])
                return path[::-1], cost
            closed.add(u)
            for v, w in adjacency[u].items():
                new = cost + w
                if new < g.get(v, np.inf) and v not in closed:
                    g[v] = new
                    parent[v] = u
                    heapq.heappush(heap, (new + h[v], new, v))
        return None


class DisjointSets:
    """Union-find over vertex indices. Edge removals are not undone: connectivity it reports
    is optimistic, which is what a lazy planner wants before it searches."""

    def __init__(self) -> None:
        self.parent: list[int] = []

    def add(self) -> None:
        self.parent.append(len(self.parent))

    def find(self, v: int) -> int:
        parent = self.parent
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    def union(self, u: int, v: int) -> None:
        ru, rv = self.find(u), self.find(v)
        if ru != rv:
            self.parent[max(ru, rv)] = min(ru, rv)
