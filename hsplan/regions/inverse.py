"""Inverse reachability: which base poses can reach the target pose p_goal (Sec. IV-A).

For every cell of the base grid, target poses seen from a few base poses inside the cell are
looked up in the arm's reachability map; the cell's score is their mean sample count. Cells
where the base (the robot without its arm) collides with the scene are removed. Drawing a cell
in proportion to its score, a pose inside it and an IK seed from the map gives goal
configurations.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hsplan.regions.grid import BaseGrid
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

    @functools.cached_property
    def _cdf(self) -> np.ndarray | None:
        """The PMF's cumulative sums over the flattened grid (None if every score is 0),
        computed once: goal draws during planning take one each."""
        flat = self.scores.ravel()
        total = flat.sum()
        return None if total <= 0 else np.cumsum(flat) / total

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Base poses (n, 3) drawn from the PMF scores / sum(scores), uniform inside cells."""
        cdf = self._cdf
        if cdf is None:
            return np.empty((0, 3))
        picks = np.minimum(np.searchsorted(cdf, rng.random(n), side="right"), len(cdf) - 1)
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
    total = np.zeros(grid.size)
    # Only cells within the map's reach of the target can score: skip the rest.
    reach_xy = float(np.linalg.norm(reach.origin[:2])) + 0.5 * reach.shape[
        0
    ] * reach.params.position_resolution * np.sqrt(2)
    xs = grid.x0 + grid.resolution * (np.arange(grid.nx) + 0.5)
    ys = grid.y0 + grid.resolution * (np.arange(grid.ny) + 0.5)
    near_xy = np.flatnonzero(
        (np.hypot(xs[:, None] - target[0, 3], ys[None, :] - target[1, 3])).ravel()
        <= reach_xy + grid.resolution
    )
    # Flat indices of the near cells, in the grid's (i, j, k) order.
    idx = (near_xy[:, None] * grid.nt + np.arange(grid.nt)).ravel()
    cells = np.column_stack(np.unravel_index(idx, grid.shape))
    # The cells' centres, then probes - 1 uniform draws inside each (one array of uniforms,
    # the same stream as one draw per probe).
    u = np.concatenate([np.full((1, len(idx), 3), 0.5), rng.random((probes - 1, len(idx), 3))])
    poses = grid.poses_at(cells, u).reshape(-1, 3)
    scores, _ = reach.lookup_target(poses, target)
    total[idx] = scores.reshape(probes, len(idx)).sum(axis=0)
    scores = (total / probes).reshape(grid.shape)
    return InverseReachability(grid, scores, np.zeros(grid.shape, dtype=bool))


def region_inverse_reachability(
    reach: ReachabilityMap,
    grid: BaseGrid,
    targets: Sequence[np.ndarray],
    *,
    probes: int = 8,
    rng: np.random.Generator | None = None,
) -> InverseReachability:
    """Scores of every base cell for a region of target poses: per cell, the best score over
    ``targets`` (the region's representatives,
    :meth:`~hsplan.robot.targets.TargetRegion.representatives`). One target: exactly
    :func:`inverse_reachability`."""
    rng = rng or np.random.default_rng(0)
    maps = [inverse_reachability(reach, grid, t, probes=probes, rng=rng) for t in targets]
    if len(maps) == 1:
        return maps[0]
    scores = np.max(np.stack([m.scores for m in maps]), axis=0)
    return InverseReachability(grid, scores, np.zeros(grid.shape, dtype=bool))
