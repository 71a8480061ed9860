"""Typer commands. Each hands off to one library function; output and exit codes live here."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from time import perf_counter
from typing import Annotated, Any

import numpy as np
import typer
from rich.table import Table as RichTable
from rich.text import Text

from hsplan import __version__
from hsplan.cli.output import (
    EXIT_BAD_INPUT,
    build_progress,
    console,
    print_json,
    report_error,
    user_errors,
)
from hsplan.config.loading import (
    load_model,
    load_robot_config,
    load_scene,
    robot_config_dir,
    robot_names,
)
from hsplan.config.robot import RobotConfig
from hsplan.config.scene import Scene
from hsplan.errors import (
    ConfigError,
    GoalUnreachableError,
    HsplanError,
    ProblemError,
    StartInCollisionError,
)
from hsplan.problem import Problem, build_problem, load_problem
from hsplan.robot.model import RobotModel


class Table(RichTable):
    """A rich table whose cells are literal text (scene data may contain brackets)."""

    def add_row(self, *cells: Any, **kwargs: Any) -> None:
        super().add_row(*(Text(c) if isinstance(c, str) else c for c in cells), **kwargs)


app = typer.Typer(
    name="hsplan",
    help="Harmonious sampling for mobile manipulation planning (Kang, Kim and Yoon, IROS 2019).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hsplan {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """hsplan: plan base and arm together only where it matters."""


# --- validate -------------------------------------------------------------------------------


def problem_summary(problem: Problem, seconds: float) -> dict[str, Any]:
    """What ``hsplan validate`` reports for one scene (JSON-ready)."""
    goal = problem.goal_resolution
    return {
        "scene": problem.name,
        "file": str(problem.scene_path) if problem.scene_path else None,
        "robot": problem.robot.name,
        "dof": problem.robot.dof,
        "obstacles": len(problem.scene.obstacles),
        "collision_pairs": problem.checker.pair_count,
        "start_valid": True,
        "start": problem.start.tolist(),
        "goal_method": goal.method,
        "goal_base_samples": goal.base_samples,
        "goal_position_error_m": goal.position_error,
        "goal_orientation_error_rad": goal.orientation_error,
        "goal": problem.goal.tolist(),
        "joint_names": problem.robot.joint_names,
        "seconds": seconds,
    }


@app.command()
def validate(
    scenes: Annotated[list[Path], typer.Argument(help="Scene YAML files.", show_default=False)],
    seed: Annotated[int, typer.Option(help="Seed of goal resolution by IK.")] = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print JSON instead of a summary.")
    ] = False,
) -> None:
    """Load each scene and its robot, check the start and resolve the goal."""
    robots: dict[Path, RobotModel] = {}
    records: list[dict[str, Any]] = []
    failures = 0
    for path in scenes:
        start = perf_counter()
        try:
            scene = load_scene(path)
            config, config_path = load_robot_config(
                scene.robot, relative_to=path.parent, source=path
            )
            key = config_path.resolve()
            if key not in robots:
                robots[key] = RobotModel(config, config_path)
            with build_progress("reachability map (first use)") as progress:
                problem = build_problem(
                    scene, path, seed=seed, robot=robots[key], progress=progress
                )
        except HsplanError as error:
            failures += 1
            records.append(
                {"file": str(path), "error": str(error), "error_type": type(error).__name__}
            )
            if not as_json:
                report_error(error)
            continue
        records.append(problem_summary(problem, perf_counter() - start))
    if as_json:
        print_json(records)
    else:
        _print_validation([r for r in records if "error" not in r])
    if failures:
        raise typer.Exit(EXIT_BAD_INPUT)


def _print_validation(records: list[dict[str, Any]]) -> None:
    if not records:
        return
    table = Table(title="hsplan validate", show_lines=False)
    for column in ("scene", "robot", "DoF", "obstacles", "start", "goal", "time (s)"):
        table.add_column(column)
    for r in records:
        goal = f"found ({r['goal_method']}, {r['goal_base_samples']} base poses)"
        table.add_row(
            r["scene"],
            r["robot"],
            str(r["dof"]),
            str(r["obstacles"]),
            "valid",
            goal,
            f"{r['seconds']:.2f}",
        )
    console().print(table)


# --- robots -------------------------------------------------------------------------------


def robot_details(robot: RobotModel) -> dict[str, Any]:
    """What ``hsplan robots --show`` reports (JSON-ready)."""
    config = robot.config
    joints = [
        {
            "name": "base_x",
            "kind": "base",
            "lower": None,
            "upper": None,
            "weight": robot.weights[0],
        },
        {
            "name": "base_y",
            "kind": "base",
            "lower": None,
            "upper": None,
            "weight": robot.weights[1],
        },
        {
            "name": "base_theta",
            "kind": "continuous",
            "lower": -np.pi,
            "upper": np.pi,
            "weight": robot.weights[2],
        },
    ]
    for joint, weight in zip(robot.arm_joints, robot.weights[3:], strict=True):
        joints.append(
            {
                "name": joint.name,
                "kind": joint.kind,
                "lower": joint.lower,
                "upper": joint.upper,
                "weight": weight,
            }
        )
    return {
        "name": robot.name,
        "description": config.description,
        "file": str(robot.config_path) if robot.config_path else None,
        "urdf": str(robot.urdf_path),
        "srdf": str(robot.srdf_path) if robot.srdf_path else None,
        "dof": robot.dof,
        "end_effector": config.end_effector,
        "joints": [
            {k: (float(v) if isinstance(v, np.floating) else v) for k, v in j.items()}
            for j in joints
        ],
        "postures": config.postures,
        "locked_joints": robot.locked_values,
        "self_collision_pairs": len(robot.geom_model.collisionPairs),
        "bodies": robot.geom_model.ngeoms,
    }


@app.command()
def robots(
    show: Annotated[str | None, typer.Option(help="Show one robot in detail.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the robot configs in configs/robots/ (or show one with --show NAME)."""
    with user_errors():
        if show is not None:
            config, path = load_robot_config(show)
            details = robot_details(RobotModel(config, path))
            if as_json:
                print_json(details)
            else:
                _print_robot(details)
            return
        rows: list[dict[str, Any]] = []
        for name in robot_names():
            config = load_model(robot_config_dir() / f"{name}.yaml", RobotConfig)
            rows.append(
                {
                    "name": name,
                    "dof": config.dof,
                    "description": config.description,
                    "postures": sorted(config.postures),
                }
            )
    if as_json:
        print_json(rows)
        return
    table = Table(title=f"robots in {robot_config_dir()}")
    for column in ("name", "DoF", "postures", "description"):
        table.add_column(column)
    for row in rows:
        table.add_row(row["name"], str(row["dof"]), ", ".join(row["postures"]), row["description"])
    console().print(table)


