"""The incremental search (LPA*) returns what a fresh search returns, after any changes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hsplan.planning.engine.graph import Roadmap
from hsplan.planning.engine.lpastar import IncrementalSearch


class Scenario:
    """A growing random geometric graph, searched both incrementally and afresh."""

    def __init__(self, rng: np.random.Generator, points: int = 1500) -> None:
        self.rng = rng
        self.points = rng.uniform(0, 1, (points, 2))
        self.graph = Roadmap()
        self.search = IncrementalSearch(self.graph)
        self.n = 0
        self.goals: list[int] = []

    def h(self, vertices: np.ndarray) -> np.ndarray:
        if not self.goals:
            return np.zeros(len(vertices))
        p = self.points[vertices]
        return np.min([np.linalg.norm(p - self.points[g], axis=1) for g in self.goals], axis=0)

    def add(self, count: int) -> None:
        first = self.n
        self.graph.add_vertices(count)
        self.search.add_vertices(self.h(np.arange(first, first + count)))
        self.n += count
        high, low = [], []
        for v in range(max(first, 1), self.n):
            near = np.argsort(np.linalg.norm(self.points[:v] - self.points[v], axis=1))[:6]
            high += [v] * len(near)
            low += near.tolist()
        if high:
            high_a, low_a = np.array(high), np.array(low)
            cost = np.linalg.norm(self.points[high_a] - self.points[low_a], axis=1)
            self.search.edges_added(self.graph.connect(high_a, low_a, cost))

    def set_goals(self, goals: list[int]) -> None:
        self.goals = goals
        self.search.set_goals(np.array(goals), self.h(np.arange(self.n)))

    def remove(self, edge: int) -> None:
        self.graph.remove_edge(edge)
        self.search.edge_removed(edge)

    def fresh(self, bound: float) -> tuple[list[int], list[int], float] | None:
        mask = np.zeros(self.n, dtype=bool)
        mask[self.goals] = True
        return self.graph.shortest_path(0, mask, self.h(np.arange(self.n)), bound)


def _check(
    scenario: Scenario, bound: float, where: str
) -> tuple[list[int], list[int], float] | None:
    got = scenario.search.shortest_path(bound)
    expected = scenario.fresh(bound)
    if expected is None:
        assert got is None, f"{where}: LPA* found {got} where a fresh A* finds nothing"
        return None
    assert got is not None, f"{where}: LPA* found nothing, a fresh A* costs {expected[2]}"
    vertices, path_edges, cost = got
    assert cost == pytest.approx(expected[2], rel=1e-12), f"{where}: {cost} != {expected[2]}"
    assert vertices[0] == 0 and vertices[-1] in scenario.goals, f"{where}: wrong ends"
    assert [scenario.graph.endpoints(e) for e in path_edges] == [
        (min(a, b), max(a, b)) for a, b in itertools.pairwise(vertices)
    ], f"{where}: edges do not follow the vertices"
    length = sum(
        float(np.linalg.norm(scenario.points[a] - scenario.points[b]))
        for a, b in itertools.pairwise(vertices)
    )
    assert length == pytest.approx(cost, rel=1e-9), f"{where}: path length != reported cost"
    return got


@pytest.mark.parametrize("seed", range(6))
def test_same_cost_as_fresh_search_under_removals_and_growth(seed: int) -> None:
    rng = np.random.default_rng(seed)
    scenario = Scenario(rng)
    scenario.add(1)
    scenario.add(200)
    scenario.set_goals([int(rng.integers(100, 200))])
    best = np.inf
    for step in range(60):
        where = f"seed {seed} step {step}"
        found = _check(scenario, best, where)
        if found is not None:
            # Remove one to three edges of the path, as the lazy search does.
            for e in rng.choice(found[1], size=min(len(found[1]), int(rng.integers(1, 4)))):
                scenario.remove(int(e))
        if step % 7 == 6 and scenario.n < len(scenario.points) - 40:
            scenario.add(int(rng.integers(1, 40)))
        if step % 13 == 12:  # another goal: the heuristic changes, the search restarts
            scenario.set_goals([*scenario.goals, int(rng.integers(1, scenario.n))])
        if step % 11 == 10 and found is not None:
            best = found[2] * 1.05  # a bound, as after a first solution
        if step % 17 == 16:
            best = np.inf


def test_bound_prunes_and_a_later_query_still_answers() -> None:
    rng = np.random.default_rng(4)
    scenario = Scenario(rng)
    scenario.add(1)
    scenario.add(300)
    scenario.set_goals([250])
    found = _check(scenario, np.inf, "unbounded")
    assert found is not None
    assert scenario.search.shortest_path(found[2]) is None, "a bound equal to the cost must prune"
    assert _check(scenario, found[2] * 1.001, "bound above the cost") is not None


def test_unreachable_goal_and_start_as_goal() -> None:
    graph = Roadmap()
    search = IncrementalSearch(graph)
    graph.add_vertices(3)
    search.add_vertices(np.zeros(3))
    search.edges_added(graph.connect(np.array([1]), np.array([0]), np.array([1.0])))
    search.set_goals(np.array([2]), np.zeros(3))
    assert search.shortest_path() is None
    search.set_goals(np.array([0]), np.zeros(3))
    assert search.shortest_path() == ([0], [], 0.0)


def test_a_goal_made_consistent_by_a_neighbour_is_found() -> None:
    """Found in review: a goal can turn consistent while a neighbour is expanded, without
    being expanded itself; the search must still return it, as a fresh A* does."""
    graph = Roadmap()
    graph.add_vertices(4)
    search = IncrementalSearch(graph)
    search.add_vertices(np.zeros(4))
    # Edges (high, low): 0-1 cost 1, 1-3 cost 4, 0-2 cost 1; the goal is 3.
    search.edges_added(
        graph.connect(np.array([1, 3, 2]), np.array([0, 1, 0]), np.ones(3) * [1, 4, 1])
    )
    search.set_goals(np.array([3]), np.zeros(4))
    assert search.shortest_path() == ([0, 1, 3], [0, 1], 5.0)
    search.edges_added(graph.connect(np.array([3]), np.array([2]), np.array([1.0])))
    graph.remove_edge(2)
    search.edge_removed(2)
    fresh = graph.shortest_path(0, np.array([False, False, False, True]), np.zeros(4))
    assert search.shortest_path() == fresh == ([0, 1, 3], [0, 1], 5.0)
