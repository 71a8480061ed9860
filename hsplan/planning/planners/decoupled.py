"""The decoupled baseline (the paper's Sec. V, after Chitta et al. 2012): the base alone with
the arm at the predefined posture q_pre, then the arm alone with the base at the goal base.

The goal is the problem's goal configuration, resolved from the target's inverse reachability
map and IK as for every single-goal planner: its base pose is the goal base, its arm the goal
arm configuration. The stages, each a LazyPRM* run in its own subspace under the same Eq. 3
metric, edge resolution and checker (a :class:`~hsplan.planning.engine.parts.SubspaceSampler` varies
only that subspace; k-NN uses the subspace's dimension in k_rrg):

1. ``tuck`` (only when the start arm is not q_pre): the arm from its start posture to q_pre,
   the base at the start pose;
2. ``base``: (x, y, theta) from the start base to the goal base, the arm at q_pre;
3. ``arm``: the arm from q_pre to the goal arm configuration, the base at the goal base.

The budget (time and/or samples) is split base : arm by ``budget_ratio`` (the paper's best,
1.5 : 8.5); ``tuck`` takes half of the arm share. Stage boundaries are cumulative shares of
the budget, so a stage that stops early (``--first``) leaves its rest to the next. Each stage
plans anytime until its boundary, then hands its best path to the next; a stage that finds
none fails the run with a message naming it. With ``retries = R`` the arm stage must find a
first path within ``1 / (1 + R)`` of the arm share; if it does not, another goal base pose is
drawn from the inverse reachability map (with IK, as the goal was), a short ``base`` stage
moves the robot there and a new ``arm`` stage starts, up to R times. The result concatenates
the stages' paths into one path and reports every stage (``stages``). Its
``initial_solution_time`` is the sum, over the stages run, of each stage's time to its first
path (or its whole time, for a stage that failed): the time a ``--first`` run waits for.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from time import perf_counter
from typing import Literal

import numpy as np
from pydantic import Field, PositiveFloat

from hsplan.planning.base import EngineParams, Planner, result_from_outcome
from hsplan.planning.engine.lazyprm import EngineOutcome, LazyPRMStar, warm_up
from hsplan.planning.engine.parts import (
    KNearestConnector,
    SingleGoal,
    SubspaceSampler,
    k_rrg_default,
)
from hsplan.planning.planners.goals import MultiGoal, multi_goal
from hsplan.planning.result import (
    Budget,
    CostPoint,
    Counters,
    Observer,
    PlanResult,
    PlanStatus,
    Progress,
    StageReport,
)
from hsplan.problem import Problem
from hsplan.robot.metric import path_length

#: Goal configurations drawn (inverse reachability + IK) when looking for another goal base.
RETRY_GOAL_ATTEMPTS = 100

StageName = Literal["tuck", "base", "arm"]


class DecoupledParams(EngineParams):
    """Parameters of the decoupled planner: the engine's, the budget split and the retries."""

    budget_ratio: tuple[PositiveFloat, PositiveFloat] = Field(
        default=(1.5, 8.5), description="Budget split base : arm (the paper's best, 1.5 : 8.5)."
    )
    retries: int = Field(
        default=1,
        ge=0,
        le=100,
        description="Other goal base poses tried when the arm stage finds no path within "
        "1 / (1 + retries) of its share.",
    )


@dataclass
class _Leg:
    """A finished stage: its report and what its engine found."""

    report: StageReport
    outcome: EngineOutcome
    offset: float  #: [s] from the planner's start to the stage's start