def _print_robot(details: dict[str, Any]) -> None:
    out = console()
    out.print(f"{details['name']}: {details['description']}")
    out.print(f"  config: {details['file']}")
    out.print(f"  URDF: {details['urdf']}")
    out.print(f"  SRDF: {details['srdf']}")
    out.print(
        f"  end effector: {details['end_effector']}; {details['bodies']} collision bodies, "
        f"{details['self_collision_pairs']} self-collision pairs after the SRDF"
    )
    table = Table(title="planned degrees of freedom (Eq. 3 weights)")
    for column in ("#", "joint", "kind", "lower", "upper", "weight"):
        table.add_column(column)
    for i, j in enumerate(details["joints"]):
        lower = "workspace" if j["lower"] is None else f"{j['lower']:.4f}"
        upper = "workspace" if j["upper"] is None else f"{j['upper']:.4f}"
        table.add_row(str(i), j["name"], j["kind"], lower, upper, f"{j['weight']:.3f}")
    out.print(table)
    postures = Table(title="postures [rad]")
    postures.add_column("name")
    postures.add_column("values")
    for name, values in details["postures"].items():
        postures.add_row(name, ", ".join(f"{v:.4f}" for v in values))
    out.print(postures)
    out.print(
        "  locked joints: " + ", ".join(f"{k}={v:.4g}" for k, v in details["locked_joints"].items())
    )


# --- plan ---------------------------------------------------------------------------------

DEFAULT_PLANNER = "coupled"


