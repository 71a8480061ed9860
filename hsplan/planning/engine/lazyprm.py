"""LazyPRM* (Hauser 2015), numpy-native, with pluggable sampler, connector and goal source.

As OMPL's LazyPRMstar behaves: vertices are collision-checked when added; edges are added
unchecked between a new vertex and its k = ceil(k_rrg log(n + 1)) nearest neighbours (within
``max_edge``, if set), and are checked only when they lie on a candidate shortest path from the
start to a goal. An invalid edge is removed and the search repeats; results are cached. The
planner is anytime: it keeps adding samples and searching (pruned by the best cost so far)
until the budget ends, recording every improvement. Each new best path is re-checked at a
resolution four times finer before it is accepted.

What keeps it fast when the world grows (a walled flat, where most candidate paths cross a
wall): an optional edge filter drops, before they enter the roadmap, the candidate edges that
certainly collide (the base inside a wall, :mod:`hsplan.world.floor`); the candidate path's edges are checked together in bisection order and the check stops
at the first collision (:mod:`hsplan.planning.engine.edges`); the search is incremental (LPA*,
:mod:`hsplan.planning.engine.lpastar`), so after the invalid edges are removed, or new vertices
arrive, it repairs the last search instead of starting over.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from time import perf_counter
from typing import Protocol

import numpy as np

from hsplan.interrupt import stop_on_signals
from hsplan.planning.engine import edges, graph, lpastar, nn
from hsplan.planning.engine.arrays import GrowingArray
from hsplan.planning.engine.graph import Components, Roadmap
from hsplan.planning.engine.informed import InformedSampler
from hsplan.planning.engine.lpastar import IncrementalSearch
from hsplan.planning.engine.parts import Connector, GoalSource, Sampler
from hsplan.planning.result import Budget, CostPoint, Counters, Observer, Progress, StopReason
from hsplan.robot.drive import Drive
from hsplan.robot.metric import distance
from hsplan.world import floor
from hsplan.world.collision import CheckStats

#: Factor between the planner's edge resolution and the final re-check's.
VERIFY_FACTOR = 4
#: Once a solution exists, search again when the roadmap grew by this share of its size...
SEARCH_GROWTH = 0.02
#: ... and enough samples were drawn since the last search to pay for it: this many vertex
#: expansions of graph search per sample drawn. A search that must certify a best path over
#: a large roadmap expands most of it; without this, search would outgrow sampling and
#: collision checking as the roadmap grows. Expansions are counted, not timed, so runs repeat.
SEARCH_EXPANSIONS_PER_SAMPLE = 4.0


class EdgeFilter(Protocol):
    """Finds candidate edges that certainly collide before any check
    (:class:`~hsplan.world.floor.SolidFloor`)."""

    def blocked_edges(
        self, a: np.ndarray, b: np.ndarray, steps: np.ndarray, stride: int
    ) -> np.ndarray: ...


#: Until a warm run's first solution, the recalled edges no check has seen cost this many
#: times their length in the search, so that the first path prefers edges an earlier run
#: checked (l2_house, coupled, a second target: median first solution 0.35 s at 1.0, 0.19 s
#: at 1.3 and at 2.0). The true costs return once a path is found, or as each edge is checked.
RECALL_INFLATION = 1.3
#: Searches of a recalled roadmap done with a fresh A* before the incremental search starts
#: (at the first solution, or after these many): few searches are cheaper as A*, many as LPA*.
RECALL_ASTAR_SEARCHES = 12
#: Those A* searches weigh the heuristic by this (weighted A*): their path costs at most this
#: times the shortest under the searched costs, and expands about half the vertices
#: (l2_house: 14k instead of 24k of 37k). Later searches are LPA*'s, with the plain heuristic.
RECALL_INFLATION_H = RECALL_INFLATION

#: Before a warm run's first path, a vertex that has lost this many edges to collisions has
#: its other unchecked edges checked together, up to this many, shortest first
#: (:meth:`LazyPRMStar._settle_ends`).
SETTLE_LOSSES = 2
SETTLE_EDGES = 64

#: The edge filter looks at every this-many-th state of the edge check (5 cm of base travel
#: at the default resolution).
FILTER_SPACING = 0.05


class StateChecker(Protocol):
    """What the engine needs of a collision checker (:class:`~hsplan.world.CollisionChecker`)."""

    stats: CheckStats

    def are_free(self, qs: np.ndarray) -> np.ndarray: ...


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel of the engine, once per process."""
    graph.warm_up()
    lpastar.warm_up()
    nn.warm_up()
    floor.warm_up()