@dataclass
class _StagedRun:
    """The clock and bookkeeping of one decoupled run: stages run one after the other, each
    ending at a cumulative fraction of the budget."""

    problem: Problem
    params: DecoupledParams
    budget: Budget
    rng: np.random.Generator
    started: float
    observer: Observer | None
    legs: list[_Leg] = field(default_factory=list)
    goal_time: float = 0.0  #: [s] spent drawing other goal configurations (retries)
    goals: MultiGoal | None = None  #: the source of other goals, made at the first retry

    def at(self, fraction: float) -> tuple[float, int]:
        """The perf_counter time and the cumulative sample count at ``fraction`` of the budget."""
        time = self.budget.time
        cap = self.budget.max_samples
        return (
            self.started + fraction * time if time is not None else np.inf,
            round(fraction * cap) if cap is not None else np.iinfo(np.int64).max,
        )

    @property
    def samples(self) -> int:
        return sum(leg.report.samples for leg in self.legs)

    def stage(
        self,
        name: StageName,
        attempt: int,
        start: np.ndarray,
        goal: np.ndarray,
        end: float,
        *,
        give_up: float | None = None,
        cost: float | None = None,
    ) -> _Leg:
        """Run one stage from ``start`` to ``goal`` (full configurations) until ``end`` (a
        fraction of the budget); ``give_up`` (a fraction) abandons it there if it has no path."""
        problem, params = self.problem, self.params
        free = np.zeros(problem.robot.dof, dtype=bool)
        free[:3] = name == "base"
        free[3:] = name != "base"
        now = perf_counter()
        deadline, cap = self.at(end)
        used = self.samples
        budget = Budget(
            time=max(deadline - now, 1e-6) if self.budget.time is not None else None,
            max_samples=max(cap - used, 1) if self.budget.max_samples is not None else None,
            first=self.budget.first,
            cost=cost,
        )
        first_by = None
        if give_up is not None:
            t_give_up, n_give_up = self.at(give_up)
            first_by = (t_give_up, max(n_give_up - used, 1))
        k_rrg = params.k_rrg if params.k_rrg is not None else k_rrg_default(int(free.sum()))
        engine = LazyPRMStar(
            problem.checker,
            start,
            problem.weights,
            problem.wraps,
            SubspaceSampler(problem.lower, problem.upper, problem.wraps, free, start),
            KNearestConnector(problem.weights, problem.wraps, k_rrg, params.max_edge),
            SingleGoal(goal),
            resolution=params.resolution,
            batch=params.batch,
            search=params.search,
            informed=params.informed,
            edge_filter=problem.checker.solid_floor if params.floor_filter else None,
            drive=problem.robot.drive,
        )
        offset = now - self.started
        observer = self._observer(offset) if self.observer is not None else None
        outcome = engine.run(budget, self.rng, started=now, observer=observer, first_by=first_by)
        share = (deadline - now) if self.budget.time is not None else None
        report = StageReport(
            name=name,
            attempt=attempt,
            started=offset,
            time=outcome.counters.time_total,
            share=share,
            initial_solution_time=outcome.initial_time,
            cost=outcome.cost,
            samples=outcome.counters.samples,
            solved=outcome.path is not None,
            stopped_by=outcome.stopped_by,
        )
        leg = _Leg(report, outcome, offset)
        self.legs.append(leg)
        return leg

    def _observer(self, offset: float) -> Observer:
        before = self.samples
        outer = self.observer
        assert outer is not None

        def observe(progress: Progress) -> None:
            outer(
                Progress(
                    elapsed=offset + progress.elapsed,
                    samples=before + progress.samples,
                    vertices=progress.vertices,
                    goals=progress.goals,
                    best_cost=None,
                    solutions=progress.solutions,
                )
            )

        return observe

    def other_goal(self, avoid: np.ndarray) -> np.ndarray | None:
        """Another goal configuration whose base differs from ``avoid``'s and is free with the
        arm at q_pre, drawn as the first goal was; None if none turns up."""
        start = perf_counter()
        problem = self.problem
        if self.goals is None:
            self.goals = multi_goal(problem, self.rng, max_goals=np.iinfo(np.int64).max)
        found = None
        for _ in range(RETRY_GOAL_ATTEMPTS):
            q = self.goals.draw(self.rng)
            if q is None or np.allclose(q[:3], avoid[:3]):
                continue
            if problem.checker.is_free(_at_base(q, problem.predefined)):
                found = q
                break
        self.goal_time += perf_counter() - start
        return found


