"""`hsplan plan` and `hsplan planners`: plan a scene with a registered planner."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from hsplan.cli.base import Table, app
from hsplan.cli.output import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    build_progress,
    console,
    error_console,
    interruptible,
    live_planning,
    print_json,
    report_error,
    user_errors,
)
from hsplan.config.data import resolve_scene
from hsplan.config.loading import load_scene
from hsplan.defaults import DEFAULT_PLANNER, DEFAULT_SIMPLIFY_TIME
from hsplan.errors import (
    GoalUnreachableError,
    HsplanError,
    ProblemError,
    StartInCollisionError,
)
from hsplan.io import check_distinct, check_output, write_atomic
from hsplan.limits import (
    DEFAULT_ROADMAP_MAX_MB,
    MAX_RATE,
    MAX_ROADMAP_BYTES,
    MAX_SAMPLES,
    MAX_SEED,
    MAX_TIME,
)
from hsplan.trajectory import DEFAULT_RATE


@app.command()
def plan(
    scene: Annotated[
        str,
        typer.Argument(
            help="Scene YAML file, or the name of a bundled scene (`hsplan scenes`).",
            show_default=False,
        ),
    ],
    planner: Annotated[
        str, typer.Option(help="Planner name (see `hsplan planners`).")
    ] = DEFAULT_PLANNER,
    time: Annotated[
        float | None,
        typer.Option(
            "--time",
            min=0.001,
            max=MAX_TIME,
            help="Wall-clock budget [s] (default 30 without --max-samples).",
        ),
    ] = None,
    max_samples: Annotated[
        int | None,
        typer.Option(min=1, max=MAX_SAMPLES, help="Cap on samples drawn (deterministic budget)."),
    ] = None,
    first: Annotated[
        bool, typer.Option("--first", help="Stop at the first solution (after its re-check).")
    ] = False,
    cost: Annotated[
        float | None,
        typer.Option(
            "--cost", min=1e-6, max=1e9, help="Stop once the best path costs at most COST."
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option(min=0, max=MAX_SEED, help="Seed of every random choice.")
    ] = 0,
    out: Annotated[
        Path | None,
        typer.Option(help="Result JSON file (default results/<scene>-<planner>-<seed>.json)."),
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Also write a top-down PNG of the result.")
    ] = None,
    html: Annotated[
        Path | None,
        typer.Option("--html", help="Also write a 3D replay page (as `hsplan replay`)."),
    ] = None,
    roadmap: Annotated[
        Path | None,
        typer.Option(
            "--roadmap",
            help="Start from the roadmap in FILE if it exists (made in the same world, robot "
            "and engine settings; another target is fine) and save this run's roadmap there "
            "(coupled, harmonious).",
        ),
    ] = None,
    roadmap_check: Annotated[
        float | None,
        typer.Option(
            "--roadmap-check",
            min=0.0,
            max=MAX_TIME,
            metavar="SECONDS",
            help="With --roadmap: time for checking the roadmap's edges before it is saved, "
            "nearest the start and goal first, off the planning clock [default: half the run's "
            "planning time, at most 30 s; 0: none].",
            show_default=False,
        ),
    ] = None,
    roadmap_max_mb: Annotated[
        float,
        typer.Option(
            "--roadmap-max-mb",
            min=1.0,
            max=MAX_ROADMAP_BYTES / 2**20,
            metavar="MIB",
            help="With --roadmap: the largest roadmap file written; a larger roadmap is not "
            "saved (said on stderr).",
        ),
    ] = DEFAULT_ROADMAP_MAX_MB,
    simplify_time: Annotated[
        float,
        typer.Option(
            min=0.001,
            max=MAX_TIME,
            help="Time for simplifying the path after planning [s] (with --max-samples and no "
            "--time: 25 rounds instead, deterministic).",
        ),
    ] = DEFAULT_SIMPLIFY_TIME,
    raw: Annotated[
        bool,
        typer.Option("--raw", help="Keep the planner's own path: no simplification."),
    ] = False,
    smooth: Annotated[
        bool, typer.Option("--smooth", help="Simplification also cuts corners (B-spline step).")
    ] = False,
    rate: Annotated[
        float,
        typer.Option(min=1.0, max=MAX_RATE, help="Sampling rate of the trajectory [Hz]."),
    ] = DEFAULT_RATE,
    no_trajectory: Annotated[
        bool,
        typer.Option("--no-trajectory", help="Do not time the path into a trajectory."),
    ] = False,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Planner parameter override KEY=VALUE (repeatable)."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result JSON instead of a summary.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No live progress and no summary.")
    ] = False,
) -> None:
    """Plan a path for a scene; write the path and statistics as JSON.

    Stops at the time limit or sample cap, or earlier with --first or --cost; the result
    records why (`stopped_by`). The path is then simplified (`path`; the planner's own is
    `raw_path`) and timed under the robot's limits into `trajectory` (`hsplan export` writes
    it for a controller); both run after the planning clock. Exit code 0: path found; 1: no path within the budget (or a
    path the final re-check rejected); 2: bad input or a problem that cannot be planned (start
    invalid, goal unreachable); 130: interrupted by Ctrl-C or SIGTERM (the best path so far is
    written with status INTERRUPTED; nothing is written if there was none).
    """
    from hsplan.planning import Budget, PlanResult, PlanStatus, SimplifyOptions
    from hsplan.planning import plan as run_plan
    from hsplan.planning.registry import make_planner, parse_overrides, resolve_params
    from hsplan.planning.roadmaps import plan_with_file
    from hsplan.problem import load_problem

    with user_errors():
        scene_path = resolve_scene(scene)
        overrides = parse_overrides(set_ or [])
        params = resolve_params(planner, overrides)
        budget = Budget(
            time=time if time is not None or max_samples is not None else 30.0,
            max_samples=max_samples,
            first=first,
            cost=cost,
        )
        simplify = None if raw else SimplifyOptions(time=simplify_time, smooth=smooth)
        if out is not None:
            check_output(out, "--out")
        if roadmap_check is not None and roadmap is None:
            raise HsplanError("option '--roadmap-check': checks the roadmap --roadmap saves")
        if roadmap_max_mb != DEFAULT_ROADMAP_MAX_MB and roadmap is None:
            raise HsplanError("option '--roadmap-max-mb': caps the roadmap --roadmap saves")
        if roadmap is not None:
            check_output(roadmap, "--roadmap")
        if plot is not None:
            check_output(plot, "--plot")
        if html is not None:
            from hsplan.viewer.three import require_viewer

            check_output(html, "--html")
            require_viewer()
        pictures = {"--plot": plot, "--html": html, "--roadmap": roadmap}
        check_distinct({"--out": out, **pictures}, {"the scene file": scene_path})
    with interruptible("stopped before a path was found; nothing written"):
        try:
            with build_progress("reachability map (first use)") as progress:
                problem = load_problem(scene_path, seed=seed, progress=progress)
        except ProblemError as error:
            report_error(error)
            status = (
                PlanStatus.INVALID_START
                if isinstance(error, StartInCollisionError)
                else (
                    PlanStatus.GOAL_UNREACHABLE
                    if isinstance(error, GoalUnreachableError)
                    else PlanStatus.INVALID_INPUT
                )
            )
            failed = PlanResult(
                scene=scene_path.stem,
                robot="",
                planner=planner,
                parameters=params.model_dump(),
                seed=seed,
                budget=budget,
                status=status,
                message=str(error),
                scene_file=str(scene_path.resolve()),
                scene_sha256=load_scene(scene_path).digest(scene_path),
            )
            with user_errors():
                _emit(failed, out, scene_path.stem, as_json)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except HsplanError as error:
            report_error(error)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        with user_errors():
            if out is None:
                default = _default_out(problem.name, planner, seed)
                check_output(default, "--out", create_parent=True)
                check_distinct({"--out": default, **pictures}, {"the scene file": scene_path})
            title = f"{problem.name} / {planner}"
            live = live_planning(
                title, budget.time, budget.max_samples, enabled=not (quiet or as_json)
            )
            instance = make_planner(planner, overrides)
            with live as observer:
                if roadmap is None:
                    result = run_plan(problem, instance, budget, seed, None, observer, simplify)
                else:
                    result = plan_with_file(
                        roadmap,
                        problem,
                        instance,
                        lambda memory: run_plan(
                            problem, instance, budget, seed, None, observer, simplify, memory
                        ),
                        roadmap_check,
                        int(roadmap_max_mb * 2**20),
                    )
            if not no_trajectory and result.status is PlanStatus.SUCCESS:
                from hsplan.trajectory.timed import add_trajectory

                result = add_trajectory(problem, result, rate)
            if result.status is PlanStatus.INTERRUPTED and result.path is None:
                error_console().print(
                    "interrupted: no path found yet; nothing written", markup=False
                )
                raise typer.Exit(EXIT_INTERRUPTED)
            target = _emit(result, out, problem.name, as_json)
    html = _write_pictures(problem, result, target, plot, html)
    if not (as_json or quiet):
        _print_plan(result, target, plot, html)
    raise typer.Exit(result.status.exit_code)


def _write_pictures(
    problem: Any, result: Any, target: Path, plot: Path | None, html: Path | None
) -> Path | None:
    """``--plot`` and ``--html``, once the result is written (so that Ctrl-C here keeps it);
    the replay page written, or None (no path: said on stderr)."""
    with interruptible(f"the result {target} is written, the pictures are not"), user_errors():
        if plot is not None:
            from hsplan.figures import plot_plan

            plot_plan(problem, result, plot)
        if html is not None and result.path is None:
            error_console().print(f"no path: the replay page {html} is not written", markup=False)
            return None
        if html is not None:
            from hsplan.viewer.replay import write_replay

            write_replay(problem, result, html)
    return html


def _default_out(scene_name: str, planner: str, seed: int) -> Path:
    """``results/<scene>-<planner>-<seed>.json`` (``ompl:X`` written ``ompl-X``)."""
    return Path("results") / f"{scene_name}-{planner.replace(':', '-')}-{seed}.json"


def _emit(result: Any, out: Path | None, scene_name: str, as_json: bool) -> Path:
    target = out if out is not None else _default_out(scene_name, result.planner, result.seed)
    text = result.model_dump_json(indent=2)
    write_atomic(target, text + "\n", create_parent=out is None)
    if as_json:
        typer.echo(text)
    return target


def _print_plan(result: Any, target: Path, plot: Path | None, html: Path | None) -> None:
    out = console()
    c = result.counters
    out.print(
        f"{result.scene} / {result.planner} / seed {result.seed}: {result.status.value}"
        + (f" (stopped by {result.stopped_by})" if result.stopped_by else ""),
        markup=False,
    )
    if result.message:
        out.print(f"  {result.message}", markup=False)
    if result.initial_solution_time is not None:
        out.print(
            f"  initial solution {result.initial_solution_time:.2f} s, planner's final cost "
            f"{result.raw_cost if result.raw_cost is not None else result.final_cost:.3f} "
            f"after {len(result.cost_trace)} improvements",
            markup=False,
        )
    simplified = result.raw_path is not None and result.path is not None and c.time_simplify > 0
    if simplified and result.raw_cost and result.final_cost is not None:
        out.print(
            f"  simplified in {c.time_simplify:.2f} s: cost {result.raw_cost:.3f} -> "
            f"{result.final_cost:.3f} ({result.final_cost / result.raw_cost:.2f}x), "
            f"{len(result.raw_path.waypoints)} -> {len(result.path.waypoints)} waypoints",
            markup=False,
        )
    if result.trajectory is not None:
        t = result.trajectory
        out.print(
            f"  trajectory: {t.duration:.2f} s, {len(t.time)} samples (timed in "
            f"{c.time_trajectory:.2f} s)",
            markup=False,
        )
    for step in result.steps or []:
        found = (
            f"first path {step.initial_solution_time:.2f} s, cost {step.raw_cost:.3f} -> "
            f"{step.final_cost:.3f}"
            if step.final_cost is not None and step.initial_solution_time is not None
            else "no path"
        )
        share = f" of {step.budget.time:.2f} s" if step.budget.time is not None else ""
        recalled = f", {step.counters.recalled} vertices kept" if step.counters.recalled else ""
        out.print(
            f"  step {step.name}: {step.status.value} at {step.started:.2f} s, {found}, "
            f"{step.time:.2f} s{share}{recalled}",
            markup=False,
        )
    if result.roadmap is not None:
        _print_roadmap(out, result.roadmap)
    for stage in result.stages or []:
        found = (
            f"first path {stage.initial_solution_time:.2f} s, cost {stage.cost:.3f}"
            if stage.solved
            else "no path"
        )
        share = f" of {stage.share:.2f} s" if stage.share is not None else ""
        retry = f" (retry {stage.attempt})" if stage.attempt else ""
        out.print(
            f"  stage {stage.name}{retry}: {stage.time:.2f} s{share}, {stage.samples} samples, {found}",
            markup=False,
        )
    out.print(
        f"  {c.samples} samples, {c.vertices} vertices, {c.edges} edges, {c.edge_checks} edges checked "
        f"({c.invalid_edges} invalid), {c.searches} searches in {c.time_total:.2f} s",
        markup=False,
    )
    out.print(
        f"  {c.edges_rejected} candidate edges rejected by the floor filter; edge states checked "
        f"{c.edge_states}, skipped by early exit {c.edge_states_saved}; "
        f"{c.expansions} search expansions",
        markup=False,
    )
    shares = c.shares()
    out.print(
        f"  time: collision {c.time_collision:.2f} s ({shares['collision']:.0%}), "
        f"nearest neighbours {c.time_nearest:.2f} s ({shares['nearest']:.0%}), "
        f"search {c.time_search:.2f} s ({shares['search']:.0%}), "
        f"sampling {c.time_sampling:.2f} s ({shares['sampling']:.0%}), "
        f"goals {c.time_goals:.2f} s ({shares['goals']:.0%}), "
        f"setup {c.time_setup:.2f} s ({shares['setup']:.0%}), "
        f"bookkeeping {c.time_bookkeeping:.2f} s ({shares['bookkeeping']:.0%})",
        markup=False,
    )
    if result.regions is not None:
        r = result.regions
        out.print(
            f"  regions ({r.source}): {r.time:.2f} s on the planning clock, R_m {r.manipulation_cells} "
            f"of {r.manipulation_cells + r.base_cells} cells (PMF mass {r.manipulation_mass:.2f}); "
            f"vertices R_m {r.vertices_manipulation}, R_b {r.vertices_base}; {c.goals} goals",
            markup=False,
        )
    written = f"  result: {target}" + (f", plot: {plot}" if plot else "")
    out.print(written + (f", replay: {html}" if html else ""), markup=False)


@app.command()
def planners(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the registered planners (built in, and those of installed plugins, with their
    origin) with their parameters and defaults. A plugin that cannot be used is reported on
    stderr and skipped."""
    from rich.markup import escape

    from hsplan.planning.registry import planner_catalog, plugin_problems

    with user_errors():
        rows = planner_catalog()
    for problem in plugin_problems():
        error_console().print(f"warning: {problem}", markup=False)
    if as_json:
        print_json(rows)
        return
    table = Table(title="planners")
    for column in ("name", "parameter", "value", "description"):
        table.add_column(column)
    for row in rows:
        summary = row["summary"]
        if row["origin"] != "hsplan":
            summary += f" (plugin: {row['origin']})"
        if row["unavailable"]:
            summary += f" (unavailable: {row['unavailable']})"
        table.add_row(row["name"], "", "", escape(summary))
        for key, spec in row["parameters"].items():
            table.add_row("", key, str(spec["value"]), spec["description"])
    console().print(table)


