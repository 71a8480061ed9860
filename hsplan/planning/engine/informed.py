"""Informed sampling for the LazyPRM* planners: after the first solution, sample only where a
better path can pass.

With a path of cost c from the start s to the goals G, a state q can lie on a cheaper path
only if d(s, q) + min_g d(q, g) < c, d the Eq. 3 metric with wrap-around (the metric's
weighted distance between two configurations, the short way round every wrapping joint).
That set is the *informed set*. Without wrap-around it is the prolate hyperspheroid of
Informed RRT* (foci s and g, transverse diameter c), one per goal; with it, it is the union
of those hyperspheroids over every image g + 2 pi k of each goal in the unwrapped space,
folded back into [-pi, pi): a point may reach the goal the other way round a joint.

:class:`InformedSampler` wraps any sampler (the coupled planner's uniform one, harmonious'
R_m / R_b mixture alike) and keeps only its samples inside the informed set, so that a
harmonious sampler keeps its regions' shares within the set. Rejection needs no knowledge
of the sampler; its acceptance rate is the informed set's share of the sampler's measure,
which falls as the cost approaches the optimum. Each call draws at most ``max_rounds``
batches, so a tiny informed set costs bounded time (the batch then comes back short).

Only sampling is restricted; the roadmap is not pruned: a vertex outside the set stays (it
cannot be on a better path, so the search never expands it past the cost bound). Every
state of every better path keeps a positive sampling density, so LazyPRM*'s asymptotic
optimality stays as it was.
"""

from __future__ import annotations

import numpy as np

from hsplan.planning.engine.parts import Sampler
from hsplan.robot.metric import distance


class InformedSampler:
    """Samples of ``base`` inside the informed set of the best cost so far."""

    def __init__(
        self,
        base: Sampler,
        start: np.ndarray,
        weights: np.ndarray,
        wraps: np.ndarray,
        *,
        max_rounds: int = 64,
    ) -> None:
        self.base = base
        self.start = np.asarray(start, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.max_rounds = max_rounds
        self.cost = np.inf
        self.goals = np.zeros((0, len(self.start)))
        self.drawn = 0  #: samples drawn from ``base`` since the first solution
        self.kept = 0  #: of which inside the informed set

    def update(self, cost: float, goals: np.ndarray) -> None:
        """The best cost so far and the goal configurations (k, dof)."""
        self.cost = float(cost)
        self.goals = np.atleast_2d(np.asarray(goals, dtype=float))

    def inside(self, qs: np.ndarray) -> np.ndarray:
        """Whether each of ``qs`` (n, dof) lies in the informed set (all, before a solution)."""
        if not np.isfinite(self.cost) or not len(self.goals):
            return np.ones(len(qs), dtype=bool)
        to_start = distance(qs, self.start, self.weights, self.wraps)
        to_goal = distance(qs[:, None, :], self.goals[None], self.weights, self.wraps).min(axis=1)
        return to_start + to_goal < self.cost

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        if not np.isfinite(self.cost) or n <= 0:
            return self.base.sample(rng, n)
        states, tags = [], []
        have = 0
        for _ in range(self.max_rounds):
            qs, ts = self.base.sample(rng, n)
            keep = self.inside(qs)
            self.drawn += len(qs)
            self.kept += int(keep.sum())
            states.append(qs[keep])
            tags.append(ts[keep])
            have += int(keep.sum())
            if have >= n:
                break
        qs, ts = np.concatenate(states)[:n], np.concatenate(tags)[:n]
        return qs, ts

    @property
    def acceptance(self) -> float | None:
        """Share of the drawn samples inside the informed set (None before a solution)."""
        return self.kept / self.drawn if self.drawn else None
