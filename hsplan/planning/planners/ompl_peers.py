"""OMPL's geometric planners as peers (``ompl:RRTConnect``, ``ompl:RRTstar``, ...), planning on
hsplan's collision checker, edge resolution and metric.

What OMPL sees. A ``RealVectorStateSpace`` of the robot's dimension in weight-scaled
coordinates ``y = w * q`` (``w`` the Eq. 3 weights), so that OMPL's Euclidean distance and
path length are the Eq. 3 metric. The informed samplers (InformedRRTstar, BITstar, AORRTC)
refuse compound spaces, so the heading and the continuous joints are plain bounded
coordinates over [-pi, pi] that do not wrap: a motion across +-pi goes the long way round,
which the Eq. 3 metric (measured on the circle) would not charge. That is what the peers pay
for one real vector space; hsplan's own planners wrap. The state validity checker is
:meth:`~hsplan.world.CollisionChecker.is_free` on one state (OMPL asks for one state at a
time); the motion validator checks an edge's interior states at the planner's
``resolution`` in bisection order, one batch of the checker per level, stopping at the first
collision: the same check as the LazyPRM* engine's. Both are Python callbacks, which costs
OMPL some speed against a C++ checker; the benchmark reports the check rate each achieved.

Results. Planning stops at the budget (time, or ``max_samples`` queries: a sample, for the
peers, is one call of the state or the motion validator, as RRT-style planners check a motion
per sample and never the sample alone), at the first solution with ``--first`` (RRTConnect and FMT always stop
there: they are not anytime), or at ``--cost``. The anytime planners' best cost is polled
(``bestCost``) in the termination condition at every iteration, which gives the initial time
and the cost trace (the bindings expose no intermediate-solution callback). PRMstar grows its
roadmap in a second thread, which cannot call into Python while the first holds the
interpreter, so it runs on OMPL's own timed condition in slices of ``slice`` seconds, and its
times are known to a slice. The returned waypoints are mapped back to configurations, segments
that cross +-pi in a wrapping entry are split where they do so (the same straight motion,
read the same way by hsplan), and the cost is recomputed in the project's metric.

Goals. ``goals: single`` aims at the problem's goal configuration (as every single-goal
planner); ``goals: multi`` gives OMPL a ``GoalStates`` region of ``max_goals`` configurations
drawn before planning, on the clock, from the target's inverse reachability map and IK, as the
multi-goal source draws them. RRTstar, InformedRRTstar, BITstar and FMT end at any of them
(they sample the region); RRTConnect and AORRTC grow their goal tree from the first and add the
others slowly, so they mostly end at the problem's goal; PRMstar refuses a region (its second
thread would add the goal states through the Python checker: a deadlock).

OMPL's console output is silenced, and the "leaked instance" lines its bindings print when
the interpreter exits are dropped (stderr is closed at exit once OMPL was imported). A missing
or broken OMPL install makes only these planners unavailable, with a message saying why.
"""

from __future__ import annotations

import atexit
import math
import os
import sys
from contextlib import suppress
from functools import cache
from itertools import pairwise
from time import perf_counter
from types import ModuleType
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from hsplan.errors import ConfigError
from hsplan.interrupt import StopRequest, stop_on_signals
from hsplan.planning.base import Planner, PlannerParams
from hsplan.planning.engine import edges
from hsplan.planning.engine.lazyprm import VERIFY_FACTOR, warm_up
from hsplan.planning.planners.goals import goal_set
from hsplan.planning.result import (
    Budget,
    CostPoint,
    Counters,
    Observer,
    PlanPath,
    PlanResult,
    PlanStatus,
    Progress,
    StopReason,
)
from hsplan.planning.simplify import DETERMINISTIC_ROUNDS, SimplifyOptions, SimplifyOutcome
from hsplan.problem import Problem
from hsplan.robot.metric import distance, path_length, wrap_angle

