"""Certified-free tables of self-collision pairs that depend on one or two arm joints.

For two robot bodies whose relative pose depends only on joints q_1 (and q_2), the distance
between them is Lipschitz: turning joint j by dq_j moves no point of the moving body by more
than L_j |dq_j|, L_j bounding the moving body's distance from joint j's axis. A distance d
measured at the centre of a box of joint values with half widths h_j therefore certifies the
whole box collision-free when d > sum_j L_j h_j. Boxes are refined by bisection until
certified or down to one table cell; the table is then looked up instead of calling coal.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

#: Distance [m] subtracted from every measured distance before it certifies anything.
DISTANCE_MARGIN = 1e-5


def certify_box(
    distance: Callable[[np.ndarray], float],
    lower: Sequence[float],
    upper: Sequence[float],
    lipschitz: Sequence[float],
    cells: Sequence[int],
) -> np.ndarray:
    """Boolean table of shape ``cells`` over the box [lower, upper]: True where certified free.

    ``distance(q)`` is the exact distance [m] between the two bodies at joint values q
    (<= 0 in contact); ``lipschitz[j]`` [m/rad] bounds its rate of change along joint j.
    Every ``cells[j]`` must be a power of two.
    """
    lo = np.asarray(lower, dtype=float)
    width = (np.asarray(upper, dtype=float) - lo) / np.asarray(cells)
    rate = np.asarray(lipschitz, dtype=float)
    free = np.zeros(tuple(cells), dtype=bool)
    stack = [(np.zeros(len(cells), dtype=int), np.asarray(cells, dtype=int))]
    while stack:
        start, size = stack.pop()
        half = 0.5 * size * width
        center = lo + start * width + half
        d = distance(center) - DISTANCE_MARGIN
        if d > float(rate @ half):
            free[tuple(slice(s, s + n) for s, n in zip(start, size, strict=True))] = True
            continue
        if (size == 1).all():
            continue
        # Split every axis longer than one cell in two.
        parts = [
            ((s, n),) if n == 1 else ((s, n // 2), (s + n // 2, n // 2))
            for s, n in zip(start, size, strict=True)
        ]
        for combo in (
            np.array(np.meshgrid(*[range(len(p)) for p in parts], indexing="ij"))
            .reshape(len(parts), -1)
            .T
        ):
            pick = [parts[axis][k] for axis, k in enumerate(combo)]
            stack.append((np.array([p[0] for p in pick]), np.array([p[1] for p in pick])))
    return free
