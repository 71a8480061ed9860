"""Nearest neighbours agree with brute force under the wrapped, weighted metric."""

from __future__ import annotations

import numpy as np
import pytest

from hsplan.planning.nn import NearestNeighbors
from hsplan.robot.metric import distance


@pytest.mark.parametrize("buffer", [8, 64, 100000])
def test_matches_brute_force(buffer: int) -> None:
    rng = np.random.default_rng(0)
    weights = np.array([1.0, 1.0, 0.97, 1.0, 0.9, 0.5, 0.18])
    wraps = np.array([False, False, True, False, False, True, True])
    lower = np.array([-2.5, -2, -np.pi, -2.3, -0.5, -np.pi, -np.pi])
    upper = -lower
    nn = NearestNeighbors(weights, wraps, buffer=buffer)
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
            order = np.lexsort((np.arange(len(points)), exact))[: len(row_i)]
            assert np.allclose(row_d, exact[row_i]), "reported distances are not the metric's"
            assert np.allclose(np.sort(exact[order]), row_d), f"buffer {buffer}: not the k nearest"
    assert len(nn) == len(points)


def test_fewer_points_than_k() -> None:
    nn = NearestNeighbors(np.ones(2), np.zeros(2, dtype=bool))
    assert nn.k_nearest(np.zeros((1, 2)), 3)[0].shape == (1, 0)
    nn.add(np.array([[1.0, 0.0], [0.0, 2.0]]))
    idx, dist = nn.k_nearest(np.zeros((1, 2)), 5)
    assert idx.tolist() == [[0, 1]] and dist.tolist() == [[1.0, 2.0]]