@app.command()
def plan(
    scene: Annotated[Path, typer.Argument(help="Scene YAML file.", show_default=False)],
    planner: Annotated[
        str, typer.Option(help="Planner name (see `hsplan planners`).")
    ] = DEFAULT_PLANNER,
    time: Annotated[
        float | None,
        typer.Option("--time", help="Wall-clock budget [s] (default 30 without --max-samples)."),
    ] = None,
    max_samples: Annotated[
        int | None, typer.Option(help="Cap on samples drawn (deterministic budget).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of every random choice.")] = 0,
    out: Annotated[
        Path | None,
        typer.Option(help="Result JSON file (default results/<scene>-<planner>-<seed>.json)."),
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Also write a top-down PNG of the result.")
    ] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="Planner parameter override KEY=VALUE (repeatable)."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the result JSON instead of a summary.")
    ] = False,
) -> None:
    """Plan a path for a scene; write the path and statistics as JSON.

    Exit code 0: path found; 1: no path within the budget; 2: bad input or a problem that
    cannot be planned (start invalid, goal unreachable).
    """
    from hsplan.planning import Budget, PlanResult, PlanStatus
    from hsplan.planning import plan as run_plan
    from hsplan.planning.registry import parse_overrides, resolve_params

    with user_errors():
        overrides = parse_overrides(set_ or [])
        params = resolve_params(planner, overrides)
        if time is not None and time <= 0:
            raise ConfigError(f"--time must be positive, got {time}")
        if max_samples is not None and max_samples <= 0:
            raise ConfigError(f"--max-samples must be positive, got {max_samples}")
        budget = Budget(
            time=time if time is not None or max_samples is not None else 30.0,
            max_samples=max_samples,
        )
    try:
        with build_progress("reachability map (first use)") as progress:
            problem = load_problem(scene, seed=seed, progress=progress)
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
            scene=scene.stem,
            robot="",
            planner=planner,
            parameters=params.model_dump(),
            seed=seed,
            budget=budget,
            status=status,
            message=str(error),
        )
        with user_errors():
            _emit(failed, out, scene.stem, as_json)
        raise typer.Exit(EXIT_BAD_INPUT) from None
    except HsplanError as error:
        report_error(error)
        raise typer.Exit(EXIT_BAD_INPUT) from None
    with user_errors():
        result = run_plan(problem, planner, budget, seed, overrides)
        target = _emit(result, out, problem.name, as_json)
        if plot is not None:
            from hsplan.plot import plot_plan

            plot_plan(problem, result, plot)
    if not as_json:
        _print_plan(result, target, plot)
    raise typer.Exit(result.status.exit_code)


def _emit(result: Any, out: Path | None, scene_name: str, as_json: bool) -> Path:
    from hsplan.io import write_atomic

    target = (
        out
        if out is not None
        else Path("results") / f"{scene_name}-{result.planner}-{result.seed}.json"
    )
    text = result.model_dump_json(indent=2)
    write_atomic(target, text + "\n")
    if as_json:
        typer.echo(text)
    return target


