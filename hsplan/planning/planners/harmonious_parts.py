"""The parts of the harmonious planner (Sec. IV-B to IV-D): sampler, region-specific k-NN and
the multi-goal source, each a drop-in part of the LazyPRM* engine.

**Harmonious sampler** (Alg. 2, Eqs. 1-2). The base grid R is split into the manipulation
regions R_m and the base regions R_b. A cell's sampling space is (x, y, theta) inside the cell,
plus every arm joint over its limits in an R_m cell; its weighted hyper-volume is Eq. 1,
``nu = prod_d w_d (q_d^max - q_d^min)`` over that space, and the PMF over cells is
``nu / sum(nu)`` (Eq. 2). All cells share the (x, y, theta) factor, so an R_m cell weighs
``prod_arm w_j (q_j^max - q_j^min)`` (about 190 for the PR2) times an R_b cell; ``volume_scale``
multiplies it (the paper's ablation). With probability ``rho_sample`` a sample draws a cell by
inverse transform sampling (cumulative sums + searchsorted), a base pose uniformly inside it,
the arm uniformly within its limits in R_m or the predefined posture q_pre in R_b; otherwise it
is uniform over the whole space (probabilistic completeness and asymptotic optimality). Every
sample carries the region of its base cell as its tag.

**Region-specific k-NN** (Sec. IV-C). A sample tagged R_m connects to its k nearest among the
R_m vertices and its k nearest among the R_b vertices; an R_b sample to its k nearest among all
(computed exactly as the merge of both sets' k nearest). ``knn="original"`` is plain k-NN.

The multi-goal source of Sec. IV-D is an engine part of its own (:mod:`hsplan.planning.planners.goals`),
shared with the coupled planner.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hsplan.planning.engine.nn import NearestNeighbors
from hsplan.planning.engine.parts import KNearestConnector, UniformSampler, k_for
from hsplan.regions.grid import BaseGrid
from hsplan.robot.metric import wrap_angle

#: Region tags of samples.
TAG_BASE, TAG_MANIPULATION = 0, 1


def cell_volumes(
    manipulation: np.ndarray,
    grid: BaseGrid,
    lower: np.ndarray,
    upper: np.ndarray,
    weights: np.ndarray,
    wraps: np.ndarray,
    volume_scale: float = 1.0,
) -> np.ndarray:
    """Eq. 1: the weighted hyper-volume of each cell's sampling space (nx, ny, nt).

    ``lower``/``upper``/``weights``/``wraps`` are over (x, y, theta, arm...); a wrapping arm
    joint spans 2 pi.
    """
    base = weights[0] * grid.resolution * weights[1] * grid.resolution
    base *= weights[2] * grid.theta_resolution
    span = np.where(wraps[3:], 2 * np.pi, upper[3:] - lower[3:])
    arm = float(np.prod(weights[3:] * span))
    return base * np.where(manipulation, arm * volume_scale, 1.0)


class HarmoniousSampler:
    """Alg. 2 over the base grid (see the module docstring)."""

    def __init__(
        self,
        grid: BaseGrid,
        manipulation: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        weights: np.ndarray,
        wraps: np.ndarray,
        predefined: np.ndarray,
        *,
        rho_sample: float = 0.8,
        volume_scale: float = 1.0,
    ) -> None:
        self.grid = grid
        self.manipulation = np.asarray(manipulation, dtype=bool)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.predefined = np.asarray(predefined, dtype=float)
        self.rho_sample = rho_sample
        volumes = cell_volumes(
            self.manipulation, grid, self.lower, self.upper, weights, self.wraps, volume_scale
        ).ravel()
        self.pmf = volumes / volumes.sum()  #: Eq. 2, over the flattened grid
        self._cdf = np.cumsum(volumes)

    @property
    def manipulation_mass(self) -> float:
        """The PMF's total probability of R_m cells."""
        return float(self.pmf[self.manipulation.ravel()].sum())

    def tags(self, qs: np.ndarray) -> np.ndarray:
        """The region of each configuration's base cell: TAG_MANIPULATION or TAG_BASE."""
        cells = self.grid.cell_of(qs[:, :3])
        inside = self.manipulation[cells[:, 0], cells[:, 1], cells[:, 2]]
        return np.where(inside, TAG_MANIPULATION, TAG_BASE)

    def draw_cells(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Flat indices of n cells drawn from the PMF (inverse transform sampling)."""
        picks = np.searchsorted(self._cdf, rng.random(n) * self._cdf[-1], side="right")
        return np.minimum(picks, len(self._cdf) - 1)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        harmonious = rng.random(n) < self.rho_sample
        k = int(harmonious.sum())
        qs = np.empty((n, len(self.lower)))
        flat = self.draw_cells(rng, k)
        cells = np.column_stack(np.unravel_index(flat, self.grid.shape))
        base = self.grid.sample_in(cells, rng)
        base[:, :2] = np.clip(base[:, :2], self.lower[:2], self.upper[:2])
        in_m = self.manipulation.ravel()[flat]
        arm = np.tile(self.predefined, (k, 1))
        arm[in_m] = rng.uniform(self.lower[3:], self.upper[3:], (int(in_m.sum()), len(arm[0])))
        qs[harmonious] = np.hstack([base, arm])
        qs[~harmonious] = rng.uniform(self.lower, self.upper, (n - k, len(self.lower)))
        qs[:, self.wraps] = wrap_angle(qs[:, self.wraps])
        return qs, self.tags(qs)


class PreludeSampler:
    """Uniform samples until ``prelude`` have been drawn, then the harmonious sampler, which
    ``build()`` makes when it is first needed (region identification, on the planner's clock).

    Open problems are solved by a uniform batch or two, sooner than the regions can be
    identified; a problem the prelude does not solve gets the regions right after it. A batch
    is drawn whole from one sampler. Prelude samples are tagged R_b until ``build`` retags
    the roadmap.
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        wraps: np.ndarray,
        prelude: int,
        build: Callable[[], HarmoniousSampler],
    ) -> None:
        self.uniform = UniformSampler(lower, upper, wraps)
        self.prelude = prelude
        self.build = build
        self.drawn = 0
        self.inner: HarmoniousSampler | None = None

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        if self.inner is None and self.drawn < self.prelude:
            self.drawn += n
            qs, _ = self.uniform.sample(rng, n)
            return qs, np.full(n, TAG_BASE)
        if self.inner is None:
            self.inner = self.build()
        return self.inner.sample(rng, n)


class RegionConnector:
    """Region-specific k-NN (Sec. IV-C) over one k-d tree of all vertices.

    An R_b sample's neighbours are a plain k-nearest query. An R_m sample's are the k + 1
    nearest R_m vertices (one is itself) and the k nearest R_b vertices, found in one descent
    with a heap per region (:func:`~hsplan.planning.engine.kdtree.query_split`): the same answer as
    two trees, one per region, at about the cost of one query.
    """

    def __init__(
        self, weights: np.ndarray, wraps: np.ndarray, k_rrg: float, max_edge: float | None = None
    ) -> None:
        self.nn = NearestNeighbors(weights, wraps)
        self._manipulation = np.zeros(1024, dtype=bool)  #: per vertex: tagged R_m
        self.k_rrg = k_rrg
        self.radius = np.inf if max_edge is None else float(max_edge)
        self.count = 0

    def retag(self, tags: np.ndarray) -> None:
        """New region tags for the vertices added so far (once the regions are known)."""
        self._manipulation[: self.count] = np.asarray(tags)[: self.count] == TAG_MANIPULATION

    def register(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> None:
        self._tag(states, tags, first_index, defer=True)

    def _tag(
        self, states: np.ndarray, tags: np.ndarray, first_index: int, *, defer: bool = False
    ) -> None:
        """Store new vertices and their regions (``defer``: see :meth:`NearestNeighbors.add`)."""
        if first_index != self.count:
            raise ValueError(f"vertices must be added in order: {first_index} != {self.count}")
        needed = self.count + len(states)
        if needed > len(self._manipulation):
            grown = np.zeros(max(needed, 2 * len(self._manipulation)), dtype=bool)
            grown[: self.count] = self._manipulation[: self.count]
            self._manipulation = grown
        self._manipulation[self.count : needed] = np.asarray(tags) == TAG_MANIPULATION
        self.nn.add(states, defer=defer)
        self.count = needed

    def add(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> list[np.ndarray]:
        self._tag(states, tags, first_index)
        m_rows = np.asarray(tags) == TAG_MANIPULATION
        k = k_for(self.count, self.k_rrg)
        out: list[np.ndarray] = [np.zeros(0, dtype=np.int64)] * len(states)
        rows = np.flatnonzero(m_rows)
        if len(rows):
            own, _, other, _ = self.nn.k_nearest_split(
                states[rows], self._manipulation[: self.count], k + 1, k, self.radius
            )
            for r, row in zip(rows, np.hstack([own, other]), strict=True):
                out[r] = row[row >= 0]
        rows = np.flatnonzero(~m_rows)
        if len(rows):
            best, _ = self.nn.k_nearest(states[rows], k + 1, self.radius)
            for r, row in zip(rows, best, strict=True):
                out[r] = row[row >= 0]
        return out


def make_connector(
    knn: str, weights: np.ndarray, wraps: np.ndarray, k_rrg: float, max_edge: float | None
) -> KNearestConnector | RegionConnector:
    """``region`` (Sec. IV-C) or ``original`` (plain k-NN) neighbour selection."""
    if knn == "original":
        return KNearestConnector(weights, wraps, k_rrg, max_edge)
    return RegionConnector(weights, wraps, k_rrg, max_edge)
