"""Planners and the ``plan`` entry point."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from hsplan.errors import ConfigError
from hsplan.interrupt import stop_on_signals
from hsplan.planning.base import Planner
from hsplan.planning.registry import make_planner, planner_names
from hsplan.planning.result import Budget, Observer, PlanPath, PlanResult, PlanStatus, Progress
from hsplan.planning.simplify import SimplifyOptions
from hsplan.planning.verify import first_invalid_segment
from hsplan.problem import Problem
from hsplan.robot.drive import drivable
from hsplan.robot.ik import pose_error

#: Seed stream of simplification (its generator is ``default_rng([seed, SIMPLIFY_STREAM])``).
SIMPLIFY_STREAM = 0x5151


#: What ``plan`` simplifies with by default (as ``hsplan plan``): 0.5 s, no corner cutting.
DEFAULT_SIMPLIFY = SimplifyOptions()


def plan(
    problem: Problem,
    planner: str | Planner,
    budget: Budget,
    seed: int = 0,
    overrides: Mapping[str, object] | None = None,
    observer: Observer | None = None,
    simplify: SimplifyOptions | None = DEFAULT_SIMPLIFY,
) -> PlanResult:
    """Run a registered planner, re-check its path, simplify it and re-check that too.

    The path must start at the start, end at a configuration reaching the target pose within
    1 mm / 0.01 rad, and be collision-free when checked at a quarter of the planner's edge
    resolution; otherwise the result is not a success. A successful path is then simplified
    by the planner's simplifier (:meth:`~hsplan.planning.base.Planner.simplify`; ``simplify``
    None: not at all) and the result carries both: ``path`` / ``final_cost`` to execute,
    ``raw_path`` / ``raw_cost`` as planned. Simplification is off the planning clock
    (``counters.time_simplify``); an interrupted run is not simplified. A budget without a
    time limit (a sample cap alone) makes planning deterministic, and simplification too: it
    then runs on rounds alone (:meth:`SimplifyOptions.without_clock`).

    ``planner`` is a registered name (its parameters: defaults < parameter file <
    ``overrides``) or a planner instance, which brings its own parameters.
    """
    if isinstance(planner, Planner):
        if overrides:
            raise ConfigError(
                "overrides are for a planner given by name; a planner instance brings its "
                "parameters (construct it with them)"
            )
        instance = planner
    else:
        instance = make_planner(planner, overrides)
    name = instance.name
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
        result = result.model_copy(update={"raw_path": result.path, "raw_cost": result.final_cost})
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
    kind = problem.robot.drive.kind
    bad = drivable(path, kind)
    if bad is not None:
        return (
            f"segment {bad} is neither a turn in place nor a straight drive along the heading, "
            f"which a {kind} base needs"
        )
    return ""


__all__ = [
    "Budget",
    "Observer",
    "PlanResult",
    "PlanStatus",
    "Progress",
    "SimplifyOptions",
    "plan",
    "planner_names",
]
