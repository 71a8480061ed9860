"""The LazyPRM* engine on a 2D point robot among boxes, where the answer is known."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from hsplan.planning.engine import lazyprm
from hsplan.planning.engine.graph import Components, Roadmap
from hsplan.planning.engine.lazyprm import LazyPRMStar, RoadmapMemory
from hsplan.planning.engine.parts import KNearestConnector, SingleGoal, UniformSampler, k_for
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


def _engine(
    checker: PointChecker,
    batch: int = 16,
    max_edge: float | None = None,
    search: str = "incremental",
) -> LazyPRMStar:
    return LazyPRMStar(
        checker,
        START,
        WEIGHTS,
        WRAPS,
        UniformSampler(np.zeros(2), np.ones(2), WRAPS),
        KNearestConnector(WEIGHTS, WRAPS, k_rrg=2 * np.e, max_edge=max_edge),
        SingleGoal(GOAL),
        resolution=0.005,
        batch=batch,
        search=search,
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


def test_roadmap_search_and_removal() -> None:
    graph = Roadmap()
    graph.add_vertices(4)
    ids = graph.connect(np.array([1, 2, 2]), np.array([0, 0, 1]), np.array([1.0, 5, 1]))
    assert graph.edge_count == 3 and ids.tolist() == [0, 1, 2]
    assert graph.neighbours(0) == {1: 1.0, 2: 5.0} and graph.neighbours(2) == {0: 5.0, 1: 1.0}
    assert graph.endpoints(2) == (1, 2)
    h = np.zeros(4)
    goal = np.array([False, False, True, False])
    assert graph.shortest_path(0, goal, h) == ([0, 1, 2], [0, 2], 2.0)
    graph.remove_edge(2)
    assert graph.edge_count == 2 and graph.neighbours(1) == {0: 1.0}
    assert graph.shortest_path(0, goal, h) == ([0, 2], [1], 5.0)
    assert graph.shortest_path(0, goal, h, bound=4.0) is None
    assert graph.shortest_path(0, np.array([False, False, False, True]), h) is None
    assert graph.shortest_path(2, np.array([False, False, True, False]), h) == ([2], [], 0.0)


def test_astar_matches_dijkstra_on_random_graphs() -> None:
    """A* under a consistent heuristic finds scipy's shortest-path cost, around dead edges."""
    rng = np.random.default_rng(5)
    for trial in range(5):
        n = 200
        points = rng.uniform(0, 1, (n, 2))
        graph = Roadmap()
        graph.add_vertices(n)
        high, low = [], []
        for v in range(1, n):
            near = np.argsort(np.linalg.norm(points[:v] - points[v], axis=1))[:6]
            high += [v] * len(near)
            low += near.tolist()
        high_a, low_a = np.array(high), np.array(low)
        costs = np.linalg.norm(points[high_a] - points[low_a], axis=1)
        ids = graph.connect(high_a, low_a, costs)
        dead = rng.random(len(ids)) < 0.2
        for e in ids[dead]:
            graph.remove_edge(int(e))
        target = int(np.argmax(np.linalg.norm(points - points[0], axis=1)))
        live = ~dead
        matrix = coo_matrix((costs[live], (high_a[live], low_a[live])), shape=(n, n))
        expected = dijkstra(matrix, directed=False, indices=0)[target]
        goals = np.zeros(n, dtype=bool)
        goals[target] = True
        found = graph.shortest_path(0, goals, np.linalg.norm(points - points[target], axis=1))
        if not np.isfinite(expected):
            assert found is None, f"trial {trial}: a path where there is none"
            continue
        assert found is not None, f"trial {trial}: no path found"
        vertices, edges, cost = found
        assert np.isclose(cost, expected), f"trial {trial}: {cost} != {expected}"
        assert vertices[0] == 0 and vertices[-1] == target
        assert [graph.endpoints(e) for e in edges] == [
            (min(a, b), max(a, b)) for a, b in itertools.pairwise(vertices)
        ]


def test_components_match_connected_components() -> None:
    """Batched merging gives the components of all edges so far, labelled by their minimum."""
    rng = np.random.default_rng(3)
    sets = Components()
    us_all, vs_all = np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    for _ in range(30):
        sets.add(int(rng.integers(1, 60)))
        n = len(sets)
        us, vs = rng.integers(0, n, 25), rng.integers(0, n, 25)
        sets.union_edges(us, vs)
        us_all, vs_all = np.concatenate([us_all, us]), np.concatenate([vs_all, vs])
        graph = coo_matrix((np.ones(len(us_all)), (us_all, vs_all)), shape=(n, n))
        _, component = connected_components(graph, directed=False)
        smallest = np.full(n, n)
        np.minimum.at(smallest, component, np.arange(n))
        assert np.array_equal(sets.labels, smallest[component])
    assert sets.find(0) == 0


def test_k_grows_logarithmically() -> None:
    assert k_for(1, 2 * np.e) == 4
    assert k_for(1000, 1.5 * np.e + np.e / 10) == int(
        np.ceil((1.5 * np.e + np.e / 10) * np.log(1001))
    )