#: Motion checks OMPL's simplifier may make per round of a simplification without a clock.
MOTIONS_PER_ROUND = 20
#: Seconds between progress reports to an observer.
OBSERVE_EVERY = 0.1
#: Largest change of a wrapping entry along one segment of a returned path [rad]; longer
#: segments are split so that hsplan's shortest-way interpolation follows OMPL's straight one.
WRAP_SPLIT = np.pi / 2


@cache
def _ompl() -> tuple[ModuleType, ModuleType, ModuleType] | str:
    """OMPL's base, geometric and util modules, silenced; or why they cannot be imported."""
    try:
        from ompl import base, geometric, util
    except Exception as exc:  # missing, or broken (a bad wheel, a missing shared library)
        return f"{type(exc).__name__}: {exc}"
    util.noOutputHandler()
    atexit.register(_drop_exit_noise)
    return base, geometric, util


def ompl_unavailable() -> str | None:
    """Why OMPL cannot be used here, or None when it can."""
    found = _ompl()
    return found if isinstance(found, str) else None


def _modules() -> tuple[Any, Any, Any]:
    found = _ompl()
    if isinstance(found, str):
        raise ConfigError(
            f"the OMPL planners are unavailable: importing ompl failed ({found}); reinstall it "
            "with pip install 'ompl>=2.0' (hsplan's own planners do not need it)"
        )
    return found


def _drop_exit_noise() -> None:
    """Runs at interpreter exit: OMPL's bindings report leaked instances on stderr after
    this, which no user should see."""
    for stream in (sys.stdout, sys.stderr):
        with suppress(OSError, ValueError):
            stream.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)


class ScaledSpace:
    """Configurations ``q`` <-> OMPL's weight-scaled coordinates ``y = w * q``, with wrapping
    entries bounded to [-pi, pi] and not wrapped."""

    def __init__(
        self, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray, wraps: np.ndarray
    ) -> None:
        self.weights = np.asarray(weights, dtype=float)
        self.wraps = np.asarray(wraps, dtype=bool)
        self.lower = np.where(self.wraps, -np.pi, lower) * self.weights
        self.upper = np.where(self.wraps, np.pi, upper) * self.weights

    @property
    def dof(self) -> int:
        return len(self.weights)

    def scaled(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q, dtype=float) * self.weights

    def unscaled(self, y: np.ndarray) -> np.ndarray:
        """Configurations of scaled points, wrapping entries left unwrapped in [-pi, pi]."""
        return np.asarray(y, dtype=float) / self.weights

    def path(self, ys: np.ndarray) -> np.ndarray:
        """hsplan waypoints (wrapped) of OMPL's path ``ys`` (k, dof): segments moving a
        wrapping entry by more than WRAP_SPLIT are split along the same straight line."""
        qs = self.unscaled(ys)
        out = [qs[:1]]
        for a, b in pairwise(qs):
            turn = np.abs(b - a)[self.wraps]
            pieces = max(1, math.ceil(float(turn.max()) / WRAP_SPLIT)) if turn.size else 1
            t = np.arange(1, pieces + 1)[:, None] / pieces
            out.append(a + t * (b - a))
        path = np.concatenate(out)
        path[:, self.wraps] = wrap_angle(path[:, self.wraps])
        return path


class OMPLParams(PlannerParams):
    """Parameters every OMPL peer takes."""

    resolution: float = Field(
        default=0.01,
        ge=1e-4,
        le=1.0,
        description="Edge collision-check step in metric units (~[m]).",
    )
    goals: Literal["single", "multi"] = Field(
        default="single",
        description="The problem's goal configuration, or a GoalStates region of max_goals.",
    )
    max_goals: int = Field(
        default=10, ge=1, le=10_000, description="multi: goal configurations drawn before planning."
    )
    fine_motions: bool = Field(
        default=False,
        description="Check every motion at the re-check resolution (resolution / 4), as the "
        "engine confirms its solution edges; false: at resolution, like the engine's edges "
        "(the default but for AORRTC, whose own shortcuts need it).",
    )


class RangeParams(OMPLParams):
    range: float | None = Field(
        default=None,
        gt=0,
        le=1e4,
        description="Longest motion added at once, metric units; null: OMPL's default.",
    )


