"""A growable 2D float array: amortised O(1) appends instead of O(n) ``np.vstack`` copies."""

from __future__ import annotations

import numpy as np


class GrowingArray:
    """Rows appended in batches; ``view()`` is the filled part (no copy)."""

    def __init__(self, columns: int, capacity: int = 1024) -> None:
        self._data = np.empty((capacity, columns))
        self._size = 0

    def __len__(self) -> int:
        return self._size

    def extend(self, rows: np.ndarray) -> None:
        rows = np.atleast_2d(rows)
        needed = self._size + len(rows)
        if needed > len(self._data):
            # A quarter spare, as the roadmap's edge arrays: a recalled roadmap arrives at once.
            capacity = max(needed + needed // 4, 2 * len(self._data))
            grown = np.empty((capacity, self._data.shape[1]))
            grown[: self._size] = self._data[: self._size]
            self._data = grown
        self._data[self._size : needed] = rows
        self._size = needed

    def view(self) -> np.ndarray:
        return self._data[: self._size]