@dataclass(frozen=True)
class RoadmapMemory:
    """What a run learnt about its world, for a later run in the same one (the next step of a
    task, or a roadmap file): its vertices and its live edges with their costs and what their
    checks found. Edges found colliding are gone from it. Not kept: which vertex was the start
    or a goal (their configurations stay, as plain vertices), region tags, the search."""

    states: np.ndarray  #: (n, dof) collision-free configurations
    edges: np.ndarray  #: (m, 2) int64 pairs of rows of ``states``, lower first
    costs: np.ndarray  #: (m,) each edge's cost (the metric, or a drive's motion)
    valid: np.ndarray  #: (m,) bool: found free at the edge resolution
    fine: np.ndarray  #: (m,) bool: confirmed at the verification resolution too
    #: (n,) bool: vertices to check again before a path may use them (near an obstacle added
    #: or moved since they were checked: :func:`hsplan.planning.changes.refresh`); None: none
    suspect: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.states)

    def with_edges(
        self, keep: np.ndarray, valid: np.ndarray | None = None, fine: np.ndarray | None = None
    ) -> RoadmapMemory:
        """This roadmap with only the edges ``keep`` (a mask or indices) and, optionally,
        new edge flags over the kept edges (``fine`` only where ``valid``)."""
        valid = np.asarray(self.valid)[keep] if valid is None else valid
        fine = np.asarray(self.fine)[keep] if fine is None else fine
        return RoadmapMemory(
            self.states,
            np.asarray(self.edges)[keep],
            np.asarray(self.costs)[keep],
            valid,
            fine & valid,
            self.suspect,
        )

    def without_vertices(self, drop: np.ndarray) -> RoadmapMemory:
        """This roadmap without the vertices ``drop`` (a mask) and their edges; rows renumbered."""
        keep_vertex = ~np.asarray(drop, dtype=bool)
        if keep_vertex.all():
            return self
        edges = np.asarray(self.edges)
        keep_edge = keep_vertex[edges[:, 0]] & keep_vertex[edges[:, 1]]
        index = np.cumsum(keep_vertex) - 1  # old row -> new row
        return RoadmapMemory(
            self.states[keep_vertex],
            index[edges[keep_edge]],
            np.asarray(self.costs)[keep_edge],
            np.asarray(self.valid)[keep_edge],
            np.asarray(self.fine)[keep_edge],
            None if self.suspect is None else self.suspect[keep_vertex],
        )


@dataclass
class EngineOutcome:
    """What the engine found; the planner wraps it into a PlanResult."""

    path: np.ndarray | None  #: (k, dof) waypoints, start first, a goal last
    cost: float | None
    trace: list[CostPoint]
    counters: Counters
    initial_time: float | None
    vertex_xy: np.ndarray | None = None  #: base positions of all vertices, for plots
    vertex_tags: np.ndarray | None = None  #: region tag of every vertex (sampler's tags)
    stopped_by: StopReason = "time"  #: why the run ended
    memory: RoadmapMemory | None = None  #: the roadmap, for a later run in the same world


