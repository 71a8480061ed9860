"""One planning run as ``hsplan plan`` makes it: the planner, the final re-check, simplification
and its re-check, the provenance of the result."""

from __future__ import annotations

import numpy as np

from hsplan.interrupt import stop_on_signals
from hsplan.planning.base import Planner
from hsplan.planning.result import Budget, Observer, PlanPath, PlanResult, PlanStatus, ReachedGoal
from hsplan.planning.simplify import SimplifyOptions
from hsplan.planning.verify import first_invalid_segment
from hsplan.problem import Problem
from hsplan.robot.drive import drivable

#: Seed stream of simplification (its generator is ``default_rng([seed, SIMPLIFY_STREAM])``).
SIMPLIFY_STREAM = 0x5151


def run_planner(
    problem: Problem,
    instance: Planner,
    budget: Budget,
    seed: int,
    observer: Observer | None,
    simplify: SimplifyOptions | None,
) -> PlanResult:
    """``instance`` on ``problem`` (one target), its path re-checked, simplified and
    re-checked again (:func:`hsplan.planning.plan`)."""
    name = instance.name
    problem.checker.warm_up()  # before any planner's clock: the same for every planner
    with stop_on_signals():  # one Ctrl-C stops every stage of the planner
        result = instance.solve(problem, budget, seed, observer)
    result = result.model_copy(update=provenance(problem))
    resolution = instance.verification_resolution
    if result.status is PlanStatus.SUCCESS and result.path is not None:
        path = np.asarray(result.path.waypoints)
        problem_text = _path_problem(problem, path, resolution)
        if problem_text:
            return result.model_copy(
                update={
                    "status": PlanStatus.INVALID_PATH,
                    "path": None,
                    "final_cost": None,
                    "message": f"the final re-check rejected {name}'s path: it {problem_text} "
                    "(a planner bug: please report it with the scene and seed)",
                }
            )
        result = result.model_copy(update={"verification_resolution": resolution})
    if result.path is not None:
        result = result.model_copy(
            update={
                "raw_path": result.path,
                "raw_cost": result.final_cost,
                "goal_reached": reached_goal(problem, np.asarray(result.path.waypoints)[-1]),
            }
        )
    interrupted = result.stopped_by == "interrupt"
    if (
        result.status is PlanStatus.SUCCESS
        and result.path is not None
        and simplify
        and not interrupted
    ):
        if budget.time is None:
            simplify = simplify.without_clock()
        with stop_on_signals() as stop:
            result = _simplified(problem, instance, result, simplify, seed)
        if stop.requested:
            result = result.model_copy(update={"stopped_by": "interrupt"})
    if result.stopped_by == "interrupt":
        found = result.path is not None
        result = result.model_copy(
            update={
                "status": PlanStatus.INTERRUPTED,
                "message": "interrupted; "
                + ("the path is the best found so far" if found else "no path found before"),
            }
        )
    return result


def _simplified(
    problem: Problem,
    planner: Planner,
    result: PlanResult,
    options: SimplifyOptions,
    seed: int,
) -> PlanResult:
    """The result with its path simplified and re-checked (the raw path kept if the
    simplified one fails the re-check, which would be a simplifier bug, said in ``message``)."""
    assert result.path is not None
    raw = np.asarray(result.path.waypoints)
    rng = np.random.default_rng([seed, SIMPLIFY_STREAM])
    outcome = planner.simplify(problem, raw, options, rng)
    counters = result.counters.model_copy(update={"time_simplify": outcome.time})
    update: dict[str, object] = {"counters": counters}
    problem_text = _path_problem(problem, outcome.path, planner.verification_resolution)
    if problem_text:
        update["message"] = (
            f"the simplified path was rejected by the final re-check (it {problem_text}); "
            "the planner's own path is given (a simplifier bug: please report it)"
        )
    elif outcome.cost < float(result.final_cost or np.inf):
        path = PlanPath(joint_names=result.path.joint_names, waypoints=outcome.path.tolist())
        update.update(path=path, final_cost=outcome.cost)
    return result.model_copy(update=update)


def reached_goal(problem: Problem, q: np.ndarray) -> ReachedGoal:
    """Which of the target's poses configuration ``q`` reaches, and how nearly."""
    import pinocchio as pin

    pose = problem.robot.ee_pose(q)
    pos, rot, alternative = problem.target.error(pose)
    x, y, z, w = pin.Quaternion(pose[:3, :3]).coeffs()
    return ReachedGoal(
        alternative=alternative,
        position=pose[:3, 3].tolist(),
        quaternion=[float(w), float(x), float(y), float(z)],
        position_error=pos,
        rotation_error=rot,
    )


def provenance(problem: Problem) -> dict[str, str | None]:
    """The result fields naming what was planned: scene and robot files and content digests."""
    robot_file = problem.robot.config_path
    return {
        "scene_file": str(problem.scene_path.resolve()) if problem.scene_path else None,
        "scene_sha256": problem.scene.digest(problem.scene_path),
        "robot_file": str(robot_file.resolve()) if robot_file else None,
        "robot_sha256": problem.robot.digest(),
    }


def _path_problem(problem: Problem, path: np.ndarray, resolution: float) -> str:
    if not np.allclose(path[0], problem.start):
        return "does not begin at the start"
    pos, rot, _ = problem.target.error(problem.robot.ee_pose(path[-1]))
    if pos > 1e-3 or rot > 1e-2:
        return "does not end at the target pose" + ("" if problem.target.is_exact else "s")
    bad = first_invalid_segment(problem, path, resolution)
    if bad is not None:
        return f"collides in segment {bad} when re-checked at resolution {resolution:g}"
    kind = problem.robot.drive.kind
    bad = drivable(path, kind)
    if bad is not None:
        return (
            f"segment {bad} is neither a turn in place nor a straight drive along the heading, "
            f"which a {kind} base needs"
        )
    return ""
