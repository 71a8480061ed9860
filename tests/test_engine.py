"""The LazyPRM* engine on a 2D point robot among boxes, where the answer is known."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hsplan.planning.graph import DisjointSets, Roadmap
from hsplan.planning.lazyprm import LazyPRMStar
from hsplan.planning.parts import KNearestConnector, SingleGoal, UniformSampler, k_for
from hsplan.planning.result import Budget
from hsplan.robot.metric import edge_points
from hsplan.world.collision import CheckStats

WEIGHTS = np.ones(2)
WRAPS = np.zeros(2, dtype=bool)
START = np.array([0.1, 0.1])
GOAL = np.array([0.9, 0.1])
# A wall from the floor to y = 0.6 between start and goal: the shortest path climbs over it.
WALL = (np.array([0.45, 0.0]), np.array([0.55, 0.6]))
OPTIMUM = 2 * np.hypot(0.35, 0.5) + 0.1


class PointChecker:
    """A point in the unit square; boxes (lo, hi) are obstacles."""

    def __init__(self, boxes: list[tuple[np.ndarray, np.ndarray]]) -> None:
        self.boxes = boxes
        self.stats = CheckStats()

    def are_free(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        self.stats.states += len(qs)
        free = np.all((qs >= 0.0) & (qs <= 1.0), axis=1)
        for lo, hi in self.boxes:
            free &= ~np.all((qs >= lo) & (qs <= hi), axis=1)
        return free


def _engine(checker: PointChecker, batch: int = 16) -> LazyPRMStar:
    return LazyPRMStar(
        checker,
        START,
        WEIGHTS,
        WRAPS,
        UniformSampler(np.zeros(2), np.ones(2), WRAPS),
        KNearestConnector(WEIGHTS, WRAPS, k_rrg=2 * np.e),
        SingleGoal(GOAL),
        resolution=0.005,
        batch=batch,
    )


def _path_is_free(
    path: np.ndarray, boxes: list[tuple[np.ndarray, np.ndarray]], margin: float
) -> bool:
    """No segment enters a box deeper than ``margin``: edges are checked at discrete steps,
    so a segment may clip a corner by less than the verification step (0.005 / 4 here)."""
    eroded = PointChecker([(lo + margin, hi - margin) for lo, hi in boxes])
    return all(
        eroded.are_free(edge_points(a, b, 1e-5, WEIGHTS, WRAPS)).all()
        for a, b in itertools.pairwise(path)
    )


def test_straight_line_without_obstacles() -> None:
    outcome = _engine(PointChecker([])).run(Budget(max_samples=200), np.random.default_rng(0))
    assert outcome.path is not None
    assert outcome.cost == pytest.approx(0.8, rel=0.05)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_converges_to_the_known_shortest_path(seed: int) -> None:
    checker = PointChecker([WALL])
    costs = []
    for samples in (300, 3000):
        outcome = _engine(checker).run(Budget(max_samples=samples), np.random.default_rng(seed))
        assert outcome.path is not None, f"seed {seed}: no path with {samples} samples"
        assert np.allclose(outcome.path[0], START) and np.allclose(outcome.path[-1], GOAL)
        assert _path_is_free(outcome.path, [WALL], 0.005 / 4), f"seed {seed}: path crosses the wall"
        assert outcome.cost >= OPTIMUM - 1e-9
        costs.append(outcome.cost)
    assert costs[1] <= costs[0] + 1e-12
    assert costs[1] == pytest.approx(OPTIMUM, rel=0.05), f"seed {seed}: {costs[1]} vs {OPTIMUM}"


def test_invalid_edges_are_removed_and_trace_improves() -> None:
    outcome = _engine(PointChecker([WALL])).run(Budget(max_samples=2000), np.random.default_rng(5))
    assert outcome.counters.invalid_edges > 0, "the straight start-goal edges must be found invalid"
    costs = [p.cost for p in outcome.trace]
    assert costs == sorted(costs, reverse=True) and len(set(costs)) == len(costs)
    assert outcome.counters.edge_checks < outcome.counters.edges / 10, (
        "edges must be checked lazily"
    )


def test_no_path_when_goal_is_walled_in() -> None:
    box = [
        (np.array([0.8, 0.0]), np.array([1.0, 0.05])),
        (np.array([0.8, 0.15]), np.array([1.0, 0.2])),
        (np.array([0.75, 0.0]), np.array([0.85, 0.2])),
    ]
    outcome = _engine(PointChecker(box)).run(Budget(max_samples=1000), np.random.default_rng(0))
    assert outcome.path is None and outcome.cost is None and outcome.initial_time is None


def test_same_seed_same_result() -> None:
    runs = [
        _engine(PointChecker([WALL])).run(Budget(max_samples=800), np.random.default_rng(9))
        for _ in range(2)
    ]
    assert runs[0].path is not None and runs[1].path is not None
    assert np.array_equal(runs[0].path, runs[1].path)
    assert runs[0].cost == runs[1].cost


def test_roadmap_and_sets() -> None:
    graph = Roadmap()
    for _ in range(4):
        graph.add_vertex()
    assert graph.add_edge(0, 1, 1.0) and graph.add_edge(1, 2, 1.0) and graph.add_edge(0, 2, 5.0)
    assert not graph.add_edge(1, 0, 1.0) and not graph.add_edge(3, 3, 0.0)
    h = [0.0] * 4
    assert graph.shortest_path(0, {2}, h) == ([0, 1, 2], 2.0)
    graph.remove_edge(1, 2)
    assert graph.shortest_path(0, {2}, h) == ([0, 2], 5.0)
    assert graph.shortest_path(0, {2}, h, bound=4.0) is None
    assert graph.shortest_path(0, {3}, h) is None
    sets = DisjointSets()
    for _ in range(4):
        sets.add()
    sets.union(0, 1)
    sets.union(2, 1)
    assert sets.find(2) == sets.find(0) != sets.find(3)


def test_k_grows_logarithmically() -> None:
    assert k_for(1, 2 * np.e) == 4
    assert k_for(1000, 1.5 * np.e + np.e / 10) == int(
        np.ceil((1.5 * np.e + np.e / 10) * np.log(1001))
    )