class DecoupledPlanner(Planner):
    name = "decoupled"
    summary = (
        "the base alone with the arm at q_pre, then the arm alone at the goal base, the budget "
        "split base : arm (the paper's baseline)"
    )
    Params = DecoupledParams

    def solve(
        self, problem: Problem, budget: Budget, seed: int, observer: Observer | None = None
    ) -> PlanResult:
        params = self.params
        assert isinstance(params, DecoupledParams)
        warm_up()
        started = perf_counter()
        problem.checker.remember_arm(problem.predefined)  # every base-stage state holds q_pre
        run = _StagedRun(problem, params, budget, np.random.default_rng(seed), started, observer)
        path, failure = self._plan(run)
        return self._result(problem, budget, seed, run, path, failure)

    def _plan(self, run: _StagedRun) -> tuple[list[np.ndarray] | None, str]:
        """The stages' paths on the way to the goal, or None and why the run failed."""
        problem, params = run.problem, self.params
        assert isinstance(params, DecoupledParams)
        base_share, arm_share = params.budget_ratio
        base_share, arm_share = (
            base_share / (base_share + arm_share),
            arm_share / (base_share + arm_share),
        )
        q_pre = problem.predefined
        posture = f"q_pre '{problem.scene.predefined_posture}'"
        goal = problem.goal
        pieces: list[np.ndarray] = []
        here = problem.start.copy()
        fraction = 0.0
        if not np.array_equal(here[3:], q_pre):
            fraction = arm_share / 2
            arm_share /= 2
            tucked = _at_base(here, q_pre)
            found, failure = _opening_stage(
                run,
                "tuck",
                here,
                tucked,
                fraction,
                f"{posture} at the start base {_pose(here)}",
                f"the arm from its start posture to {posture} at the start base",
            )
            if found is None:
                return None, failure
            pieces.append(found)
            here = tucked
        goal_base = _at_base(goal, q_pre)
        fraction += base_share
        found, failure = _opening_stage(
            run,
            "base",
            here,
            goal_base,
            fraction,
            f"the goal base pose {_pose(goal)} with the arm at {posture}",
            f"the base from {_pose(here)} to the goal base {_pose(goal)} with the arm at {posture}",
        )
        if found is None:
            return None, failure
        pieces.append(found)
        slice_ = arm_share / (1 + params.retries)
        for attempt in range(params.retries + 1):
            give_up = fraction + (attempt + 1) * slice_
            moves: list[np.ndarray] = []
            if attempt > 0:
                other = run.other_goal(goal)
                if other is None:
                    return None, (
                        f"stage 'arm' failed: no path to the goal configuration from the goal "
                        f"base within {_share_text(run, slice_)}, and no other goal base pose "
                        f"turned up in {RETRY_GOAL_ATTEMPTS} draws from the inverse "
                        "reachability map"
                    )
                goal = other
                # From the first goal base, where the base stage left the robot.
                end = give_up - slice_ + base_share * slice_
                leg = run.stage("base", attempt, goal_base, _at_base(goal, q_pre), end)
                if leg.outcome.path is None:
                    if leg.report.stopped_by == "interrupt":
                        break
                    continue
                moves = [leg.outcome.path]
            leg = run.stage(
                "arm",
                attempt,
                _at_base(goal, q_pre),
                goal,
                1.0,
                give_up=give_up if attempt < params.retries else None,
                cost=_rest(run.budget.cost, pieces + moves, problem),
            )
            if leg.outcome.path is not None:
                return [*pieces, *moves, leg.outcome.path], ""
            if leg.report.stopped_by == "interrupt":
                break
        tries = f" ({params.retries + 1} goal base poses tried)" if params.retries else ""
        return None, _failed(
            run.legs[-1],
            f"stage 'arm' (the arm from {posture} to the goal configuration at the goal "
            f"base){tries}",
        )

    def _result(
        self,
        problem: Problem,
        budget: Budget,
        seed: int,
        run: _StagedRun,
        pieces: list[np.ndarray] | None,
        failure: str,
    ) -> PlanResult:
        params = self.params
        assert isinstance(params, DecoupledParams)
        legs = run.legs
        counters = Counters.total([leg.outcome.counters for leg in legs])
        counters.time_total = perf_counter() - run.started
        counters.time_goals += run.goal_time
        path = None
        cost = None
        trace: list[CostPoint] = []
        initial = None
        if pieces is not None:
            path = np.concatenate([pieces[0], *(p[1:] for p in pieces[1:])])
            cost = path_length(path, problem.weights, problem.wraps)
            last = legs[-1]
            fixed = cost - (last.outcome.cost or 0.0)
            trace = [
                CostPoint(
                    time=last.offset + point.time,
                    cost=fixed + point.cost,
                    samples=run.samples - last.report.samples + point.samples,
                )
                for point in last.outcome.trace
            ]
            initial = run.goal_time + sum(
                leg.report.initial_solution_time
                if leg.report.initial_solution_time is not None
                else leg.report.time
                for leg in legs
            )
        outcome = EngineOutcome(
            path,
            cost,
            trace,
            counters,
            initial,
            np.concatenate(
                [leg.outcome.vertex_xy for leg in legs if leg.outcome.vertex_xy is not None]
            )
            if legs
            else None,
            None,
            stopped_by=legs[-1].report.stopped_by if legs else "time",
        )
        result = result_from_outcome(self, problem, budget, seed, outcome, params.resolution)
        update: dict[str, object] = {"stages": [leg.report for leg in legs]}
        if not legs:  # a stage's goal collides: refused before any planning
            update["stopped_by"] = None
        if failure:
            update["message"] = failure
            update["status"] = PlanStatus.TIMED_OUT
        return result.model_copy(update=update)


