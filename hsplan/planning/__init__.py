"""Planners and the ``plan`` entry point."""

from __future__ import annotations

from collections.abc import Mapping

from hsplan.errors import ConfigError
from hsplan.planning.base import Planner
from hsplan.planning.engine.lazyprm import RoadmapMemory
from hsplan.planning.registry import make_planner, planner_names
from hsplan.planning.result import Budget, Observer, PlanResult, PlanStatus, Progress
from hsplan.planning.run import SIMPLIFY_STREAM, _path_problem, provenance, run_planner
from hsplan.planning.simplify import SimplifyOptions
from hsplan.problem import Problem

#: What ``plan`` simplifies with by default (as ``hsplan plan``): 0.5 s, no corner cutting.
DEFAULT_SIMPLIFY = SimplifyOptions()


def planner_instance(
    planner: str | Planner, overrides: Mapping[str, object] | None = None
) -> Planner:
    """A registered planner by name, with ``overrides`` (defaults < parameter file <
    overrides), or the instance given, which brings its own parameters."""
    if not isinstance(planner, Planner):
        return make_planner(planner, overrides)
    if overrides:
        raise ConfigError(
            "overrides are for a planner given by name; a planner instance brings its "
            "parameters (construct it with them)"
        )
    return planner


def plan(
    problem: Problem,
    planner: str | Planner,
    budget: Budget,
    seed: int = 0,
    overrides: Mapping[str, object] | None = None,
    observer: Observer | None = None,
    simplify: SimplifyOptions | None = DEFAULT_SIMPLIFY,
    roadmap: RoadmapMemory | None = None,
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
    ``overrides``) or a planner instance, which brings its own parameters. ``roadmap``: a
    roadmap of an earlier run in the same world to start from (planners on the LazyPRM*
    engine). A scene with a task plans its steps in order (:mod:`hsplan.planning.tasks`).
    """
    instance = planner_instance(planner, overrides)
    if roadmap is not None:
        if not instance.keeps_roadmap:
            raise ConfigError(
                f"planner '{instance.name}' cannot start from a roadmap: use one built on the "
                "LazyPRM* engine (coupled, harmonious)"
            )
        instance.recall = roadmap
    if problem.scene.task is not None:
        from hsplan.planning.tasks import plan_task

        return plan_task(problem, instance, budget, seed, observer, simplify)
    return run_planner(problem, instance, budget, seed, observer, simplify)


__all__ = [
    "SIMPLIFY_STREAM",
    "Budget",
    "Observer",
    "PlanResult",
    "PlanStatus",
    "Progress",
    "RoadmapMemory",
    "SimplifyOptions",
    "_path_problem",
    "plan",
    "planner_names",
    "provenance",
]
