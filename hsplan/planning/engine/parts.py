"""The pluggable parts of the LazyPRM* engine: samplers, connection strategies, goal sources.

The harmonious planner replaces each of them; the coupled baseline uses the plain ones here.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from hsplan.planning.engine.nn import NearestNeighbors
from hsplan.robot.metric import wrap_angle


class Sampler(Protocol):
    """Draws batches of configurations, each with an integer region tag."""

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]: ...


class Connector(Protocol):
    """Chooses the neighbours a new vertex is joined to (lazily, unchecked)."""

    def add(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> list[np.ndarray]:
        """Register new vertices ``first_index ...`` and return each one's neighbour indices."""
        ...

    def register(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> None:
        """Register vertices ``first_index ...`` whose edges are known (a recalled roadmap)."""
        ...


class GoalSource(Protocol):
    """Supplies goal configurations: some up front, optionally more during planning."""

    def initial(self, rng: np.random.Generator) -> list[np.ndarray]: ...

    def draw(self, rng: np.random.Generator) -> np.ndarray | None:
        """A new goal configuration, or None (this source adds none during planning)."""
        ...

    @property
    def probability(self) -> float:
        """rho_goal: the share of samples spent on new goals (0: never)."""
        ...


class UniformSampler:
    """Uniform samples over the box [lower, upper] (wrapping entries over [-pi, pi))."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, wraps: np.ndarray) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        qs = rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))
        qs[:, self.wraps] = wrap_angle(qs[:, self.wraps])
        return qs, np.zeros(n, dtype=int)


class SubspaceSampler:
    """Uniform samples of the entries marked ``free`` (a boolean mask) over their bounds, every
    other entry held exactly at ``fixed``: the base alone (arm at q_pre) or the arm alone
    (base at a pose), as the decoupled planner's stages plan."""

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        wraps: np.ndarray,
        free: np.ndarray,
        fixed: np.ndarray,
    ) -> None:
        self.free = np.asarray(free, dtype=bool)
        self.fixed = np.asarray(fixed, dtype=float)
        self.lower = np.asarray(lower, dtype=float)[self.free]
        self.upper = np.asarray(upper, dtype=float)[self.free]
        self.wraps = np.asarray(wraps, dtype=bool)[self.free]

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        varied = rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))
        varied[:, self.wraps] = wrap_angle(varied[:, self.wraps])
        qs = np.repeat(self.fixed[None], n, axis=0)
        qs[:, self.free] = varied
        return qs, np.zeros(n, dtype=int)


def k_rrg_default(dof: int) -> float:
    """The authors' k_rrg = 1.5 e + e / d."""
    return 1.5 * math.e + math.e / dof


def k_for(n: int, k_rrg: float) -> int:
    """k = ceil(k_rrg log(n + 1)) neighbours for a roadmap of n vertices (LazyPRM*)."""
    return max(1, math.ceil(k_rrg * math.log(n + 1)))


class KNearestConnector:
    """The k nearest vertices under the metric, k = ceil(k_rrg log(n + 1)), within
    ``max_edge`` (metric units; None: unbounded), as OMPL's PRM* with a range."""

    def __init__(
        self, weights: np.ndarray, wraps: np.ndarray, k_rrg: float, max_edge: float | None = None
    ) -> None:
        self.nn = NearestNeighbors(weights, wraps)
        self.k_rrg = k_rrg
        self.radius = np.inf if max_edge is None else float(max_edge)

    def register(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> None:
        self.nn.add(states, defer=True)

    def add(self, states: np.ndarray, tags: np.ndarray, first_index: int) -> list[np.ndarray]:
        self.nn.add(states)
        k = k_for(len(self.nn), self.k_rrg)
        # k + 1: each new vertex finds itself, which the engine skips.
        idx, _ = self.nn.k_nearest(states, k + 1, self.radius)
        if np.isfinite(self.radius):
            return [row[row >= 0] for row in idx]
        return list(idx)


class SingleGoal:
    """One goal configuration, given up front (the paper's 'single goal' setting)."""

    def __init__(self, goal: np.ndarray) -> None:
        self.goal = np.asarray(goal, dtype=float)

    def initial(self, rng: np.random.Generator) -> list[np.ndarray]:
        return [self.goal]

    def draw(self, rng: np.random.Generator) -> np.ndarray | None:
        return None

    @property
    def probability(self) -> float:
        return 0.0
