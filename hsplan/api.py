"""The public Python API: load a scene, plan it, list the planners, run a bench, draw a result.

``import hsplan`` re-exports these names (``hsplan.__all__``) and the types they take and
return; they are what hsplan keeps stable. Every other module is internal and may change
between versions. The functions do what the commands do (``hsplan plan``, ``hsplan
planners``, ``hsplan bench``, ``--plot``, ``--html``) and raise :class:`~hsplan.errors.HsplanError`
(a :class:`~hsplan.errors.ConfigError` for bad input, a
:class:`~hsplan.errors.ProblemError` for a problem that cannot be planned) where the
commands exit with status 2::

    import hsplan

    problem = hsplan.load("p1_table")
    result = hsplan.plan(problem, "harmonious", time=5)
    print(result.status, result.final_cost, result.waypoints.shape)
    hsplan.plot(result, "p1.png", problem=problem)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsplan.bench.bench import BenchRun, run_bench, spec_from_options
from hsplan.bench.spec import BenchSpec
from hsplan.config.data import resolve_scene
from hsplan.errors import ConfigError
from hsplan.limits import DEFAULT_ROADMAP_MAX_MB
from hsplan.planning import plan as run_plan
from hsplan.planning.base import Planner, PlannerParams
from hsplan.planning.registry import DEFAULT_PLANNER, registered
from hsplan.planning.result import Budget, Observer, PlanResult, PlanStatus
from hsplan.planning.simplify import SimplifyOptions
from hsplan.problem import Problem, load_problem
from hsplan.trajectory import DEFAULT_RATE

#: The time limit of :func:`plan` when neither ``time`` nor ``samples`` is given [s]: as
#: ``hsplan plan``'s.
DEFAULT_TIME = 30.0


def load(scene: str | Path, *, seed: int = 0) -> Problem:
    """A bundled scene by name (``hsplan scenes`` lists them) or a scene file, loaded and
    resolved into a :class:`~hsplan.problem.Problem`: robot, checker, start and a goal
    configuration reaching the target pose (goal resolution is random: ``seed``)."""
    return load_problem(resolve_scene(scene, option="scene"), seed=seed)


def plan(
    problem: Problem | str | Path,
    planner: str | Planner = DEFAULT_PLANNER,
    *,
    time: float | None = None,
    samples: int | None = None,
    first: bool = False,
    cost: float | None = None,
    seed: int = 0,
    params: Mapping[str, object] | None = None,
    simplify: bool | SimplifyOptions = True,
    trajectory: bool = True,
    rate: float = DEFAULT_RATE,
    observer: Observer | None = None,
    roadmap: str | Path | None = None,
    roadmap_check: float | None = None,
    roadmap_max_mb: float = DEFAULT_ROADMAP_MAX_MB,
) -> PlanResult:
    """Plan a problem (or a scene name or file, loaded with ``seed``) as ``hsplan plan`` does.

    Args:
        problem: what :func:`load` returns, or what it takes.
        planner: a registered name (:func:`planners`) or a
            :class:`~hsplan.planning.base.Planner` instance (a planner of your own).
        time: wall-clock limit [s]; with neither ``time`` nor ``samples``, 30 s.
        samples: cap on samples drawn; alone, it makes the run deterministic for a seed.
        first: stop at the first solution.
        cost: stop once a path costs at most this.
        seed: the planner's seed (and goal resolution's, when ``problem`` is a name).
        params: parameter overrides of a planner given by name (``--set KEY=VALUE``).
        simplify: simplify the path after planning (off the clock; the planner's own path
            stays in ``raw_path``); or the :class:`~hsplan.planning.simplify.SimplifyOptions`.
        trajectory: time the path under the robot's limits into ``result.trajectory``.
        rate: the trajectory's sampling rate [Hz].
        observer: called with a :class:`~hsplan.planning.result.Progress` after every batch.
        roadmap: a roadmap file (``--roadmap``): started from if it exists, then written with
            this run's roadmap (planners on the LazyPRM* engine).
        roadmap_check: seconds spent checking the roadmap's edges before it is written
            (``--roadmap-check``; None: half the run's planning time, at most 30 s; 0: none).
        roadmap_max_mb: the largest roadmap file written [MiB] (``--roadmap-max-mb``); a
            larger roadmap is not saved, and ``result.roadmap.not_saved`` says so.

    Returns:
        The typed result: ``status``, ``path`` (``waypoints`` as an array), ``final_cost``,
        ``cost_trace`` (``costs``), counters, and ``trajectory``. A run without a path is a
        result too (``TIMED_OUT``), not an exception.
    """
    if not isinstance(problem, Problem):
        problem = load(problem, seed=seed)
    budget = Budget(
        time=time if time is not None or samples is not None else DEFAULT_TIME,
        max_samples=samples,
        first=first,
        cost=cost,
    )
    options = SimplifyOptions() if simplify is True else simplify or None
    if roadmap is None:
        result = run_plan(problem, planner, budget, seed, params, observer, options)
    else:
        from hsplan.planning import planner_instance
        from hsplan.planning.roadmaps import plan_with_file

        instance = planner_instance(planner, params)
        planned = problem
        result = plan_with_file(
            Path(roadmap),
            planned,
            instance,
            lambda memory: run_plan(
                planned, instance, budget, seed, None, observer, options, memory
            ),
            roadmap_check,
            int(roadmap_max_mb * 2**20),
        )
    if trajectory and result.status is PlanStatus.SUCCESS:
        from hsplan.trajectory.timed import add_trajectory

        result = add_trajectory(problem, result, rate)
    return result


@dataclass(frozen=True)
class PlannerInfo:
    """A planner that :func:`plan` and benches accept by name."""

    name: str
    summary: str
    origin: str  #: ``"hsplan"`` (built in), or the plugin's distribution and version
    params: type[PlannerParams]  #: its parameter model (pydantic): fields, defaults, ranges
    unavailable: str | None  #: why it cannot run here (a missing optional library), or None


def planners() -> list[PlannerInfo]:
    """Every planner, built in or from an installed plugin (entry-point group
    ``hsplan.planners``); :func:`hsplan.planning.registry.plugin_problems` says why a
    plugin was skipped."""
    return [
        PlannerInfo(
            name, entry.cls.summary, entry.origin, entry.cls.Params, entry.cls.unavailable()
        )
        for name, entry in registered().items()
    ]


def benchmark(
    spec: str | Path | BenchSpec,
    out: str | Path | None = None,
    *,
    planners: list[str] | None = None,
    trials: int | None = None,
    time: float | None = None,
    seed: int | None = None,
    workers: int | None = None,
    resume: bool = False,
    on_record: Callable[[dict[str, Any]], None] | None = None,
) -> BenchRun:
    """Run a bench as ``hsplan bench`` does and write its reports into ``out`` (default
    ``results/bench-NAME``).

    ``spec`` is a bench file, a bundled bench's name (``table1``) or a
    :class:`~hsplan.bench.spec.BenchSpec`; ``planners`` with a scene name or a bench replace
    its entries, one per planner. ``trials``, ``time`` and ``seed`` override the bench's.
    ``on_record`` receives each run's record as it finishes. Returns the folder, the bench
    and every run's record.
    """
    if isinstance(spec, BenchSpec):
        if planners is not None:
            raise ConfigError("planners: give them with a bench file or scene name, not a spec")
        update = {"trials": trials, "time": time, "seed": seed}
        chosen = spec.model_copy(update={k: v for k, v in update.items() if v is not None})
        chosen = BenchSpec.model_validate(chosen.model_dump())
    else:
        listed = ",".join(planners) if planners is not None else None
        chosen = spec_from_options([str(spec)], listed, trials, time, seed)
    folder = Path(out) if out is not None else Path("results") / f"bench-{chosen.name}"
    return run_bench(chosen, folder, resume=resume, workers=workers, on_record=on_record)


def _problem_of(result: PlanResult, problem: Problem | None) -> Problem:
    """The problem a result was planned on: given, or rebuilt from the scene it names."""
    if problem is not None:
        return problem
    from hsplan.viewer.replay import scene_of

    rebuilt = load_problem(scene_of(result), seed=result.seed)
    if result.robot_sha256 is not None and rebuilt.robot.digest() != result.robot_sha256:
        raise ConfigError(
            f"the robot of scene '{result.scene}' changed since the result was planned "
            "(its digest differs); pass the problem it was planned on"
        )
    return rebuilt


def plot(result: PlanResult, out: str | Path, *, problem: Problem | None = None) -> Path:
    """Draw the result from above (``hsplan plan --plot``) into the PNG ``out``. Without
    ``problem``, the scene the result names is loaded again (checked against its digest)."""
    from hsplan.figures import plot_plan

    return plot_plan(_problem_of(result, problem), result, out)


def replay(result: PlanResult, out: str | Path, *, problem: Problem | None = None) -> Path:
    """Write the 3D replay page of the result (``hsplan plan --html``; needs the
    ``hsplan[viewer]`` extra): one self-contained HTML file."""
    from hsplan.viewer.replay import write_replay
    from hsplan.viewer.three import require_viewer

    require_viewer()
    if result.path is None:
        raise ConfigError(f"the result has no path to replay (status {result.status.value})")
    target = Path(out)
    write_replay(_problem_of(result, problem), result, target)
    return target


__all__ = [
    "DEFAULT_TIME",
    "PlannerInfo",
    "benchmark",
    "load",
    "plan",
    "planners",
    "plot",
    "replay",
]
