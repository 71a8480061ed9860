"""LazyPRM* (Hauser 2015), numpy-native, with pluggable sampler, connector and goal source.

As OMPL's LazyPRMstar behaves: vertices are collision-checked when added; edges are added
unchecked between a new vertex and its k = ceil(k_rrg log(n + 1)) nearest neighbours, and are
checked only when they lie on a candidate shortest path from the start to a goal. An invalid
edge is removed and the search repeats; results are cached. The planner is anytime: it keeps
adding samples and searching (A* under the metric, pruned by the best cost so far) until the
budget ends, recording every improvement. Each new best path is re-checked at a resolution four
times finer before it is accepted.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from time import perf_counter
from typing import Protocol

import numpy as np

from hsplan.planning import graph, nn
from hsplan.planning.arrays import GrowingArray
from hsplan.planning.graph import Components, Roadmap
from hsplan.planning.parts import Connector, GoalSource, Sampler
from hsplan.planning.result import Budget, CostPoint, Counters
from hsplan.robot.metric import distance, edge_points
from hsplan.world.collision import CheckStats

#: Factor between the planner's edge resolution and the final re-check's.
VERIFY_FACTOR = 4
#: Once a solution exists, search again when the roadmap grew by this share of its size.
SEARCH_GROWTH = 0.02


class StateChecker(Protocol):
    """What the engine needs of a collision checker (:class:`~hsplan.world.CollisionChecker`)."""

    stats: CheckStats

    def are_free(self, qs: np.ndarray) -> np.ndarray: ...


@dataclass
class EngineOutcome:
    """What the engine found; the planner wraps it into a PlanResult."""

    path: np.ndarray | None  #: (k, dof) waypoints, start first, a goal last
    cost: float | None
    trace: list[CostPoint]
    counters: Counters
    initial_time: float | None
    vertex_xy: np.ndarray | None = None  #: base positions of all vertices, for plots


class LazyPRMStar:
    """The engine. ``resolution`` is the edge-check step in the metric's units."""

    def __init__(
        self,
        checker: StateChecker,
        start: np.ndarray,
        weights: np.ndarray,
        wraps: np.ndarray,
        sampler: Sampler,
        connector: Connector,
        goals: GoalSource,
        *,
        resolution: float = 0.01,
        batch: int = 32,
    ) -> None:
        graph.warm_up()
        nn.warm_up()
        self.checker = checker
        self.start = np.asarray(start, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.sampler = sampler
        self.connector = connector
        self.goal_source = goals
        self.resolution = resolution
        self.batch = batch
        self.roadmap = Roadmap()
        self.sets = Components()
        self._states = GrowingArray(len(start))
        self.goal_ids: list[int] = []
        self.counters = Counters()

    @property
    def states(self) -> np.ndarray:
        """Configurations of all vertices (n, dof), by vertex index."""
        return self._states.view()

    # --- building the roadmap ---------------------------------------------------------------

    def _add_vertices(self, states: np.ndarray, tags: np.ndarray) -> list[int]:
        first = len(self.states)
        start = perf_counter()
        neighbours = self.connector.add(states, tags, first)
        self.counters.time_nearest += perf_counter() - start
        self._states.extend(states)
        ids = list(range(first, first + len(states)))
        self.roadmap.add_vertices(len(ids))
        self.sets.add(len(ids))
        # All candidate edges of the batch at once, each once: (v, u) and (u, v) both appear
        # when two new vertices find each other.
        vs = np.concatenate(
            [np.full(len(near), v) for v, near in zip(ids, neighbours, strict=True)]
        )
        us = np.concatenate(neighbours).astype(int) if neighbours else np.zeros(0, dtype=int)
        keep = vs != us
        n = len(self.states)
        pairs = np.unique(np.maximum(vs[keep], us[keep]) * n + np.minimum(vs[keep], us[keep]))
        high, low = pairs // n, pairs % n
        costs = distance(self.states[high], self.states[low], self.weights, self.wraps)
        self.roadmap.connect(high, low, costs)
        self.sets.union_edges(high, low)
        self.counters.vertices = len(self.states)
        self.counters.edges = self.roadmap.edge_count
        return ids

    def _check_states(self, qs: np.ndarray) -> np.ndarray:
        before = self.checker.stats.time
        free = self.checker.are_free(qs)
        self.counters.time_collision += self.checker.stats.time - before
        self.counters.state_checks += len(qs)
        return free

    def _add_goal(self, q: np.ndarray) -> None:
        if self._check_states(q[None])[0]:
            [v] = self._add_vertices(q[None], np.ones(1, dtype=int))
            self.goal_ids.append(v)
            self.counters.goals = len(self.goal_ids)

    # --- edges and search -------------------------------------------------------------------

    def _edges_valid(self, edges: list[tuple[int, int]], resolution: float) -> list[bool]:
        """Check edges at ``resolution``, all of them in one batch of interior states."""
        points, owners = [], []
        for k, (u, v) in enumerate(edges):
            inner = edge_points(
                self.states[u], self.states[v], resolution, self.weights, self.wraps
            )[1:-1]
            points.append(inner)
            owners.append(np.full(len(inner), k))
        self.counters.edge_checks += len(edges)
        if not points or not sum(len(p) for p in points):
            return [True] * len(edges)
        free = self._check_states(np.concatenate(points))
        owner = np.concatenate(owners)
        bad = np.zeros(len(edges), dtype=bool)
        np.logical_or.at(bad, owner[~free], True)
        return (~bad).tolist()

    def _search(self, best: float) -> tuple[list[int], float] | None:
        """The best valid path costing less than ``best``, checking its edges lazily."""
        root = self.sets.find(0)
        if not any(self.sets.find(g) == root for g in self.goal_ids):
            return None
        goals = np.zeros(len(self.states), dtype=bool)
        goals[self.goal_ids] = True
        goal_states = self.states[self.goal_ids]
        heuristic = np.min(
            [distance(self.states, g, self.weights, self.wraps) for g in goal_states], axis=0
        )
        roadmap = self.roadmap
        while True:
            start = perf_counter()
            found = roadmap.shortest_path(0, goals, heuristic, best)
            self.counters.time_search += perf_counter() - start
            self.counters.searches += 1
            if found is None:
                return None
            path, edges, cost = found
            unknown = [e for e in edges if not roadmap.is_checked(e)]
            valid = self._edges_valid([roadmap.endpoints(e) for e in unknown], self.resolution)
            for e, ok in zip(unknown, valid, strict=True):
                if ok:
                    roadmap.mark_valid(e)
                else:
                    roadmap.remove_edge(e)
                    self.counters.invalid_edges += 1
            if not all(valid):
                continue
            # Accept only what a four times finer check confirms.
            pairs = list(itertools.pairwise(path))
            fine = self._edges_valid(pairs, self.resolution / VERIFY_FACTOR)
            if all(fine):
                return path, cost
            for e, ok in zip(edges, fine, strict=True):
                if not ok:
                    roadmap.remove_edge(e)
                    self.counters.invalid_edges += 1

    # --- the loop -----------------------------------------------------------------------

    def run(self, budget: Budget, rng: np.random.Generator) -> EngineOutcome:
        t0 = perf_counter()
        deadline = t0 + budget.time if budget.time is not None else np.inf
        cap = budget.max_samples if budget.max_samples is not None else np.iinfo(np.int64).max
        self._add_vertices(self.start[None], np.zeros(1, dtype=int))
        for goal in self.goal_source.initial(rng):
            self._add_goal(np.asarray(goal, dtype=float))
        best_cost = np.inf
        best_path: list[int] | None = None
        trace: list[CostPoint] = []
        initial_time: float | None = None
        rho_goal = self.goal_source.probability
        searched_at = 0
        while self.counters.samples < cap and perf_counter() < deadline:
            n = int(min(self.batch, cap - self.counters.samples))
            start = perf_counter()
            goal_slots = int((rng.random(n) < rho_goal).sum()) if rho_goal > 0 else 0
            if not self.goal_ids and rho_goal > 0:
                goal_slots = max(goal_slots, 1)
            qs, tags = self.sampler.sample(rng, n - goal_slots)
            self.counters.time_sampling += perf_counter() - start
            self.counters.samples += n
            for _ in range(goal_slots):
                drawn = self.goal_source.draw(rng)
                if drawn is not None:
                    self._add_goal(drawn)
            free = self._check_states(qs)
            if free.any():
                self._add_vertices(qs[free], tags[free])
            # Search when the roadmap has grown by a share of its size since the last
            # search (every batch while there is no solution): a count, so runs repeat.
            due = best_path is None or len(self.states) - searched_at >= SEARCH_GROWTH * len(
                self.states
            )
            if self.goal_ids and due:
                searched_at = len(self.states)
                found = self._search(best_cost)
                if found is not None and found[1] < best_cost:
                    best_path, best_cost = found
                    now = perf_counter() - t0
                    if initial_time is None:
                        initial_time = now
                    trace.append(CostPoint(time=now, cost=best_cost, samples=self.counters.samples))
        self.counters.time_total = perf_counter() - t0
        path = self.states[best_path] if best_path is not None else None
        return EngineOutcome(
            path,
            float(best_cost) if best_path is not None else None,
            trace,
            self.counters,
            initial_time,
            self.states[:, :2].copy(),
        )
