"""Planners and the ``plan`` entry point."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from hsplan.interrupt import stop_on_signals
from hsplan.planning.lazyprm import VERIFY_FACTOR
from hsplan.planning.registry import make_planner, planner_names
from hsplan.planning.result import Budget, Observer, PlanResult, PlanStatus, Progress
from hsplan.planning.verify import first_invalid_segment
from hsplan.problem import Problem
from hsplan.robot.ik import pose_error


def plan(
    problem: Problem,
    planner: str,
    budget: Budget,
    seed: int = 0,
    overrides: Mapping[str, object] | None = None,
    observer: Observer | None = None,
) -> PlanResult:
    """Run a registered planner and re-check its path before anyone sees it.

    The path must start at the start, end at a configuration reaching the target pose within
    1 mm / 0.01 rad, and be collision-free when checked at a quarter of the planner's edge
    resolution; otherwise the result is not a success.
    """
    instance = make_planner(planner, overrides)
    with stop_on_signals():  # one Ctrl-C stops every stage of the planner
        result = instance.solve(problem, budget, seed, observer)
    result = result.model_copy(update=provenance(problem))
    if result.status is PlanStatus.SUCCESS and result.path is not None:
        path = np.asarray(result.path.waypoints)
        resolution = float(getattr(instance.params, "resolution", 0.01)) / VERIFY_FACTOR
        problem_text = _path_problem(problem, path, resolution)
        if problem_text:
            return result.model_copy(
                update={
                    "status": PlanStatus.INVALID_PATH,
                    "path": None,
                    "final_cost": None,
                    "message": f"the final re-check rejected {planner}'s path: it {problem_text} "
                    "(a planner bug: please report it with the scene and seed)",
                }
            )
        result = result.model_copy(update={"verification_resolution": resolution})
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
    pos, rot = pose_error(problem.robot.ee_pose(path[-1]), problem.goal_pose)
    if pos > 1e-3 or rot > 1e-2:
        return "does not end at the target pose"
    bad = first_invalid_segment(problem, path, resolution)
    if bad is not None:
        return f"collides in segment {bad} when re-checked at resolution {resolution:g}"
    return ""


__all__ = ["Budget", "Observer", "PlanResult", "PlanStatus", "Progress", "plan", "planner_names"]
