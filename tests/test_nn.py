"""Nearest neighbours agree with brute force under the wrapped, weighted metric."""

from __future__ import annotations

import numpy as np
import pytest

from hsplan.planning.engine import kdtree
from hsplan.planning.engine.nn import NearestNeighbors
from hsplan.robot.metric import distance


def _k_best(
    points: np.ndarray, q: np.ndarray, k: int, weights: np.ndarray, wraps: np.ndarray
) -> np.ndarray:
    """The k smallest distances from q, by brute force."""
    return np.sort(distance(points, q, weights, wraps))[:k]


@pytest.mark.parametrize("leafsize", [4, 96])
@pytest.mark.parametrize("buffer", [8, 64, 100000])
def test_matches_brute_force(buffer: int, leafsize: int) -> None:
    rng = np.random.default_rng(0)
    weights = np.array([1.0, 1.0, 0.97, 1.0, 0.9, 0.5, 0.18])
    wraps = np.array([False, False, True, False, False, True, True])
    lower = np.array([-2.5, -2, -np.pi, -2.3, -0.5, -np.pi, -np.pi])
    upper = -lower
    nn = NearestNeighbors(weights, wraps, buffer=buffer, leafsize=leafsize)
    points = np.empty((0, 7))
    for _ in range(12):
        batch = rng.uniform(lower, upper, (37, 7))
        nn.add(batch)
        points = np.vstack([points, batch])
        queries = rng.uniform(lower, upper, (9, 7))
        # Queries near the seam of every wrapping axis.
        queries[:3, wraps] = np.pi - 1e-3
        idx, dist = nn.k_nearest(queries, 15)
        for q, row_i, row_d in zip(queries, idx, dist, strict=True):
            exact = distance(points, q, weights, wraps)
            assert np.allclose(row_d, exact[row_i]), "reported distances are not the metric's"
            best = _k_best(points, q, len(row_i), weights, wraps)
            assert np.allclose(best, row_d), f"buffer {buffer}: not the k nearest"
    assert len(nn) == len(points)


@pytest.mark.parametrize("leafsize", [1, 3, 96])
def test_ties_and_degenerate_points(leafsize: int) -> None:
    """Duplicates (exact ties go to the smaller index) and shared coordinates (empty cuts)."""
    rng = np.random.default_rng(1)
    weights = np.array([1.0, 0.5, 0.2])
    wraps = np.array([False, True, True])
    spread = rng.uniform([-1, -np.pi, -np.pi], [1, np.pi, np.pi], (40, 3))
    duplicates = np.repeat(spread[:5], 6, axis=0)
    shared = spread[5:25].copy()
    shared[:, 0] = 0.25  # one axis with a single value: the cut must slide
    points = np.vstack([spread, duplicates, shared, np.zeros((7, 3))])
    points = points[rng.permutation(len(points))]
    nn = NearestNeighbors(weights, wraps, buffer=50, leafsize=leafsize)
    nn.add(points)
    assert nn.rebuilds == 1 and len(nn) == len(points)
    queries = np.vstack([points[:20], rng.uniform(-np.pi, np.pi, (20, 3))])
    idx, dist = nn.k_nearest(queries, 12)
    for q, row_i, row_d in zip(queries, idx, dist, strict=True):
        assert np.allclose(row_d, _k_best(points, q, 12, weights, wraps)), (
            f"leafsize {leafsize}: not the k nearest"
        )
        assert np.allclose(row_d, distance(points[row_i], q, weights, wraps))
        assert np.all(np.diff(row_d) >= 0), "rows are sorted by distance"
        exact_ties = row_d == row_d[:, None]
        for a, b in zip(*np.nonzero(np.triu(exact_ties, 1)), strict=True):
            assert row_i[a] < row_i[b], "ties are broken by the smaller index"


