"""Independent re-check of a path before hsplan reports or writes it."""

from __future__ import annotations

import numpy as np

from hsplan.problem import Problem
from hsplan.robot.metric import edge_points


def first_invalid_segment(problem: Problem, path: np.ndarray, resolution: float) -> int | None:
    """Index of the first segment of ``path`` (k, dof) that collides or leaves the bounds when
    checked every ``resolution`` (metric units); None if the whole path is valid."""
    path = np.asarray(path, dtype=float)
    if not all(problem.in_bounds(q) for q in path):
        return 0
    for k in range(len(path) - 1):
        points = edge_points(path[k], path[k + 1], resolution, problem.weights, problem.wraps)
        if not problem.checker.are_free(points).all():
            return k
    if len(path) == 1 and not problem.checker.is_free(path[0]):
        return 0
    return None
