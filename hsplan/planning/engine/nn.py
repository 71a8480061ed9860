"""Nearest neighbours under the weighted, wrapped metric of Eq. 3.

Coordinates are scaled by the metric weights, so that Eq. 3 becomes the Euclidean distance;
wrapping entries (theta, continuous joints) become periodic axes of a k-d tree, so that the
short way round is what the tree measures. The tree is the compiled kernel in
``hsplan.planning.engine.kdtree``. Insertion is incremental: new points sit in a tail that each
query scans by brute force, and are merged into a rebuilt tree once the tail holds
``max(buffer, 4 sqrt(n))`` points. A rebuild costs O(n log n) (5 ms at 20,000 points, 65 ms at
150,000) and a tail point costs every query a distance: a tail growing as sqrt(n) balances the
two (at 60,000 vertices, inserting and querying took 6.8 s instead of 9.1 s with a fixed
256-point tail, whose rebuilds grow as n^2).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from hsplan.planning.engine import kdtree
from hsplan.planning.engine.arrays import GrowingArray

#: The tail may hold this many times sqrt(n) points before the tree is rebuilt.
TAIL_PER_ROOT = 4.0
#: Points added with ``defer`` (a recalled roadmap's, which come with their edges and need no
#: query) wait for the tree until this many more points are added: a warm run's start and
#: goals, each one query, scan them by brute force (under a millisecond at 30,000 points)
#: instead of paying for the tree (0.02 s at 30,000, 0.08 s at 123,000) before a first path
#: that the recalled roadmap may already hold; the first batch of samples builds it.
DEFERRED_POINTS = 16


@cache
def warm_up() -> None:
    """Compile (or load from numba's cache) the k-d tree kernels, once per process.

    The engine calls this before its clock starts, so that a budget measures planning only.
    """
    nn = NearestNeighbors(np.ones(2), np.array([False, True]), buffer=2, leafsize=2)
    nn.add(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 3.0]]))
    # Enough points, some coinciding, that the tree is built and split both ways.
    nn.add(np.concatenate([np.zeros((4, 2)), np.random.default_rng(0).uniform(-3, 3, (60, 2))]))
    nn.k_nearest(np.zeros((1, 2)), 2)
    nn.k_nearest(np.zeros((1, 2)), 3, 1.0)
    mask = np.arange(len(nn)) % 2 == 0
    nn.k_nearest_split(np.zeros((1, 2)), mask, 1, 1)


class NearestNeighbors:
    """Exact k-nearest-neighbour queries over a growing set of configurations."""

    def __init__(
        self, weights: np.ndarray, wraps: np.ndarray, *, buffer: int = 256, leafsize: int = 96
    ) -> None:
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.period = np.where(self.wraps, 2.0 * np.pi * self.weights, 0.0)
        self._periodic = np.flatnonzero(self.wraps).tolist()
        # The kernel's convention: an infinite period is no period.
        self._kernel_period = np.where(self.wraps, self.period, np.inf)
        self.buffer = buffer
        self.leafsize = leafsize
        self._store = GrowingArray(len(weights))
        self._tree: tuple[np.ndarray, ...] = kdtree.empty(len(weights))
        self._tree_size = 0
        self._deferred = 0  #: points still to add before deferred ones get their tree
        self.rebuilds = 0

    def __len__(self) -> int:
        return len(self._store)

    def embed(self, qs: np.ndarray) -> np.ndarray:
        """Scaled coordinates; periodic axes mapped into [0, period)."""
        y = np.atleast_2d(np.asarray(qs, dtype=float)) * self.weights
        # Column by column, the periodic ones only: a whole-array mod costs 7 ms at 30,000
        # configurations of ten entries, these 2.5 ms (the same values).
        for j in self._periodic:
            np.mod(y[:, j], self.period[j], out=y[:, j])
        return y

    def add(self, qs: np.ndarray, *, defer: bool = False) -> None:
        """Append configurations (N, dof); their indices follow the existing ones. With
        ``defer``, the tree waits for :data:`DEFERRED_POINTS` more points (queries scan these
        until then: the answers are the same)."""
        self._store.extend(self.embed(qs))
        if defer:
            self._deferred = DEFERRED_POINTS
            return
        if self._deferred > 0:
            self._deferred -= len(qs)
            if self._deferred > 0:
                return
        tail = len(self._store) - self._tree_size
        if tail >= max(self.buffer, TAIL_PER_ROOT * np.sqrt(len(self._store))):
            self._tree = kdtree.build(self._store.view(), self.leafsize)
            self._tree_size = len(self._store)
            self.rebuilds += 1

    def k_nearest(
        self, qs: np.ndarray, k: int, radius: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Indices and distances (N, k') of the k nearest stored points to each query.

        Rows are sorted by distance, ties by index; k' = min(k, stored points). With a
        ``radius``, only points within it count: a row with fewer ends in -1 / inf.
        """
        y = np.ascontiguousarray(self.embed(qs))
        k = min(k, len(self._store))
        if k <= 0:
            return np.empty((len(y), 0), dtype=int), np.empty((len(y), 0))
        tail = self._store.view()[self._tree_size :]
        return kdtree.query(
            self._tree, self._tree_size, tail, self._kernel_period, y, k, float(radius)
        )

    def k_nearest_split(
        self, qs: np.ndarray, member: np.ndarray, k_in: int, k_out: int, radius: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`k_nearest` within two sets at once: the ``k_in`` nearest stored points with
        ``member`` (stored points,) True and the ``k_out`` nearest with it False.

        Indices and distances (N, k_in) and (N, k_out), each row sorted by distance, ties by
        index, -1 / inf where a set has fewer points (within ``radius``).
        """
        y = np.ascontiguousarray(self.embed(qs))
        tail = self._store.view()[self._tree_size :]
        return kdtree.query_split(
            self._tree,
            self._tree_size,
            tail,
            self._kernel_period,
            y,
            np.ascontiguousarray(member, dtype=np.bool_),
            int(k_in),
            int(k_out),
            float(radius),
        )