class AORRTCParams(RangeParams):
    fine_motions: bool = Field(
        default=True,
        description="Check every motion at the re-check resolution (resolution / 4): AORRTC "
        "shortcuts every solution with OMPL's simplifier, whose edges hug obstacles; false: at "
        "resolution (5 of 60 runs on p1-p6 then fail the final re-check).",
    )


class RRTstarParams(RangeParams):
    goal_bias: float | None = Field(
        default=None, ge=0, le=1, description="Share of samples at the goal; null: OMPL's."
    )
    rewire_factor: float | None = Field(
        default=None, gt=0, le=1e3, description="Multiplies the rewiring radius / k; null: OMPL's."
    )
    k_nearest: bool | None = Field(
        default=None, description="Rewire to the k nearest (true) or a radius; null: OMPL's."
    )


class BITstarParams(OMPLParams):
    samples_per_batch: int | None = Field(
        default=None, gt=0, le=1_000_000, description="Samples per batch; null: OMPL's (100)."
    )
    rewire_factor: float | None = Field(
        default=None,
        gt=0,
        le=1e3,
        description="Multiplies the connection radius / k; null: OMPL's.",
    )
    k_nearest: bool | None = Field(
        default=None, description="k-nearest (true) or radius connections; null: OMPL's."
    )
    pruning: bool | None = Field(default=None, description="Prune the graph; null: OMPL's.")


class PRMstarParams(OMPLParams):
    slice: float = Field(
        default=0.05,
        ge=0.001,
        le=10.0,
        description="[s] per solve call: PRM* is polled between calls (times known to this).",
    )

    @model_validator(mode="after")
    def _single_goal(self) -> PRMstarParams:
        if self.goals != "single":
            raise ValueError(
                "PRMstar takes goals: single only: with a goal region its second thread adds "
                "goal states through the Python collision checker, which deadlocks"
            )
        return self


class FMTParams(OMPLParams):
    num_samples: int | None = Field(
        default=None, gt=0, le=10_000_000, description="Samples of the batch; null: OMPL's (1000)."
    )
    radius_multiplier: float | None = Field(
        default=None, gt=0, le=1e3, description="Multiplies the connection radius; null: OMPL's."
    )
    nearest_k: bool | None = Field(
        default=None, description="k-nearest (true) or radius connections; null: OMPL's."
    )
    extended: bool | None = Field(
        default=None, description="Add samples while no path is found; null: OMPL's (true)."
    )


class OMPLPlanner(Planner):
    """One OMPL geometric planner run on hsplan's checker, resolution and metric."""

    ompl_name: ClassVar[str]
    #: (parameter, the OMPL planner's setter for it)
    setters: ClassVar[tuple[tuple[str, str], ...]] = ()
    #: whether it reports its best cost (``bestCost``), polled at every iteration
    polls_best: ClassVar[bool] = True
    #: whether it returns at its first solution by design (not anytime)
    stops_at_first: ClassVar[bool] = False
    #: whether it plans in a second thread (then it runs in slices on OMPL's timed condition)
    threaded: ClassVar[bool] = False

    def __init__(self, params: PlannerParams | None = None) -> None:
        _modules()  # an unusable OMPL is an error here, naming the cause
        super().__init__(params)

    @classmethod
    def unavailable(cls) -> str | None:
        reason = ompl_unavailable()
        return f"importing ompl failed ({reason})" if reason is not None else None

    def solve(
        self, problem: Problem, budget: Budget, seed: int, observer: Observer | None = None
    ) -> PlanResult:
        drive = problem.robot.drive.kind
        if drive != "holonomic":
            # OMPL's own non-holonomic spaces (Dubins, Reeds-Shepp) are car-like: a turning
            # radius, no turn in place, and no arm. The turn-drive-turn motion would be a
            # state space written in Python, called for every interpolated state, and the
            # informed planners need a metric whose informed set they can sample.
            raise ConfigError(
                f"planner '{self.name}' plans holonomic bases only, and robot "
                f"'{problem.robot.config.name}' drives {drive} (base.drive in its config): "
                "OMPL has no turn-in-place motion for a base with an arm. Use coupled, "
                "harmonious or decoupled, which plan its motion"
            )
        warm_up()  # the edge-check kernels, as for every planner
        run = _OMPLRun(self, problem, budget, seed, observer)
        return run.result()

    def simplify(
        self,
        problem: Problem,
        path: np.ndarray,
        options: SimplifyOptions,
        rng: np.random.Generator,
    ) -> SimplifyOutcome:
        """OMPL's own ``PathSimplifier.simplify`` (reduce vertices, shortcuts, B-spline
        smoothing, collapsing close vertices: what a user of OMPL gets) under the same time
        (held to it: ``atLeastOnce`` off),
        with motions checked as hsplan's simplifier checks them: the engine's edge check at
        the verification resolution. Its randomness is OMPL's generator, seeded at planning."""
        return _OMPLSimplification(problem, path, self.verification_resolution).run(options)