def test_results_do_not_depend_on_tree_shape() -> None:
    """On a lattice (many exact ties) every leaf size and buffer gives the same answer."""
    rng = np.random.default_rng(2)
    weights = np.ones(5)
    wraps = np.array([True, True, False, True, True])
    points = rng.integers(0, 3, (300, 5)) * (2 * np.pi / 3) - np.pi
    queries = rng.integers(0, 3, (60, 5)) * (2 * np.pi / 3) - np.pi
    answers = []
    for leafsize, buffer in [(1, 7), (3, 50), (100, 100), (8, 100000)]:
        nn = NearestNeighbors(weights, wraps, buffer=buffer, leafsize=leafsize)
        for batch in np.array_split(points, 6):
            nn.add(batch)
        answers.append(nn.k_nearest(queries, 9)[0])
    for other in answers[1:]:
        assert np.array_equal(answers[0], other), "the tree's shape changed an answer"


def test_box_bound_rounding_does_not_hide_a_tie() -> None:
    """Point 0 ties with point 1; a box bound rounded 1 ulp above it must not prune it."""
    period = np.array([1.0, 1.0, np.inf, 1.0, 1.0])
    points = np.array([[0, 1, 2, 1, 2], [1, 2, 0, 1, 0], [0, 2, 2, 0, 2]]) / 3.0
    query = np.array([[2, 0, 1, 1, 1]]) / 3.0
    for leafsize in (1, 100):
        tree = kdtree.build(points, leafsize)
        idx, _ = kdtree.query(tree, 3, np.zeros((0, 5)), period, query, 1)
        assert idx.tolist() == [[0]], f"leafsize {leafsize}"


def test_duplicates_split_between_tree_and_tail() -> None:
    nn = NearestNeighbors(np.ones(7), np.zeros(7, dtype=bool), buffer=4)
    p = np.array([[0.07, 2.7, -2.14, 2.69, -1.13, -0.46, 1.97]])
    nn.add(np.repeat(p, 4, axis=0))  # these four make the tree
    nn.add(np.repeat(p, 3, axis=0))  # these three stay in the tail
    assert nn.k_nearest(np.zeros((1, 7)), 4)[0].tolist() == [[0, 1, 2, 3]]


def test_all_points_coincide() -> None:
    nn = NearestNeighbors(np.ones(2), np.array([False, True]), buffer=4, leafsize=2)
    nn.add(np.full((30, 2), 0.5))
    idx, dist = nn.k_nearest(np.array([[0.5, 0.5], [1.5, 0.5]]), 5)
    assert idx.tolist() == [[0, 1, 2, 3, 4]] * 2
    assert np.allclose(dist, [[0.0] * 5, [1.0] * 5])


def test_fewer_points_than_k() -> None:
    nn = NearestNeighbors(np.ones(2), np.zeros(2, dtype=bool))
    assert nn.k_nearest(np.zeros((1, 2)), 3)[0].shape == (1, 0)
    nn.add(np.array([[1.0, 0.0], [0.0, 2.0]]))
    idx, dist = nn.k_nearest(np.zeros((1, 2)), 5)
    assert idx.tolist() == [[0, 1]] and dist.tolist() == [[1.0, 2.0]]


@pytest.mark.parametrize("radius", [0.3, 1.0, 2.5])
def test_radius_bounded_query_matches_brute_force(radius: float) -> None:
    """k nearest within a radius: the brute-force k nearest, cut at the radius."""
    rng = np.random.default_rng(2)
    weights = np.array([1.0, 1.0, 0.97, 0.5])
    wraps = np.array([False, False, True, True])
    lower, upper = np.array([-2.0, -2.0, -np.pi, -np.pi]), np.array([2.0, 2.0, np.pi, np.pi])
    points = rng.uniform(lower, upper, (700, 4))
    nn = NearestNeighbors(weights, wraps, buffer=64, leafsize=8)
    nn.add(points[:500])
    nn.add(points[500:])  # some in the tail
    queries = rng.uniform(lower, upper, (40, 4))
    idx, dist = nn.k_nearest(queries, 12, radius)
    for q, row_i, row_d in zip(queries, idx, dist, strict=True):
        exact = distance(points, q, weights, wraps)
        order = np.lexsort((np.arange(len(points)), exact))[:12]
        expected = order[exact[order] <= radius]
        found = row_i[row_i >= 0]
        assert found.tolist() == expected.tolist(), f"radius {radius}: {found} != {expected}"
        assert np.all(np.isinf(row_d[row_i < 0])) and np.all(row_d[row_i >= 0] <= radius)