@pytest.mark.parametrize("max_edge", [0.05, 0.2])
def test_max_edge_never_connects_a_longer_edge(max_edge: float) -> None:
    engine = _engine(PointChecker([WALL]), max_edge=max_edge)
    outcome = engine.run(Budget(max_samples=1500), np.random.default_rng(1))
    roadmap = engine.roadmap
    lengths = roadmap._cost[: roadmap._edges]
    assert len(lengths) > 0 and lengths.max() <= max_edge, f"an edge of {lengths.max()}"
    if max_edge >= 0.2:
        assert outcome.path is not None, "bounded edges still find a way over the wall"


@pytest.mark.parametrize("search", ["incremental", "astar"])
def test_both_searches_converge_and_repeat(search: str) -> None:
    runs = [
        _engine(PointChecker([WALL]), search=search).run(
            Budget(max_samples=3000), np.random.default_rng(2)
        )
        for _ in range(2)
    ]
    assert runs[0].path is not None and runs[1].path is not None
    assert np.array_equal(runs[0].path, runs[1].path)
    assert runs[0].cost == runs[1].cost
    assert runs[0].cost == pytest.approx(OPTIMUM, rel=0.05), f"{search}: {runs[0].cost}"


class _DrawnGoals:
    """Goals along y = 0.1 right of the wall, one drawn now and then (a multi-goal source)."""

    probability = 0.05

    def __init__(self) -> None:
        self.drawn = 0

    def initial(self, rng: np.random.Generator) -> list[np.ndarray]:
        return [GOAL]

    def draw(self, rng: np.random.Generator) -> np.ndarray | None:
        if self.drawn >= 12:
            return None
        self.drawn += 1
        return np.array([rng.uniform(0.6, 1.0), rng.uniform(0.0, 0.3)])


@pytest.mark.parametrize("search", ["incremental", "astar"])
def test_kept_heuristic_is_the_distance_to_the_nearest_goal(search: str) -> None:
    checker = PointChecker([WALL])
    engine = LazyPRMStar(
        checker,
        START,
        WEIGHTS,
        WRAPS,
        UniformSampler(np.zeros(2), np.ones(2), WRAPS),
        KNearestConnector(WEIGHTS, WRAPS, k_rrg=2 * np.e),
        _DrawnGoals(),
        resolution=0.005,
        batch=16,
        search=search,
    )
    outcome = engine.run(Budget(max_samples=800), np.random.default_rng(4))
    assert outcome.path is not None and engine.counters.goals > 5
    goals = engine.states[engine.goal_ids]
    expected = np.linalg.norm(engine.states[:, None] - goals[None], axis=2).min(axis=1)
    np.testing.assert_allclose(engine._h.view()[:, 0], expected, rtol=0, atol=1e-12)
    if search == "incremental":
        np.testing.assert_allclose(engine.lpa.h[: len(expected)], expected, rtol=0, atol=1e-12)


def _hub_memory() -> RoadmapMemory:
    """A recalled roadmap whose vertex ``hub`` (0.3, 0.3) has ten unchecked edges through the
    wall to a column of vertices beyond it, and one way over the wall (three edges)."""
    column = [np.array([0.7, 0.05 + 0.05 * i]) for i in range(10)]
    states = np.array([[0.3, 0.3], [0.3, 0.75], [0.7, 0.75], *column])
    pairs = [(0, 1), (1, 2), (2, 3)] + [(0, 3 + i) for i in range(10)]
    edges = np.array(pairs, dtype=np.int64)
    costs = np.linalg.norm(states[edges[:, 0]] - states[edges[:, 1]], axis=1)
    unchecked = np.zeros(len(edges), dtype=bool)
    return RoadmapMemory(states, edges, costs, unchecked, unchecked.copy())


def test_a_warm_run_settles_a_vertex_that_keeps_losing_edges(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Before a warm run's first path, the second edge a recalled vertex loses to a collision
    has all its unchecked edges checked together: one search per lost edge otherwise."""
    searches = {}
    for losses in (2, 10**9):
        monkeypatch.setattr(lazyprm, "SETTLE_LOSSES", losses)
        engine = LazyPRMStar(
            PointChecker([WALL]),
            START,
            WEIGHTS,
            WRAPS,
            UniformSampler(np.zeros(2), np.ones(2), WRAPS),
            KNearestConnector(WEIGHTS, WRAPS, k_rrg=2 * np.e),
            SingleGoal(GOAL),
            resolution=0.005,
            memory=_hub_memory(),
        )
        outcome = engine.run(Budget(first=True, max_samples=10_000), np.random.default_rng(0))
        assert outcome.path is not None and _path_is_free(outcome.path, [WALL], 0.005 / 4)
        assert outcome.counters.samples == 0  # found on the recalled roadmap
        searches[losses] = outcome.counters.searches
    # Without the rule the search meets the hub's wall edges one at a time.
    assert searches[2] + 4 <= searches[10**9]
