"""Inverse reachability: which base poses can reach the target pose p_goal (Sec. IV-A).

For every cell of the base grid, target poses seen from a few base poses inside the cell are
looked up in the arm's reachability map; the cell's score is their mean sample count. Cells
where the base (the robot without its arm) collides with the scene are removed. Drawing a cell
in proportion to its score, a pose inside it and an IK seed from the map gives goal
configurations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsplan.regions.grid import BaseGrid, target_in_base
from hsplan.regions.reachability import ReachabilityMap


@dataclass(frozen=True)
class InverseReachability:
    """Scores over the base grid for one target pose."""

    grid: BaseGrid
    scores: np.ndarray  #: (nx, ny, nt) mean reachability score, 0 where unreachable or blocked
    base_blocked: np.ndarray  #: (nx, ny, nt) True where the base was found to collide

    @property
    def reachable(self) -> np.ndarray:
        return self.scores > 0

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Base poses (n, 3) drawn from the PMF scores / sum(scores), uniform inside cells."""
        flat = self.scores.ravel()
        total = flat.sum()
        if total <= 0:
            return np.empty((0, 3))
        cdf = np.cumsum(flat) / total
        picks = np.minimum(np.searchsorted(cdf, rng.random(n), side="right"), len(flat) - 1)
        cells = np.column_stack(np.unravel_index(picks, self.grid.shape))
        return self.grid.sample_in(cells, rng)


def inverse_reachability(
    reach: ReachabilityMap,
    grid: BaseGrid,
    target: np.ndarray,
    *,
    probes: int = 8,
    rng: np.random.Generator | None = None,
) -> InverseReachability:
    """Scores of every base cell for ``target`` (4x4 world pose).

    ``probes`` base poses per cell (its centre and uniform draws inside it) are looked up.
    Cells where the base collides are not removed here (see ``compute_regions``); goal
    resolution collision-checks every draw anyway.
    """
    rng = rng or np.random.default_rng(0)
    centers = grid.centers().reshape(-1, 3)
    cells = np.column_stack(np.unravel_index(np.arange(grid.size), grid.shape))
    total = np.zeros(grid.size)
    # Only cells within the map's reach of the target can score: skip the rest.
    reach_xy = float(np.linalg.norm(reach.origin[:2])) + 0.5 * reach.shape[
        0
    ] * reach.params.position_resolution * np.sqrt(2)
    near = (
        np.hypot(centers[:, 0] - target[0, 3], centers[:, 1] - target[1, 3])
        <= reach_xy + grid.resolution
    )
    idx = np.flatnonzero(near)
    for probe in range(probes):
        poses = centers[idx] if probe == 0 else grid.sample_in(cells[idx], rng)
        scores, _ = reach.lookup(target_in_base(poses, target))
        total[idx] += scores
    scores = (total / probes).reshape(grid.shape)
    return InverseReachability(grid, scores, np.zeros(grid.shape, dtype=bool))
