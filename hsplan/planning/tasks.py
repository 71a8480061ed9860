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

**Carrying** (:mod:`hsplan.planning.carry`): after a step that picks, the next step's world
holds the object in the hand (and its path begins with the lift); after a step that places,
the object is an obstacle where it was left. A step that holds an object starts its roadmap
cold (the robot differs); a step that holds nothing after a place takes the roadmap of the
last step that held nothing, refreshed where the world changed
(:func:`hsplan.planning.changes.refresh`: near the placed object, vertices checked again and
edges unchecked again), or cold if most of it is near the change. A roadmap file keeps the
roadmap of the steps in the scene's own world (up to the first pick or place).

**A step that fails** ends the task: the result has that step's status and message, and the
steps before it. The result's ``path`` runs through every step (``steps`` holds each one's).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from time import perf_counter

import numpy as np

from hsplan.errors import ConfigError, ProblemError
from hsplan.limits import MAX_SAMPLES
from hsplan.planning.base import Planner, run_identity
from hsplan.planning.carry import CarryWorld, lift_path
from hsplan.planning.changes import refresh, shape_change
from hsplan.planning.engine.lazyprm import RoadmapMemory, warm_up
from hsplan.planning.result import (
    Budget,
    Counters,
    HeldObject,
    Observer,
    PlanPath,
    PlanResult,
    PlanStatus,
    StepResult,
)
from hsplan.planning.run import provenance, run_planner
from hsplan.planning.simplify import SimplifyOptions
from hsplan.planning.verify import first_invalid_segment
from hsplan.problem import Problem
from hsplan.regions.regions import warm_up as warm_up_regions
from hsplan.robot.metric import path_length, wrap_angle
from hsplan.world.shapes import Shape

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


@dataclass(frozen=True)
class NextStep:
    """A step's problem in the world the steps before it left."""

    problem: Problem
    lift: np.ndarray | None  #: the lift's waypoints after a pick (its first: the grasp)
    placed: HeldObject | None  #: where the step before left the object it placed
    changed: bool  #: whether the world differs from the step before's


def carries(problem: Problem) -> bool:
    """Whether a task picks or places (its steps' worlds differ)."""
    return any(s.pick is not None or s.place for s in problem.scene.steps)


def next_step(
    current: Problem, world: CarryWorld | None, index: int, end: np.ndarray, seed: int
) -> NextStep:
    """Step ``index``'s problem from configuration ``end`` (where step ``index - 1`` ended):
    the world as that step left it (its pick grasped, its place released), the lift after a
    pick, the goal resolved in the new world, and, while an object is held, the arm as the
    lift left it as q_pre unless the step names a ``hold``."""
    steps = current.scene.steps
    step, before = steps[index], steps[index - 1]
    if world is None:
        return NextStep(current.for_step(step, end, seed=seed), None, None, False)
    placed = world.end_step(before, index - 1, end)
    changed = before.pick is not None or before.place
    checker = world.checker_for(step)
    where = f"task[{index}] ('{step.name}')"
    source = current.scene_path
    if checker.constraint is not None:
        tilt = float(checker.constraint.tilt(end[None])[0])
        if tilt > checker.constraint.tolerance:
            raise ProblemError(
                f"field 'task[{index}].keep_level': the held object's axis is {tilt:.3f} rad from "
                f"vertical where the step begins, beyond its tolerance "
                f"{checker.constraint.tolerance:g}",
                source=source,
            )
    lift = None
    start = end
    if before.pick is not None and before.lift_height > 0:
        lift = lift_path(current.robot, checker, end, before.lift_height, where, source)
        start = lift[-1]
    problem = replace(current, checker=checker).for_step(step, start, seed=seed)
    if world.held and step.hold is None:
        robot = current.robot
        arm = np.where(robot.wraps[3:], wrap_angle(start[3:]), start[3:])
        problem = replace(problem, predefined=arm)
    if world.held:
        hold = problem.predefined
        q = np.concatenate([start[:3], hold])
        if not checker.remember_arm(hold) or (
            checker.constraint is not None and not checker.constraint.satisfied(q[None])[0]
        ):
            what = f"field 'task[{index}].hold'" if step.hold is not None else where
            raise ProblemError(
                f"{what}: the arm's posture while the base travels ("
                + (f"'{step.hold}'" if step.hold else "as lifted")
                + f") collides with the held object '{world.holding}' or tilts it beyond "
                "keep_level; give the step a 'hold' posture that carries it",
                source=source,
            )
    return NextStep(problem, lift, placed, changed)


