"""Tasks: a scene's steps planned in order, each from where the previous one ended, within one
budget (:func:`hsplan.planning.plan` comes here for a scene with ``task``).

**The budget** is split as the steps go: a step gets the time left divided by the steps left,
less what follows its planning (simplification, and :data:`AFTER_STEP` for its re-checks), and
likewise the samples left for a sample cap; the time a step does not use passes to the ones
after it. The clock counts everything from the first step's start: planning,
simplification, and the goal resolution of every step after the first (the first's happened
when the scene loaded, as for a one-target scene). ``first`` stops each step at its first
path; a ``cost`` target is not applied to steps.

**The roadmap** of a planner on the LazyPRM* engine goes from each step to the next (the
world and the checker are the same): its vertices and the verdicts of every edge checked are
kept; the start, the goals (old goal configurations stay as plain vertices), the region tags
(R_m of the new target) and the search start again. Other planners plan every step cold.

**A step that fails** ends the task: the result has that step's status and message, and the
steps before it. The result's ``path`` runs through every step (``steps`` holds each one's).
"""

from __future__ import annotations

from time import perf_counter

import numpy as np

from hsplan.limits import MAX_SAMPLES
from hsplan.planning.base import Planner, run_identity
from hsplan.planning.engine.lazyprm import RoadmapMemory, warm_up
from hsplan.planning.result import (
    Budget,
    Counters,
    Observer,
    PlanPath,
    PlanResult,
    PlanStatus,
    StepResult,
)
from hsplan.planning.run import provenance, run_planner
from hsplan.planning.simplify import SimplifyOptions
from hsplan.problem import Problem
from hsplan.regions.regions import warm_up as warm_up_regions

#: The least time a step is given [s] (a task whose earlier steps used up the budget still
#: gives the next one a try).
MIN_STEP_TIME = 0.05
#: What a step spends after its planning besides simplification [s]: the final re-checks of
#: its raw and simplified paths, the pose reached, its roadmap handed on (0.15-0.3 s measured
#: in the kitchen scene).
AFTER_STEP = 0.3


def step_budget(
    budget: Budget, steps_left: int, elapsed: float, samples: int, reserve: float = 0.0
) -> Budget:
    """The budget of the next step: the time and samples left, shared by the steps left; the
    time less ``reserve`` [s], the simplification that follows the step's planning."""
    time = None
    if budget.time is not None:
        time = max((budget.time - elapsed) / steps_left - reserve, MIN_STEP_TIME)
    cap = None
    if budget.max_samples is not None:
        cap = int(min(max((budget.max_samples - samples) // steps_left, 1), MAX_SAMPLES))
    return Budget(time=time, max_samples=cap, first=budget.first)


def plan_task(
    problem: Problem,
    planner: Planner,
    budget: Budget,
    seed: int,
    observer: Observer | None,
    simplify: SimplifyOptions | None,
) -> PlanResult:
    """Every step of ``problem.scene.task`` in order (``problem`` is its first step)."""
    steps = problem.scene.steps
    memory: RoadmapMemory | None = planner.recall
    reports: list[StepResult] = []
    results: list[PlanResult] = []
    current = problem
    samples = 0
    reserve = AFTER_STEP + (simplify.time if simplify is not None and simplify.time else 0.0)
    # The compiled kernels load before the task's clock starts, as before a planner's.
    warm_up()
    warm_up_regions()
    started = perf_counter()
    failed: PlanResult | None = None
    for i, step in enumerate(steps):
        begun = perf_counter() - started
        if i > 0:
            end = np.asarray(results[-1].path.waypoints)[-1]  # type: ignore[union-attr]
            current = current.for_step(step, end, seed=seed)
        # After the step's goal resolution, which is on the task's clock.
        share = step_budget(budget, len(steps) - i, perf_counter() - started, samples, reserve)
        if planner.keeps_roadmap:
            planner.recall = memory
        result = run_planner(current, planner, share, seed, observer, simplify)
        results.append(result)
        samples += result.counters.samples
        memory = result._memory if planner.keeps_roadmap else None
        reports.append(_report(step.name, result, share, begun, perf_counter() - started))
        if result.status is not PlanStatus.SUCCESS:
            failed = result
            break
    return _combined(problem, planner, budget, seed, results, reports, failed, memory)


def _report(name: str, result: PlanResult, share: Budget, begun: float, ended: float) -> StepResult:
    return StepResult(
        name=name,
        status=result.status,
        message=result.message,
        budget=share,
        started=begun,
        time=ended - begun,
        initial_solution_time=result.initial_solution_time,
        raw_cost=result.raw_cost,
        final_cost=result.final_cost,
        path=result.path,
        raw_path=result.raw_path,
        goal_reached=result.goal_reached,
        counters=result.counters,
        stopped_by=result.stopped_by,
        regions=result.regions,
    )


def _combined(
    problem: Problem,
    planner: Planner,
    budget: Budget,
    seed: int,
    results: list[PlanResult],
    reports: list[StepResult],
    failed: PlanResult | None,
    memory: RoadmapMemory | None,
) -> PlanResult:
    """One result for the task: the steps' paths joined, costs and work added up."""
    last = results[-1]
    done = failed is None
    first_times = [
        r.started + r.initial_solution_time for r in reports if r.initial_solution_time is not None
    ]
    message = ""
    if not done:
        assert failed is not None
        message = f"step '{reports[-1].name}' ({len(reports)} of {len(problem.scene.steps)}): {failed.message}"
    result = PlanResult(
        **run_identity(planner, problem, budget, seed),
        status=last.status,
        message=message,
        initial_solution_time=first_times[-1] if done and first_times else None,
        final_cost=float(sum(r.final_cost or 0.0 for r in results)) if done else None,
        counters=Counters.total([r.counters for r in results]),
        path=PlanPath.joined([r.path for r in results if r.path]) if done else None,
        raw_path=PlanPath.joined([r.raw_path for r in results if r.raw_path]) if done else None,
        raw_cost=float(sum(r.raw_cost or 0.0 for r in results)) if done else None,
        verification_resolution=last.verification_resolution,
        goal_reached=last.goal_reached,
        stopped_by=last.stopped_by,
        steps=reports,
        **provenance(problem),
    )
    result._memory = memory
    return result