def _opening_stage(
    run: _StagedRun,
    name: StageName,
    here: np.ndarray,
    target: np.ndarray,
    end: float,
    target_text: str,
    what: str,
) -> tuple[np.ndarray | None, str]:
    """A tuck or base stage from ``here`` to ``target`` until ``end``: its path, or None and
    why it failed (at once, without planning, when ``target`` collides)."""
    blocked = _collides(run.problem, target)
    if blocked:
        return None, f"stage '{name}' failed: its goal, {target_text}, collides ({blocked})"
    leg = run.stage(name, 0, here, target, end)
    if leg.outcome.path is None or leg.report.stopped_by == "interrupt":
        # Interrupted with a path for this stage: the later stages are not started.
        return None, _failed(leg, f"stage '{name}' ({what})")
    return leg.outcome.path, ""


def _collides(problem: Problem, q: np.ndarray) -> str:
    """The colliding pairs of ``q`` as text, or '' if it is free."""
    report = problem.checker.report(q)
    if report.free:
        return ""
    return report.named(3)


def _at_base(q: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """``q``'s base pose with the arm at ``arm``."""
    return np.concatenate([q[:3], arm])


def _pose(q: np.ndarray) -> str:
    return f"({q[0]:.2f}, {q[1]:.2f}, {q[2]:.2f})"


def _share_text(run: _StagedRun, fraction: float) -> str:
    parts = []
    if run.budget.time is not None:
        parts.append(f"{fraction * run.budget.time:.3g} s")
    if run.budget.max_samples is not None:
        parts.append(f"{fraction * run.budget.max_samples:.0f} samples")
    return " / ".join(parts) + " of its share"


def _failed(leg: _Leg, what: str) -> str:
    report = leg.report
    if report.stopped_by == "interrupt":
        done = (
            "before the later stages" if leg.outcome.path is not None else "before it found a path"
        )
        return f"{what} was interrupted {done}"
    spent = f"{report.time:.3g} s, {report.samples} samples"
    return f"{what} failed: no path within its share of the budget ({spent})"


def _rest(target: float | None, pieces: list[np.ndarray], problem: Problem) -> float | None:
    """What the arm stage may cost for the whole path to meet ``target`` (None: no target, or
    the stages before already exceed it)."""
    if target is None:
        return None
    spent = sum(path_length(p, problem.weights, problem.wraps) for p in pieces)
    rest = target - spent
    return rest if rest > 0 else None
