"""Nearest neighbours under the weighted, wrapped metric of Eq. 3.

Coordinates are scaled by the metric weights, so that Eq. 3 becomes the Euclidean distance;
wrapping entries (theta, continuous joints) become periodic axes of a k-d tree (scipy's
toroidal ``boxsize``), so that the short way round is what the tree measures. Insertion is
incremental: new points sit in a buffer searched by brute force and merged into a rebuilt
tree once the buffer holds ``buffer`` points.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from hsplan.planning.arrays import GrowingArray


class NearestNeighbors:
    """Exact k-nearest-neighbour queries over a growing set of configurations."""

    def __init__(self, weights: np.ndarray, wraps: np.ndarray, *, buffer: int = 512) -> None:
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.period = np.where(self.wraps, 2.0 * np.pi * self.weights, 0.0)
        self.buffer = buffer
        self._store = GrowingArray(len(weights))
        self._tree: cKDTree | None = None
        self._tree_size = 0
        self.rebuilds = 0

    def __len__(self) -> int:
        return len(self._store)

    @property
    def _points(self) -> np.ndarray:
        return self._store.view()

    def embed(self, qs: np.ndarray) -> np.ndarray:
        """Scaled coordinates; periodic axes mapped into [0, period)."""
        y = np.atleast_2d(qs) * self.weights
        return np.where(self.wraps, np.mod(y, np.where(self.wraps, self.period, 1.0)), y)

    def add(self, qs: np.ndarray) -> None:
        """Append configurations (N, dof); their indices follow the existing ones."""
        self._store.extend(self.embed(qs))
        # Rebuilding costs O(n log n) but keeps brute force over the buffer cheap.
        if len(self._points) - self._tree_size >= self.buffer:
            self._tree = cKDTree(
                self._points, boxsize=self.period, balanced_tree=False, leafsize=40
            )
            self._tree_size = len(self._points)
            self.rebuilds += 1

    def _buffer_distances(self, y: np.ndarray) -> np.ndarray:
        delta = np.abs(self._points[self._tree_size :][None, :, :] - y[:, None, :])
        delta = np.where(self.wraps, np.minimum(delta, self.period - delta), delta)
        return np.sqrt((delta * delta).sum(axis=-1))

    def k_nearest(self, qs: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Indices and distances (N, k') of the k nearest stored points to each query.

        Rows are sorted by distance, ties by index; k' = min(k, stored points).
        """
        y = self.embed(qs)
        k = min(k, len(self._points))
        if k <= 0:
            return np.empty((len(y), 0), dtype=int), np.empty((len(y), 0))
        parts_i, parts_d = [], []
        if self._tree is not None:
            d, i = self._tree.query(y, k=min(k, self._tree_size), workers=-1)
            parts_i.append(np.asarray(i).reshape(len(y), -1))
            parts_d.append(np.asarray(d).reshape(len(y), -1))
        if len(self._points) > self._tree_size:
            d = self._buffer_distances(y)
            parts_i.append(np.broadcast_to(np.arange(self._tree_size, len(self._points)), d.shape))
            parts_d.append(d)
        idx = np.concatenate(parts_i, axis=1)
        dist = np.concatenate(parts_d, axis=1)
        order = np.lexsort((idx, dist), axis=1)[:, :k]
        return np.take_along_axis(idx, order, axis=1), np.take_along_axis(dist, order, axis=1)