def task_steps(problem: Problem, seed: int = 0) -> list[Problem]:
    """Every step's problem, each from the previous step's goal configuration, in the world
    the steps before it leave (what ``hsplan validate`` checks: each goal resolved, every
    pick, lift, hold posture and place validated there)."""
    world = CarryWorld.of(problem.checker, problem.scene_path) if carries(problem) else None
    problems = [problem]
    for i in range(1, len(problem.scene.steps)):
        problems.append(next_step(problems[-1], world, i, problems[-1].goal, seed).problem)
    if world is not None and problem.scene.steps[-1].place:
        world.end_step(problem.scene.steps[-1], len(problems) - 1, problems[-1].goal)
    return problems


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
    if any(s.keep_level is not None for s in steps) and not planner.projects_constraints:
        raise ConfigError(
            f"planner '{planner.name}' cannot keep a held object level: keep_level needs a "
            "planner that projects its samples onto the constraint (coupled, harmonious)",
            source=problem.scene_path,
        )
    memory: RoadmapMemory | None = planner.recall
    reports: list[StepResult] = []
    results: list[PlanResult] = []
    problems: list[Problem] = []
    current = problem
    samples = 0
    reserve = AFTER_STEP + (simplify.time if simplify is not None and simplify.time else 0.0)
    world = CarryWorld.of(problem.checker, problem.scene_path) if carries(problem) else None
    # The compiled kernels load before the task's clock starts, as before a planner's.
    warm_up()
    warm_up_regions()
    started = perf_counter()
    failed: PlanResult | None = None
    changed_world = False
    #: the roadmap of the steps in the scene's own world (what a roadmap file keeps)
    saved = memory
    #: the roadmap of the last step that held nothing, and its world's shapes
    unheld: tuple[RoadmapMemory, list[Shape]] | None = (
        (memory, list(problem.checker.shapes)) if memory is not None else None
    )
    for i, step in enumerate(steps):
        begun = perf_counter() - started
        lift = None
        if i > 0:
            end = np.asarray(results[-1].path.waypoints)[-1]  # type: ignore[union-attr]
            following = next_step(current, world, i, end, seed)
            current, lift = following.problem, following.lift
            if following.placed is not None:
                reports[-1] = reports[-1].model_copy(update={"placed": following.placed})
            if following.changed:
                memory, changed_world = None, True
                if world is not None and world.holding is None and unheld is not None:
                    memory = _refreshed(unheld, current)
        # After the step's goal resolution, which is on the task's clock.
        share = step_budget(budget, len(steps) - i, perf_counter() - started, samples, reserve)
        if planner.keeps_roadmap:
            planner.recall = memory
        result = run_planner(current, planner, share, seed, observer, simplify)
        if lift is not None:
            result = _lifted(current, planner.verification_resolution, result, lift)
        results.append(result)
        problems.append(current)
        samples += result.counters.samples
        memory = result._memory if planner.keeps_roadmap else None
        if not changed_world:
            saved = memory
        if memory is not None and (world is None or world.holding is None):
            unheld = (memory, list(current.checker.shapes))
        report = _report(step.name, result, share, begun, perf_counter() - started)
        if world is not None:
            report = report.model_copy(
                update={
                    "held": world.held_record(),
                    "lift_waypoints": 0 if lift is None else len(lift) - 1,
                }
            )
        reports.append(report)
        if result.status is not PlanStatus.SUCCESS:
            failed = result
            break
    if failed is None and world is not None and steps[-1].place:
        end = np.asarray(results[-1].path.waypoints)[-1]  # type: ignore[union-attr]
        placed = world.end_step(steps[-1], len(steps) - 1, end)
        reports[-1] = reports[-1].model_copy(update={"placed": placed})
    combined = _combined(problem, planner, budget, seed, results, reports, failed, saved)
    combined._step_problems = problems
    return combined


def _lifted(
    problem: Problem, resolution: float, result: PlanResult, lift: np.ndarray
) -> PlanResult:
    """``result`` with the lift before its path (and raw path), re-checked, its cost added."""
    grasp = replace(problem, start=lift[0])
    bad = first_invalid_segment(grasp, lift, resolution)
    if bad is not None:
        return result.model_copy(
            update={
                "status": PlanStatus.INVALID_PATH,
                "path": None,
                "message": f"the lift after the pick collides in its segment {bad} when "
                f"re-checked at resolution {resolution:g}",
            }
        )
    length = path_length(lift, problem.weights, problem.wraps)
    update: dict[str, object] = {}
    for key, cost in (("path", "final_cost"), ("raw_path", "raw_cost")):
        path = getattr(result, key)
        if path is None:
            continue
        waypoints = np.vstack([lift, np.asarray(path.waypoints)[1:]])
        update[key] = path.model_copy(update={"waypoints": waypoints.tolist()})
        value = getattr(result, cost)
        if value is not None:
            update[cost] = float(value) + length
    return result.model_copy(update=update)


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


def _refreshed(unheld: tuple[RoadmapMemory, list[Shape]], problem: Problem) -> RoadmapMemory | None:
    """The roadmap of the last step that held nothing, made true in ``problem``'s world (an
    object placed since); None where most of it is near the change (the step starts cold)."""
    memory, shapes = unheld
    change, boxes, fresh = shape_change(shapes, list(problem.checker.shapes))
    try:
        refreshed, _ = refresh(
            memory, problem.checker, change, boxes, f"step {problem.step}", fresh
        )
    except ConfigError:
        return None
    return refreshed