def _print_roadmap(out: Any, report: Any) -> None:
    """What the run did with its roadmap file: recalled, refreshed, checked ahead, saved."""
    from hsplan.planning.changes import WorldChange

    if report.recalled:
        change = WorldChange(tuple(report.added), tuple(report.moved), tuple(report.removed))
        changed = "" if change.none else change.describe()
        line = (
            f"  roadmap {report.file}: {report.vertices} vertices, {report.edges} edges "
            f"recalled in {report.read_time:.2f} s"
        )
        if changed:
            line += (
                f"; the world changed ({changed}): {report.near_vertices} vertices near it, "
                f"{report.near_dropped} touching it dropped with {report.near_dropped_edges} "
                "edges"
                + (
                    f", {report.suspect_vertices} checked again before use"
                    if report.suspect_vertices
                    else ""
                )
                + f"; {report.unchecked_again} edges unchecked again, "
                f"{report.kept_checked} kept as checked"
            )
        out.print(line, markup=False)
    if report.not_saved:
        error_console().print(f"warning: {report.not_saved}", markup=False)
    elif report.saved_bytes:
        dropped = (
            f" ({report.dropped_vertices} colliding vertices dropped with "
            f"{report.dropped_edges} edges)"
            if report.dropped_vertices
            else ""
        )
        out.print(
            f"  roadmap saved{dropped}: {report.saved_vertices} vertices, {report.saved_edges} edges, "
            f"{report.saved_bytes / 2**20:.1f} MiB in {report.save_time:.2f} s, after checking "
            f"{report.ahead_valid + report.ahead_dropped} edges ahead in {report.ahead_time:.2f} s",
            markup=False,
        )