@pytest.mark.parametrize("leafsize", [2, 96])
@pytest.mark.parametrize("radius", [np.inf, 1.2])
def test_split_query_is_two_queries_in_one(leafsize: int, radius: float) -> None:
    """Per set, the same rows (indices, distances, tie order, radius) as a brute-force query
    of that set alone, with duplicates across the two sets and sets of very unequal sizes."""
    rng = np.random.default_rng(7)
    weights = np.array([1.0, 1.0, 0.9, 0.5, 0.2])
    wraps = np.array([False, False, True, False, True])
    lower = np.array([-2.0, -2.0, -np.pi, -1.0, -np.pi])
    nn = NearestNeighbors(weights, wraps, buffer=30, leafsize=leafsize)
    points = np.empty((0, 5))
    member = np.zeros(0, dtype=bool)
    for round_ in range(8):
        batch = rng.uniform(lower, -lower, (41, 5))
        batch[:6] = batch[6:12]  # exact ties, some across the sets
        tags = rng.random(41) < (0.1 if round_ < 3 else 0.5)
        nn.add(batch)
        points = np.vstack([points, batch])
        member = np.concatenate([member, tags])
        queries = np.vstack([rng.uniform(lower, -lower, (6, 5)), batch[:3]])
        for k_in, k_out in ((4, 3), (1, 9), (0, 5), (60, 2)):
            got = nn.k_nearest_split(queries, member, k_in, k_out, radius)
            for q_row, q in enumerate(queries):
                d = distance(points, q, weights, wraps)
                for flag, k, idx, dist in (
                    (True, k_in, got[0], got[1]),
                    (False, k_out, got[2], got[3]),
                ):
                    chosen = np.flatnonzero((member == flag) & (d <= radius))
                    order = chosen[np.lexsort((chosen, d[chosen]))][:k]
                    expected_i = np.full(k, -1)
                    expected_i[: len(order)] = order
                    assert idx.shape == (len(queries), k)
                    np.testing.assert_array_equal(idx[q_row], expected_i)
                    np.testing.assert_allclose(
                        dist[q_row][: len(order)], d[order], rtol=0, atol=1e-12
                    )
                    assert np.isinf(dist[q_row][len(order) :]).all()


def test_deferred_points_answer_the_same_and_get_their_tree() -> None:
    """A recalled roadmap's points (``defer``) are scanned until DEFERRED_POINTS more arrive,
    with the same answers as a tree; the next batch builds it."""
    from hsplan.planning.engine.nn import DEFERRED_POINTS

    rng = np.random.default_rng(3)
    weights = np.array([1.0, 1.0, 0.97, 0.5])
    wraps = np.array([False, False, True, True])
    recalled = rng.uniform(-3, 3, (3000, 4))
    deferred = NearestNeighbors(weights, wraps)
    eager = NearestNeighbors(weights, wraps)
    deferred.add(recalled, defer=True)
    eager.add(recalled)
    assert deferred.rebuilds == 0 and eager.rebuilds == 1
    for _ in range(DEFERRED_POINTS - 1):  # a start and goals, one at a time
        q = rng.uniform(-3, 3, (1, 4))
        deferred.add(q)
        eager.add(q)
        for nn in (deferred, eager):
            assert len(nn) == len(eager)
        a, da = deferred.k_nearest(q, 20)
        b, db = eager.k_nearest(q, 20)
        assert np.array_equal(a, b) and np.array_equal(da, db)
    assert deferred.rebuilds == 0
    deferred.add(rng.uniform(-3, 3, (32, 4)))  # the first batch of samples
    assert deferred.rebuilds == 1