class LazyPRMStar:
    """The engine. ``resolution`` is the edge-check step in the metric's units.

    ``search`` is ``"incremental"`` (LPA*, the default) or ``"astar"`` (a fresh A* after every
    change, as before the incremental search; kept for comparison).
    """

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
        search: str = "incremental",
        edge_filter: EdgeFilter | None = None,
        start_tag: int = 0,
        goal_tag: int = 1,
        informed: bool = False,
        drive: Drive | None = None,
        memory: RoadmapMemory | None = None,
        memory_tags: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        if search not in ("incremental", "astar"):
            raise ValueError(f"search must be 'incremental' or 'astar', not {search!r}")
        warm_up()
        self.start_tag = start_tag
        self.goal_tag = goal_tag
        self.checker = checker
        #: Certificates of edge pieces free of collision, where the checker gives them
        #: (:mod:`hsplan.world.motion_certificates`): the states they prove free go unchecked.
        certifier = getattr(checker, "certifier", None)
        self._certify = certifier.free_segments if certifier is not None else None
        #: How the base moves between vertices (None: straight, a holonomic base). Edges cost
        #: and are checked as that motion; the heuristic stays Eq. 3, a lower bound of it.
        self.drive = drive if drive is not None and not drive.straight else None
        self.start = np.asarray(start, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        #: Informed sampling after the first solution (:mod:`hsplan.planning.engine.informed`).
        self.informed = InformedSampler(sampler, start, weights, wraps) if informed else None
        self.sampler: Sampler = self.informed if self.informed is not None else sampler
        self.connector = connector
        self.goal_source = goals
        #: Samples moved onto the checker's path constraint (keep level), if it has one: the
        #: arm joints only, so that a harmonious sample keeps its region.
        constraint = getattr(checker, "constraint", None)
        self.project: Callable[[np.ndarray], np.ndarray] | None = (
            constraint.project if constraint is not None else None
        )
        self.resolution = resolution
        self.batch = batch
        self.edge_filter = edge_filter
        self.roadmap = Roadmap()
        self.incremental = search == "incremental"
        #: A recalled roadmap is searched with a fresh A* until the first solution, and the
        #: incremental search starts then: LPA*'s first search over tens of thousands of
        #: recalled vertices costs about a neighbour count times an A*'s (each expansion
        #: updates every neighbour's lookahead over its own neighbours), and the first
        #: solution restarts it anyway.
        self._lpa_deferred = self.incremental and memory is not None and len(memory) > 0
        self._solved = False  #: a first path was found
        if self._lpa_deferred:
            self.incremental = False
        self.sets = Components()
        self._states = GrowingArray(len(start))
        self._tags = GrowingArray(1)
        self._h = GrowingArray(1)  #: metric distance of every vertex to its nearest goal
        self.goal_ids: list[int] = []
        self.counters = Counters()
        #: A roadmap of an earlier run in this world, added after the start (on the clock);
        #: ``memory_tags`` gives its vertices' region tags (default: the start's tag).
        self.memory = memory
        self.memory_tags = memory_tags
        #: The start's vertex: after the recalled roadmap's, which keep their rows.
        self.start_id = len(memory) if memory is not None else 0
        self.lpa = IncrementalSearch(self.roadmap, self.start_id)
        #: Recalled unchecked edges are searched at RECALL_INFLATION times their cost until
        #: checked or the first solution: which of the recalled edges (ids 0 .. m - 1) still
        #: are, and their true costs.
        self._inflated = np.zeros(0, dtype=bool)
        self._true_costs = np.zeros(0)
        #: Recalled vertices to check before a path uses them, and those found colliding
        #: (their edges are removed when a path meets them; new edges to them likewise).
        self._suspect = np.zeros(0, dtype=bool)
        self._dead = np.zeros(0, dtype=bool)
        self._losses: dict[int, int] = {}  #: edges found colliding, per vertex (warm runs)

    @property
    def states(self) -> np.ndarray:
        """Configurations of all vertices (n, dof), by vertex index."""
        return self._states.view()

    def retag(self, tags: np.ndarray) -> np.ndarray:
        """New region tags of every vertex so far but the goals, which keep ``goal_tag`` (the
        harmonious planner's prelude); the tags now held."""
        held = np.asarray(tags, dtype=np.int64).copy()
        held[self.goal_ids] = self.goal_tag
        self._tags.view()[:, 0] = held
        return held

    # --- building the roadmap ---------------------------------------------------------------

    def _add_vertices(self, states: np.ndarray, tags: np.ndarray) -> list[int]:
        first = len(self.states)
        start = perf_counter()
        neighbours = self.connector.add(states, tags, first)
        self.counters.time_nearest += perf_counter() - start
        self._states.extend(states)
        self._tags.extend(np.asarray(tags, dtype=float)[:, None])
        h = self._heuristic(states)
        self._h.extend(h[:, None])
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
        a, b = self.states[high], self.states[low]
        pieces = self.drive.pieces(a, b) if self.drive is not None and len(a) else None
        costs = distance(a, b, self.weights, self.wraps) if pieces is None else pieces.cost
        if self.edge_filter is not None and len(high):
            # Edges through a wall never enter the roadmap: each would otherwise cost a
            # graph search when it first lies on a candidate path.
            start = perf_counter()
            stride = max(1, int(FILTER_SPACING / self.resolution))
            if pieces is None:
                steps = edges.steps_of(costs, self.resolution)
                keep = ~self.edge_filter.blocked_edges(a, b, steps, stride)
            else:  # each straight piece of the motion
                keep = np.ones(len(a), dtype=bool)
                for j in range(pieces.corners.shape[1] - 1):
                    p, q = pieces.corners[:, j], pieces.corners[:, j + 1]
                    steps = edges.steps_of(
                        distance(p, q, self.weights, self.wraps), self.resolution
                    )
                    keep &= ~self.edge_filter.blocked_edges(p, q, steps, stride)
            high, low, costs = high[keep], low[keep], costs[keep]
            self.counters.edges_rejected += int(len(keep) - keep.sum())
            self.counters.time_collision += perf_counter() - start
        edge_ids = self.roadmap.connect(high, low, costs)
        self.sets.union_edges(high, low)
        if self.incremental:
            self.lpa.add_vertices(h)
            self.lpa.edges_added(edge_ids)
        self.counters.vertices = len(self.states)
        self.counters.edges = self.roadmap.edge_count
        return ids

    def _check_states(self, qs: np.ndarray) -> np.ndarray:
        before = self.checker.stats.time
        free = self.checker.are_free(qs)
        self.counters.time_collision += self.checker.stats.time - before
        self.counters.state_checks += len(qs)
        return free

    def _heuristic(self, qs: np.ndarray) -> np.ndarray:
        """Metric distance from each of ``qs`` (n, dof) to the nearest goal (0 without goals)."""
        if not self.goal_ids:
            return np.zeros(len(qs))
        goals = self.states[self.goal_ids]
        return distance(qs[:, None, :], goals[None], self.weights, self.wraps).min(axis=1)

    def _add_goal(self, q: np.ndarray) -> None:
        if self._check_states(q[None])[0]:
            [v] = self._add_vertices(q[None], np.full(1, self.goal_tag))
            # Every vertex's distance to its nearest goal, kept: a new goal lowers it only
            # where it is nearer (one distance per vertex, not one per vertex and goal).
            h = self._h.view()[:, 0]
            to_new = distance(self.states, q, self.weights, self.wraps)
            h[:] = to_new if not self.goal_ids else np.minimum(h, to_new)
            self.goal_ids.append(v)
            self.counters.goals = len(self.goal_ids)
            if self.informed is not None and np.isfinite(self.informed.cost):
                self.informed.update(self.informed.cost, self.states[self.goal_ids])
            if self.incremental:  # the heuristic changed everywhere: restart the search
                self.lpa.set_goals(np.array(self.goal_ids), h)

    def _recall(self, memory: RoadmapMemory) -> None:
        """Put an earlier run's roadmap in as it was: its vertices (rows 0 .. n - 1) and live
        edges with their costs and verdicts, without a neighbour query or a check; the start
        and the goals then connect to it as new vertices do."""
        states = np.asarray(memory.states, dtype=float)
        n = len(states)
        if not n:
            return
        tags = (
            self.memory_tags(states) if self.memory_tags is not None else np.full(n, self.start_tag)
        )
        start = perf_counter()
        self.connector.register(states, tags, 0)
        self.counters.time_nearest += perf_counter() - start
        self._states.extend(states)
        self._tags.extend(np.asarray(tags, dtype=float)[:, None])
        h = np.zeros(n)
        self._h.extend(h[:, None])
        self.roadmap.add_vertices(n)
        self.sets.add(n)
        low, high = memory.edges[:, 0].astype(np.int64), memory.edges[:, 1].astype(np.int64)
        costs = np.asarray(memory.costs, dtype=float)
        valid = np.asarray(memory.valid, dtype=bool)
        edge_ids = self.roadmap.connect(high, low, np.where(valid, costs, costs * RECALL_INFLATION))
        self._inflated, self._true_costs = ~valid, costs
        self._suspect = (
            np.zeros(n, dtype=bool)
            if memory.suspect is None
            else np.asarray(memory.suspect, dtype=bool).copy()
        )
        self._dead = np.zeros(n, dtype=bool)
        self.roadmap.mark_valid_many(edge_ids[valid])
        self.roadmap.mark_fine_many(edge_ids[np.asarray(memory.fine, dtype=bool) & valid])
        self.sets.union_edges(high, low)
        if self.incremental:
            self.lpa.add_vertices(h)
            self.lpa.edges_added(edge_ids)
        self.counters.recalled = n
        self.counters.vertices = len(self.states)
        self.counters.edges = self.roadmap.edge_count

    def memory_of(self) -> RoadmapMemory:
        """This run's roadmap as a :class:`RoadmapMemory`."""
        self._deflate_all()
        lower, higher, alive, checked, fine, costs = self.roadmap.edge_table()
        suspect = np.zeros(len(self.states), dtype=bool)
        suspect[: len(self._suspect)] = self._suspect | self._dead
        return RoadmapMemory(
            self.states.copy(),
            np.column_stack([lower, higher]).astype(np.int64)[alive],
            costs[alive],
            checked[alive],
            (fine & checked)[alive],
            suspect if suspect.any() else None,
        )

    def _deflate(self, edge_ids: list[int]) -> None:
        """Give recalled edges back their true cost (checked, or a path found)."""
        ids = np.asarray(edge_ids, dtype=np.int64)
        ids = ids[ids < len(self._inflated)]
        known = ids[self._inflated[ids]]
        if not len(known):
            return
        self._inflated[known] = False
        self.roadmap.set_costs(known, self._true_costs[known])
        if self.incremental:  # a cost that fell: as an edge added
            self.lpa.edges_added(known)

    def _deflate_all(self) -> None:
        """Every recalled edge at its true cost (the search is not told: restart it)."""
        if self._inflated.any():
            known = np.flatnonzero(self._inflated)
            self._inflated[known] = False
            self.roadmap.set_costs(known, self._true_costs[known])

    def _start_incremental(self) -> None:
        """Start the deferred incremental search over the roadmap as it is now."""
        self._lpa_deferred = False
        self.incremental = True
        self.lpa.add_vertices(self._h.view()[:, 0])
        if self.goal_ids:
            self.lpa.set_goals(np.array(self.goal_ids), self._h.view()[:, 0])

    # --- edges and search -------------------------------------------------------------------

    def _check_edges(
        self, edge_ids: list[int], resolution: float, *, abort: bool = True
    ) -> np.ndarray:
        """Verdicts (VALID / INVALID / UNKNOWN) of roadmap edges checked together at
        ``resolution``, stopping at the first level that finds one invalid (``abort``; else
        each edge decided)."""
        self.counters.edge_checks += len(edge_ids)
        ends = np.array([self.roadmap.endpoints(e) for e in edge_ids], dtype=np.int64)
        start = perf_counter()  # the checks and the certificates alike
        check = edges.check_edges(
            self.checker.are_free,
            self.states[ends[:, 0]],
            self.states[ends[:, 1]],
            resolution,
            self.weights,
            self.wraps,
            abort=abort,
            drive=self.drive,
            certify=self._certify,
        )
        self.counters.time_collision += perf_counter() - start
        self.counters.state_checks += check.states_checked
        self.counters.edge_states += check.states_checked
        self.counters.edge_states_saved += check.states_saved
        self.counters.edge_states_certified += check.states_certified
        return check.verdicts

    def _settle_vertices(self, path: list[int]) -> bool:
        """Check the recalled vertices of ``path`` that are suspect (near an obstacle added or
        moved since they were checked); remove every edge of those that collide, and of those
        found colliding before (new edges reach them too). Whether the path lost an edge."""
        recalled = len(self._suspect)
        on = [v for v in path if v < recalled and (self._suspect[v] or self._dead[v])]
        if not on:
            return False
        todo = [v for v in on if self._suspect[v]]
        dead: list[int] = []
        if todo:
            free = self._check_states(self.states[todo])
            self._suspect[todo] = False
            dead = np.asarray(todo)[~free].tolist()
            self._dead[dead] = True
        if dead:
            # A colliding vertex's suspect neighbours likely stand in the same obstacle: check
            # them now, together, rather than one search each.
            near: set[int] = set()
            for v in dead:
                near.update(
                    u for u in self.roadmap.neighbours(v) if u < recalled and self._suspect[u]
                )
            if near:
                rows = sorted(near)
                free = self._check_states(self.states[rows])
                self._suspect[rows] = False
                more = np.asarray(rows)[~free].tolist()
                self._dead[more] = True
                on += more
        lost = False
        for v in on:
            if self._dead[v]:
                for e in self.roadmap.incident(v):
                    self._remove(e)
                    lost = True
        return lost

    def _settle_ends(self, edge: int) -> None:
        """After ``edge`` was found colliding, on a recalled roadmap before the first path:
        check together all the unchecked edges of an end that is a goal, or that has now lost
        :data:`SETTLE_LOSSES` edges (the shortest :data:`SETTLE_EDGES` of them). Some vertices
        lose most of their edges to collisions: a goal configuration (the arm in the target's
        furniture) among recalled vertices planned for another target; a vertex whose arm
        posture its neighbours' cannot reach without meeting the robot itself or the
        furniture. The search would otherwise find those edges colliding one per search: 47
        searches before the first path on l2_house (harmonious) without the goals' rule, 2
        with it; 23 searches over a tenth query's 134,000 vertices (0.05 s each) in one
        apartment without the second rule, 6 with it. Runs without a recalled roadmap search
        as before."""
        if not self.counters.recalled or self._solved:
            return
        roadmap = self.roadmap
        for v in roadmap.endpoints(edge):
            self._losses[v] = self._losses.get(v, 0) + 1
            goal = v in self.goal_ids
            if not goal and self._losses[v] != SETTLE_LOSSES:
                continue
            todo = [e for e in roadmap.incident(v) if not roadmap.is_checked(e)]
            if len(todo) < 2:
                continue
            if not goal:
                ids = np.asarray(todo, dtype=np.int64)
                todo = ids[np.argsort(roadmap.costs(ids), kind="stable")][:SETTLE_EDGES].tolist()
            verdicts = self._check_edges(todo, self.resolution, abort=False)
            for e, verdict in zip(todo, verdicts.tolist(), strict=True):
                if verdict == edges.VALID:
                    roadmap.mark_valid(e)
                    self._deflate([e])
                else:
                    self._remove(e)

    def _remove(self, edge: int) -> None:
        self.roadmap.remove_edge(edge)
        if self.incremental:
            self.lpa.edge_removed(edge)
        self.counters.invalid_edges += 1

    def _expansions(self) -> int:
        return self.lpa.expansions + self.roadmap.expansions  # the one in use, or both in turn

    def _shortest(self, best: float) -> tuple[list[int], list[int], float] | None:
        start = perf_counter()
        if self.incremental:
            found = self.lpa.shortest_path(best)
        else:
            goals = np.zeros(len(self.states), dtype=bool)
            goals[self.goal_ids] = True
            found = self.roadmap.shortest_path(
                self.start_id,
                goals,
                self._h.view()[:, 0] * (RECALL_INFLATION_H if self._lpa_deferred else 1.0),
                best,
            )
        self.counters.time_search += perf_counter() - start
        self.counters.searches += 1
        if self._lpa_deferred and self.counters.searches >= RECALL_ASTAR_SEARCHES:
            self._start_incremental()
        return found

    def _search(self, best: float, deadline: float) -> tuple[list[int], float] | None:
        """The best valid path costing less than ``best``, checking its edges lazily; None
        if there is none, or the deadline [s, perf_counter] passes first."""
        root = self.sets.find(self.start_id)
        if not any(self.sets.find(g) == root for g in self.goal_ids):
            return None
        roadmap = self.roadmap
        while perf_counter() < deadline:
            found = self._shortest(best)
            if found is None:
                return None
            path, path_edges, cost = found
            if (self._suspect.any() or self._dead.any()) and self._settle_vertices(path):
                continue
            unknown = [e for e in path_edges if not roadmap.is_checked(e)]
            if unknown:
                verdicts = self._check_edges(unknown, self.resolution)
                for e, verdict in zip(unknown, verdicts.tolist(), strict=True):
                    if verdict == edges.VALID:
                        roadmap.mark_valid(e)
                        self._deflate([e])
                    elif verdict == edges.INVALID:
                        self._remove(e)
                        self._settle_ends(e)
                if (verdicts != edges.VALID).any():
                    continue
            # Accept only what a four times finer check confirms.
            unconfirmed = [e for e in path_edges if not roadmap.is_fine(e)]
            if unconfirmed:
                fine = self._check_edges(unconfirmed, self.resolution / VERIFY_FACTOR)
                for e, verdict in zip(unconfirmed, fine.tolist(), strict=True):
                    if verdict == edges.VALID:
                        roadmap.mark_fine(e)
                    elif verdict == edges.INVALID:
                        self._remove(e)
                if (fine != edges.VALID).any():
                    continue
            if self._inflated.any():  # what the path costs, not what the search weighed
                cost = float(self.roadmap.costs(np.asarray(path_edges)).sum())
            return path, cost
        return None

    def _grow(self, rng: np.random.Generator, n: int) -> None:
        """One batch of ``n`` draws: samples (onto the path constraint, if any) and goals, the
        free samples added with their edges."""
        start = perf_counter()
        rho_goal = self.goal_source.probability  # 0 once the source has all its goals
        goal_slots = int((rng.random(n) < rho_goal).sum()) if rho_goal > 0 else 0
        if not self.goal_ids and rho_goal > 0:
            goal_slots = max(goal_slots, 1)
        qs, tags = self.sampler.sample(rng, n - goal_slots)
        if self.project is not None:  # onto the path constraint (base cell kept)
            qs = self.project(qs)
        self.counters.time_sampling += perf_counter() - start
        self.counters.samples += n
        for _ in range(goal_slots):
            start = perf_counter()
            drawn = self.goal_source.draw(rng)
            self.counters.time_goals += perf_counter() - start
            if drawn is not None:
                self._add_goal(drawn)
        free = self._check_states(qs)
        if free.any():
            self._add_vertices(qs[free], tags[free])

    # --- the loop -----------------------------------------------------------------------

    def run(
        self,
        budget: Budget,
        rng: np.random.Generator,
        started: float | None = None,
        observer: Observer | None = None,
        *,
        first_by: tuple[float, int] | None = None,
    ) -> EngineOutcome:
        """Plan within ``budget``. ``started`` (a ``perf_counter`` time, default now) is when
        the planner's clock started: the deadline and every reported time count from it, so
        that a planner's own preparation (region identification) is inside the budget.
        ``observer`` gets a :class:`Progress` after every batch. Ctrl-C (or SIGTERM, see
        :mod:`hsplan.interrupt`) ends planning after the current batch with the best
        path found so far (``stopped_by = "interrupt"``), as does a KeyboardInterrupt raised
        by the observer.
        ``first_by = (time, samples)`` gives up early (``stopped_by = "time"``) when no path
        exists at that ``perf_counter`` time or that many samples (``inf`` / a huge count:
        never), and otherwise plans on to the budget's end (a decoupled arm stage that may
        pick another goal base)."""
        t_engine = perf_counter()
        t0 = t_engine if started is None else started
        deadline = t0 + budget.time if budget.time is not None else np.inf
        cap = budget.max_samples if budget.max_samples is not None else np.iinfo(np.int64).max
        best_cost = np.inf
        best_path: list[int] | None = None
        trace: list[CostPoint] = []
        initial_time: float | None = None
        stopped_by: StopReason = "time"
        try:
            with stop_on_signals() as stop:
                if self.memory is not None:
                    self._recall(self.memory)
                self._add_vertices(self.start[None], np.full(1, self.start_tag))
                for goal in self.goal_source.initial(rng):
                    self._add_goal(np.asarray(goal, dtype=float))
                searched_at = 0
                sampled_at = 0
                search_work = 0
                recalled = bool(self.goal_ids) and self.counters.recalled > 0
                while True:
                    if stop:
                        stopped_by = "interrupt"
                        break
                    if self.counters.samples >= cap:
                        stopped_by = "samples"
                        break
                    if perf_counter() >= deadline:
                        stopped_by = "time"
                        break
                    if best_path is None and first_by is not None:
                        if perf_counter() >= first_by[0]:
                            stopped_by = "time"
                            break
                        if self.counters.samples >= first_by[1]:
                            stopped_by = "samples"
                            break
                    n = int(min(self.batch, cap - self.counters.samples))
                    if best_path is None and first_by is not None:
                        n = int(min(n, first_by[1] - self.counters.samples))
                    if recalled:
                        # A recalled roadmap may hold a path already: search it before the
                        # first batch (the same rng draws follow, one batch later).
                        recalled = False
                    else:
                        self._grow(rng, n)
                    # Search when the roadmap has grown by a share of its size since the last
                    # search (every batch while there is no solution): a count, so runs repeat.
                    due = best_path is None or (
                        len(self.states) - searched_at >= SEARCH_GROWTH * len(self.states)
                        and (self.counters.samples - sampled_at) * SEARCH_EXPANSIONS_PER_SAMPLE
                        >= search_work
                    )
                    if self.goal_ids and due:
                        searched_at = len(self.states)
                        sampled_at = self.counters.samples
                        before = self._expansions()
                        found = self._search(best_cost, deadline)
                        search_work = self._expansions() - before
                        if found is not None and found[1] < best_cost:
                            best_path, best_cost = found
                            now = perf_counter() - t0
                            if initial_time is None:
                                initial_time = now
                                self._solved = True
                            if self._inflated.any() or self._lpa_deferred:
                                # True costs from now on, and the incremental search over them.
                                self._deflate_all()
                                if self._lpa_deferred:
                                    self._start_incremental()
                                elif self.incremental:
                                    self.lpa.set_goals(
                                        np.array(self.goal_ids), self._h.view()[:, 0]
                                    )
                            if self.informed is not None:
                                self.informed.update(best_cost, self.states[self.goal_ids])
                            trace.append(
                                CostPoint(time=now, cost=best_cost, samples=self.counters.samples)
                            )
                            if budget.first:
                                stopped_by = "first"
                                break
                            if budget.cost is not None and best_cost <= budget.cost:
                                stopped_by = "cost"
                                break
                    if observer is not None:
                        observer(
                            Progress(
                                elapsed=perf_counter() - t0,
                                samples=self.counters.samples,
                                vertices=len(self.states),
                                goals=len(self.goal_ids),
                                best_cost=float(best_cost) if best_path is not None else None,
                                solutions=len(trace),
                            )
                        )
                if stop:  # a signal after the last check: still an interruption
                    stopped_by = "interrupt"
        except KeyboardInterrupt:
            stopped_by = "interrupt"
        c = self.counters
        end = perf_counter()
        c.time_total = end - t0
        c.time_setup = t_engine - t0
        c.expansions = self._expansions()
        known = c.time_collision + c.time_nearest + c.time_search + c.time_sampling + c.time_goals
        c.time_bookkeeping = max(0.0, end - t_engine - known)
        path = self.states[best_path] if best_path is not None else None
        if path is not None and self.drive is not None:  # every motion's corners, drivable
            path = self.drive.expand(path)
        return EngineOutcome(
            path,
            float(best_cost) if best_path is not None else None,
            trace,
            self.counters,
            initial_time,
            self.states[:, :2].copy(),
            self._tags.view()[:, 0].astype(np.int64),
            stopped_by=stopped_by,
            memory=self.memory_of(),
        )