def _print_plan(result: Any, target: Path, plot: Path | None) -> None:
    out = console()
    c = result.counters
    out.print(
        f"{result.scene} / {result.planner} / seed {result.seed}: {result.status.value}",
        markup=False,
    )
    if result.initial_solution_time is not None:
        out.print(
            f"  initial solution {result.initial_solution_time:.2f} s, final cost {result.final_cost:.3f} "
            f"after {len(result.cost_trace)} improvements",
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
    out.print(f"  result: {target}" + (f", plot: {plot}" if plot else ""), markup=False)


@app.command()
def planners(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the registered planners with their parameters and defaults."""
    from hsplan.planning.registry import PLANNERS, planner_config_path, resolve_params

    rows: list[dict[str, Any]] = []
    with user_errors():
        for name, cls in PLANNERS.items():
            params = resolve_params(name)
            rows.append(
                {
                    "name": name,
                    "summary": cls.summary,
                    "config": str(planner_config_path(name)),
                    "parameters": {
                        key: {"value": getattr(params, key), "description": field.description or ""}
                        for key, field in cls.Params.model_fields.items()
                    },
                }
            )
    if as_json:
        print_json(rows)
        return
    table = Table(title="planners")
    for column in ("name", "parameter", "value", "description"):
        table.add_column(column)
    for row in rows:
        table.add_row(row["name"], "", "", row["summary"])
        for key, spec in row["parameters"].items():
            table.add_row("", key, str(spec["value"]), spec["description"])
    console().print(table)


# --- regions ------------------------------------------------------------------------------


@app.command()
def regions(
    target: Annotated[
        str,
        typer.Argument(
            help="A scene YAML file, or 'precompute' (with --robot).", show_default=False
        ),
    ],
    robot: Annotated[str | None, typer.Option(help="Robot config for 'precompute'.")] = None,
    cache: Annotated[
        Path | None,
        typer.Option(
            help="Cache folder of reachability maps (default: user cache, $HSPLAN_CACHE_DIR)."
        ),
    ] = None,
    samples: Annotated[
        int | None, typer.Option(help="'precompute': arm samples (default 400000).")
    ] = None,
    rebuild: Annotated[bool, typer.Option(help="'precompute': rebuild even if cached.")] = False,
    out: Annotated[
        Path | None, typer.Option(help="Regions grid file (default results/<scene>-regions.npz).")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Also write a top-down PNG (the paper's Fig. 2).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of goal resolution and region probes.")] = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the JSON summary instead of a table.")
    ] = False,
) -> None:
    """Manipulation regions R_m: `hsplan regions precompute --robot NAME` builds and caches the
    arm's reachability map; `hsplan regions SCENE` computes R_m for a scene and writes the grid
    (.npz), a JSON summary beside it and, with --plot, a PNG."""
    from hsplan.regions.reachability import ReachabilityParams, load_or_build

    with user_errors():
        if target == "precompute":
            if robot is None:
                raise ConfigError(
                    "'hsplan regions precompute' needs --robot NAME; valid choices: "
                    + ", ".join(robot_names())
                )
            config, path = load_robot_config(robot)
            model = RobotModel(config, path)
            params = (
                ReachabilityParams(samples=samples) if samples is not None else ReachabilityParams()
            )
            start = perf_counter()
            with build_progress("reachability map") as progress:
                reach, file, built = load_or_build(
                    model, params, cache, progress=progress, rebuild=rebuild
                )
            record = {
                "robot": model.name,
                "file": str(file),
                "built": built,
                "seconds": perf_counter() - start,
                "voxels": len(reach.keys),
                "valid_samples": reach.valid_samples,
                "samples": reach.params.samples,
                "build_seconds": reach.build_seconds,
            }
            if as_json:
                print_json(record)
            else:
                verb = "built" if built else "up to date"
                console().print(
                    f"reachability map of {model.name} {verb}: {file} ({record['voxels']} voxels from "
                    f"{reach.valid_samples} self-collision-free samples; built in {reach.build_seconds:.1f} s)",
                    markup=False,
                )
            return
        from hsplan.regions.regions import compute_regions, save_regions

        scene_path = Path(target)
        with build_progress("reachability map") as progress:
            problem = load_problem(scene_path, seed=seed, cache_dir=cache, progress=progress)
        reach, _, _ = load_or_build(problem.robot, cache_dir=cache)
        result = compute_regions(problem, reach)
        grid_file = out if out is not None else Path("results") / f"{problem.name}-regions.npz"
        save_regions(result, grid_file)
        summary = {**result.summary(), "file": str(grid_file)}
        summary_file = grid_file.with_suffix(".json")
        from hsplan.io import write_atomic

        write_atomic(summary_file, json.dumps(summary, indent=2) + "\n")
        if plot is not None:
            from hsplan.plot import plot_regions

            plot_regions(problem, result, plot)
    if as_json:
        print_json(summary)
        return
    table = Table(title=f"manipulation regions of {problem.name}")
    table.add_column("cells")
    table.add_column("count")
    for key in (
        "cells",
        "manipulation_cells",
        "reachability_cells",
        "narrow_passage_cells",
        "both",
        "base_cells",
        "gvg_points",
    ):
        table.add_row(key.replace("_", " "), str(summary[key]))
    console().print(table)
    timings = ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in result.timings.items())
    console().print(f"time: {timings}", markup=False)
    console().print(
        f"grid: {grid_file}, summary: {summary_file}" + (f", plot: {plot}" if plot else ""),
        markup=False,
    )


# --- schema -------------------------------------------------------------------------------


class SchemaKind(StrEnum):
    scene = "scene"
    robot = "robot"


@app.command()
def schema(
    kind: Annotated[SchemaKind, typer.Argument(help="Which file format.", show_default=False)],
) -> None:
    """Print the JSON Schema of the scene or robot YAML format."""
    model = Scene if kind is SchemaKind.scene else RobotConfig
    typer.echo(json.dumps(model.model_json_schema(), indent=2))


def main() -> None:
    """Console-script entry point."""
    app()