class _OMPLRun:
    """One OMPL planning run: the space, the callbacks, the stopping rule and the counters."""

    def __init__(
        self,
        planner: OMPLPlanner,
        problem: Problem,
        budget: Budget,
        seed: int,
        observer: Observer | None,
    ) -> None:
        ob, og, ou = _modules()
        self.planner, self.problem, self.budget, self.seed = planner, problem, budget, seed
        self.observer = observer
        params = planner.params
        assert isinstance(params, OMPLParams)
        self.params = params
        certifier = problem.checker.certifier
        self._certify = certifier.free_segments if certifier is not None else None
        self.started = perf_counter()
        self.deadline = self.started + budget.time if budget.time is not None else math.inf
        self.cap = budget.max_samples if budget.max_samples is not None else math.inf
        self.counters = Counters()
        self.trace: list[CostPoint] = []
        self.best = math.inf
        #: Whether OMPL's final solution was dropped for not joining the start to a goal.
        self.malformed = False
        self.stopped_by: StopReason = "time"
        self.stop = StopRequest()  #: set by Ctrl-C / SIGTERM while OMPL runs
        self.observed = self.started
        # Seeds: OMPL's generator (it refuses 0) and hsplan's (goal draws).
        ou.RNG.setSeed(seed % (2**32 - 1) + 1)
        rng = np.random.default_rng(seed)
        begin = perf_counter()
        self.goals = (
            goal_set(problem, params.max_goals, rng) if params.goals == "multi" else [problem.goal]
        )
        self.counters.time_goals = perf_counter() - begin
        self.space = ScaledSpace(problem.weights, problem.lower, problem.upper, problem.wraps)
        # OMPL's planners, unlike hsplan's engine (which confirms every edge of a solution at
        # the re-check resolution before it counts), never look at their solution's edges
        # again; AORRTC's own shortcuts hug obstacles, and edges valid at `resolution` then
        # fail the final re-check (5 of 60 AORRTC runs on p1-p6 at 3 s, none with this).
        self.motion_resolution = params.resolution / (VERIFY_FACTOR if params.fine_motions else 1)
        self._build(ob, og)
        self.counters.time_setup = perf_counter() - self.started

    # --- OMPL objects -----------------------------------------------------------------------

    def _build(self, ob: Any, og: Any) -> None:
        state_space, si, self.motion = _space_information(ob, self.space, self)
        pdef = ob.ProblemDefinition(si)
        pdef.addStartState(self._state(state_space, self.problem.start))
        if len(self.goals) == 1:
            goal = ob.GoalState(si)
            goal.setState(self._state(state_space, self.goals[0]))
        else:
            goal = ob.GoalStates(si)
            for q in self.goals:
                goal.addState(self._state(state_space, q))
        pdef.setGoal(goal)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = getattr(og, self.planner.ompl_name)(si)
        for key, setter in self.planner.setters:
            value = getattr(self.params, key)
            if value is not None:
                getattr(planner, setter)(value)
        planner.setProblemDefinition(pdef)
        planner.setup()
        # Held for the run: OMPL keeps raw pointers to some of them.
        self.ob, self.state_space, self.si, self.pdef, self.goal = ob, state_space, si, pdef, goal
        self.ompl_planner = planner

    def _state(self, state_space: Any, q: np.ndarray) -> Any:
        state = state_space.allocState()
        for i, value in enumerate(self.space.scaled(q)):
            state[i] = float(value)
        return state

    def q_of(self, state: Any) -> np.ndarray:
        dof = self.space.dof
        return self.space.unscaled(np.fromiter((state[i] for i in range(dof)), float, dof))

    def _is_valid(self, state: Any) -> bool:
        q = self.q_of(state)
        before = perf_counter()
        free = self.problem.checker.is_free(q)
        self.counters.time_collision += perf_counter() - before
        self.counters.samples += 1
        self.counters.state_checks += 1
        return bool(free)

    def check_motion(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The motion validator: ``b`` and the interior of the straight (unwrapped) edge."""
        c = self.counters
        before = perf_counter()
        c.samples += 1
        c.edge_checks += 1
        c.state_checks += 1
        valid = self.problem.checker.is_free(b)
        if valid:
            check = edges.check_edges(
                self.problem.checker.are_free,
                a[None],
                b[None],
                self.motion_resolution,
                self.space.weights,
                np.zeros(self.space.dof, dtype=bool),
                abort=True,
                certify=self._certify,  # the same checker as hsplan's planners
            )
            c.state_checks += check.states_checked
            c.edge_states += check.states_checked
            c.edge_states_saved += check.states_saved
            valid = bool(check.verdicts[0] == edges.VALID)
        if not valid:
            c.invalid_edges += 1
        c.time_collision += perf_counter() - before
        return valid

    # --- planning ---------------------------------------------------------------------------

    def _should_stop(self) -> bool:
        """The termination condition, polled by OMPL at every iteration."""
        now = perf_counter()
        if self.stop.requested:
            self.stopped_by = "interrupt"
            return True
        if self.planner.polls_best:
            cost = float(self.ompl_planner.bestCost().value())
            if cost < self.best - 1e-12:
                self._improved(cost, now)
        if self.observer is not None and now - self.observed >= OBSERVE_EVERY:
            self.observed = now
            self._observe(now)
        return self._over(now)

    def _over(self, now: float) -> bool:
        if self.best < math.inf and self.budget.first:
            self.stopped_by = "first"
            return True
        if self.budget.cost is not None and self.best <= self.budget.cost:
            self.stopped_by = "cost"
            return True
        if now >= self.deadline:
            self.stopped_by = "time"
            return True
        if self.counters.samples >= self.cap:
            self.stopped_by = "samples"
            return True
        return False

    def _improved(self, cost: float, now: float) -> None:
        self.best = cost
        self.trace.append(
            CostPoint(time=now - self.started, cost=cost, samples=self.counters.samples)
        )

    def _solution(self) -> np.ndarray | None:
        """OMPL's current solution path as scaled states (k, dof), from the start to a goal;
        None if it has none, or if its path does not join the start to a goal."""
        if not self.pdef.hasExactSolution():
            return None
        solution = self.pdef.getSolutionPath()
        dof = self.space.dof
        ys = np.array(
            [[solution.getState(k)[i] for i in range(dof)] for k in range(solution.getStateCount())]
        ).reshape(-1, dof)
        ends = solution_ends(self.space.unscaled(ys), self.problem.start, np.array(self.goals))
        if ends is None:
            return None
        return ys[::-1] if ends == "reversed" else ys

    def _observe(self, now: float) -> None:
        assert self.observer is not None
        self.observer(
            Progress(
                elapsed=now - self.started,
                samples=self.counters.samples,
                vertices=0,
                goals=len(self.goals),
                best_cost=self.best if self.best < math.inf else None,
                solutions=len(self.trace),
            )
        )

    def _solve(self) -> None:
        ob, planner = self.ob, self.ompl_planner
        if not self.planner.threaded:
            planner.solve(ob.PlannerTerminationCondition(self._should_stop))
            return
        assert isinstance(self.params, PRMstarParams)
        while True:
            now = perf_counter()
            if self._over(now) or self.stop.requested:
                if self.stop.requested:
                    self.stopped_by = "interrupt"
                return
            span = min(self.params.slice, self.deadline - now)
            planner.solve(ob.timedPlannerTerminationCondition(span))
            if self.pdef.hasExactSolution():
                cost = float(self.pdef.getSolutionPath().length())
                if cost < self.best - 1e-12:
                    self._improved(cost, perf_counter())
            if self.observer is not None:
                self._observe(perf_counter())

    def result(self) -> PlanResult:
        with stop_on_signals() as self.stop:
            self._solve()
        end = perf_counter()
        path = None
        cost = None
        ys = self._solution()
        self.malformed = ys is None and self.pdef.hasExactSolution()
        if ys is not None:
            waypoints = self.space.path(ys)
            waypoints[0] = self.problem.start  # exact, not a scaled round trip (ends checked)
            ends = np.array(self.goals)
            gaps = distance(ends, waypoints[-1], self.problem.weights, self.problem.wraps)
            waypoints[-1] = ends[int(np.argmin(gaps))]
            path = waypoints
            cost = path_length(waypoints, self.problem.weights, self.problem.wraps)
            if not self.trace or cost < self.trace[-1].cost - 1e-9:
                self._improved(cost, end)  # found at the end of solve (RRTConnect, FMT)
            self.trace[-1] = self.trace[-1].model_copy(update={"cost": cost})
            if self.planner.stops_at_first and self.stopped_by == "time" and end < self.deadline:
                self.stopped_by = "first"  # it returns at its first solution by design
        c = self.counters
        data = self.ob.PlannerData(self.si)
        self.ompl_planner.getPlannerData(data)
        c.vertices, c.edges = int(data.numVertices()), int(data.numEdges())
        c.time_total = end - self.started
        c.goals = len(self.goals)
        c.time_bookkeeping = max(0.0, c.time_total - c.time_collision - c.time_setup)
        found = path is not None
        message = "" if found else "no path found within the budget"
        if self.malformed:
            # OMPL 2.0's AORRTC can end with a solution that does not start at the start (seen:
            # goal -> x -> goal); it is never handed out, nor joined to the start unchecked.
            message = (
                f"{self.planner.name}'s solution did not run from the start to a goal (an OMPL "
                "bug) and was dropped: no valid path within the budget"
            )
        return PlanResult(
            scene=self.problem.name,
            robot=self.problem.robot.name,
            planner=self.planner.name,
            parameters=self.params.model_dump(),
            seed=self.seed,
            budget=self.budget,
            status=PlanStatus.SUCCESS if found else PlanStatus.TIMED_OUT,
            message=message,
            initial_solution_time=self.trace[0].time if found else None,
            final_cost=cost,
            cost_trace=self.trace if found else [],
            counters=c,
            path=PlanPath(joint_names=self.problem.robot.joint_names, waypoints=path.tolist())
            if path is not None
            else None,
            verification_resolution=self.params.resolution / VERIFY_FACTOR if found else None,
            stopped_by=self.stopped_by,
        )


def solution_ends(
    qs: np.ndarray, start: np.ndarray, goals: np.ndarray, tolerance: float = 1e-6
) -> str | None:
    """Whether an OMPL path's states ``qs`` (k, dof) run from ``start`` to one of ``goals``:
    "forward", "reversed" (from a goal to the start), or None (any other path: a planner
    that reports one has a bug, and the segment from the start to its first state was never
    checked). States match to ``tolerance`` in every coordinate (OMPL's scaled round trip
    is exact to about 1e-15)."""

    def same(a: np.ndarray, b: np.ndarray) -> bool:
        return bool(np.max(np.abs(a - b)) <= tolerance)

    if len(qs) < 2:
        return None
    if same(qs[0], start) and any(same(qs[-1], g) for g in goals):
        return "forward"
    if same(qs[-1], start) and any(same(qs[0], g) for g in goals):
        return "reversed"
    return None


class _OMPLSimplification:
    """A path handed to OMPL's ``PathSimplifier`` in the weight-scaled space of the peers.

    Wrapping entries are unwrapped along the path (``numpy.unwrap``) and bounded by the span
    they reach, so that OMPL's straight motions are the motions hsplan reads; on the way back
    a motion turning a wrapping entry by more than WRAP_SPLIT is split (:meth:`ScaledSpace.path`)
    and the entries are wrapped again.
    """

    def __init__(self, problem: Problem, path: np.ndarray, resolution: float) -> None:
        self.problem, self.resolution = problem, resolution
        unwrapped = np.array(path, dtype=float)
        wraps = problem.wraps
        unwrapped[:, wraps] = np.unwrap(unwrapped[:, wraps], axis=0)
        lower = np.where(wraps, unwrapped.min(axis=0) - np.pi, problem.lower)
        upper = np.where(wraps, unwrapped.max(axis=0) + np.pi, problem.upper)
        self.space = ScaledSpace(problem.weights, lower, upper, np.zeros_like(wraps))
        self.unwrapped = unwrapped
        self.raw = np.array(path, dtype=float)
        self.calls = 0

    def q_of(self, state: Any) -> np.ndarray:
        dof = self.space.dof
        q = self.space.unscaled(np.fromiter((state[i] for i in range(dof)), float, dof))
        return np.where(self.problem.wraps, wrap_angle(q), q)

    def _is_valid(self, state: Any) -> bool:
        return bool(self.problem.checker.is_free(self.q_of(state)))

    def check_motion(self, a: np.ndarray, b: np.ndarray) -> bool:
        """``b`` and the interior of the edge (wrap-aware: ``a`` and ``b`` come wrapped)."""
        self.calls += 1
        if not self.problem.checker.is_free(b):
            return False
        check = edges.check_edges(
            self.problem.checker.are_free,
            a[None],
            b[None],
            self.resolution,
            self.problem.weights,
            self.problem.wraps,
            abort=True,
        )
        return bool(check.verdicts[0] == edges.VALID)

    def run(self, options: SimplifyOptions) -> SimplifyOutcome:
        ob, og, _ = _modules()
        started = perf_counter()
        dof = self.space.dof
        state_space, si, motion = _space_information(ob, self.space, self)
        states = []
        for q in self.space.scaled(self.unwrapped):
            state = state_space.allocState()
            for i, value in enumerate(q):
                state[i] = float(value)
            states.append(state)
        geometric = og.PathGeometric(si, states)
        simplifier = og.PathSimplifier(si)
        if options.time is not None:
            # atLeastOnce=False: OMPL's first pass would otherwise run to its end whatever the
            # time (2-6 s for a 0.5 s budget on a PR2 path, through these Python callbacks).
            simplifier.simplify(geometric, options.time, False)
        else:  # no clock: a cap on motion checks instead, so that the same seed repeats
            limit = (options.round_budget or DETERMINISTIC_ROUNDS) * MOTIONS_PER_ROUND
            done = ob.PlannerTerminationCondition(lambda: self.calls >= limit)
            simplifier.simplify(geometric, done, False)
        ys = np.array(
            [
                [geometric.getState(k)[i] for i in range(dof)]
                for k in range(geometric.getStateCount())
            ]
        )
        space = ScaledSpace(
            self.problem.weights, self.problem.lower, self.problem.upper, self.problem.wraps
        )
        path = space.path(ys)
        path[0], path[-1] = self.raw[0], self.raw[-1]  # the ends exactly, not a round trip
        cost = path_length(path, self.problem.weights, self.problem.wraps)
        raw = path_length(self.raw, self.problem.weights, self.problem.wraps)
        if cost > raw:  # never hand out a longer path (its smoothing may lengthen one)
            path, cost = self.raw, raw
        del motion, si  # OMPL holds raw pointers: release in order
        return SimplifyOutcome(path, cost, perf_counter() - started)


def _space_information(
    ob: Any, space: ScaledSpace, checks: _OMPLRun | _OMPLSimplification
) -> tuple[Any, Any, Any]:
    """OMPL's bounded real vector space over ``space``, its SpaceInformation with ``checks``'
    state validity checker and motion validator, set up: (state space, si, motion validator),
    all to be held as long as OMPL uses them (it keeps raw pointers)."""
    state_space = ob.RealVectorStateSpace(space.dof)
    bounds = ob.RealVectorBounds(space.dof)
    for i in range(space.dof):
        bounds.setLow(i, float(space.lower[i]))
        bounds.setHigh(i, float(space.upper[i]))
    state_space.setBounds(bounds)
    si = ob.SpaceInformation(state_space)
    si.setStateValidityChecker(checks._is_valid)
    motion = _motion_validator(ob)(si, checks)
    si.setMotionValidator(motion)
    si.setup()
    return state_space, si, motion


@cache
def _motion_validator(ob: Any) -> type:
    """A MotionValidator subclass calling back into a run (made once OMPL is imported)."""

    class MotionValidator(ob.MotionValidator):
        def __init__(self, si: Any, run: _OMPLRun | _OMPLSimplification) -> None:
            super().__init__(si)
            self.run = run

        def checkMotion(self, s1: Any, s2: Any) -> bool:
            return self.run.check_motion(self.run.q_of(s1), self.run.q_of(s2))

    return MotionValidator


_RANGE = (("range", "setRange"),)
_RRTSTAR = (
    *_RANGE,
    ("goal_bias", "setGoalBias"),
    ("rewire_factor", "setRewireFactor"),
    ("k_nearest", "setKNearest"),
)


class RRTConnectPeer(OMPLPlanner):
    name = "ompl:RRTConnect"
    summary = "OMPL's RRTConnect (bidirectional RRT; stops at its first solution)"
    Params = RangeParams
    ompl_name = "RRTConnect"
    setters = _RANGE
    polls_best = False
    stops_at_first = True


class RRTstarPeer(OMPLPlanner):
    name = "ompl:RRTstar"
    summary = "OMPL's RRT* (asymptotically optimal, anytime)"
    Params = RRTstarParams
    ompl_name = "RRTstar"
    setters = _RRTSTAR


class InformedRRTstarPeer(OMPLPlanner):
    name = "ompl:InformedRRTstar"
    summary = "OMPL's Informed RRT* (RRT* sampling the informed set once a path exists)"
    Params = RRTstarParams
    ompl_name = "InformedRRTstar"
    setters = _RRTSTAR


class BITstarPeer(OMPLPlanner):
    name = "ompl:BITstar"
    summary = "OMPL's BIT* (batch informed trees, anytime)"
    Params = BITstarParams
    ompl_name = "BITstar"
    setters = (
        ("samples_per_batch", "setSamplesPerBatch"),
        ("rewire_factor", "setRewireFactor"),
        ("k_nearest", "setUseKNearest"),
        ("pruning", "setPruning"),
    )


class AORRTCPeer(OMPLPlanner):
    name = "ompl:AORRTC"
    summary = "OMPL's AORRTC (asymptotically optimal RRTConnect, anytime)"
    Params = AORRTCParams
    ompl_name = "AORRTC"
    setters = _RANGE


class PRMstarPeer(OMPLPlanner):
    name = "ompl:PRMstar"
    summary = "OMPL's PRM* (multi-threaded roadmap, anytime; polled between slices)"
    Params = PRMstarParams
    ompl_name = "PRMstar"
    polls_best = False  # no bestCost: improvements are read from the problem between slices
    threaded = True


class FMTPeer(OMPLPlanner):
    name = "ompl:FMT"
    summary = "OMPL's FMT* (one batch of samples, extended while no path; not anytime)"
    Params = FMTParams
    ompl_name = "FMT"
    setters = (
        ("num_samples", "setNumSamples"),
        ("radius_multiplier", "setRadiusMultiplier"),
        ("nearest_k", "setNearestK"),
        ("extended", "setExtendedFMT"),
    )
    polls_best = False
    stops_at_first = True


PEERS: tuple[type[OMPLPlanner], ...] = (
    RRTConnectPeer,
    RRTstarPeer,
    InformedRRTstarPeer,
    BITstarPeer,
    AORRTCPeer,
    PRMstarPeer,
    FMTPeer,
)
