"""`hsplan regions`: the reachability map and a scene's manipulation regions."""

from __future__ import annotations

import json
from pathlib import Path
from time import perf_counter
from typing import Annotated

import typer

from hsplan.cli.base import Table, app
from hsplan.cli.output import (
    build_progress,
    console,
    interruptible,
    print_json,
    user_errors,
)
from hsplan.config.data import resolve_scene
from hsplan.config.loading import (
    load_robot_config,
    load_scene,
    robot_names,
)
from hsplan.errors import (
    ConfigError,
)
from hsplan.io import check_distinct, check_output, write_atomic
from hsplan.limits import MAX_REACH_SAMPLES, MAX_SEED


@app.command()
def regions(
    target: Annotated[
        str,
        typer.Argument(
            help="A scene YAML file or bundled scene name, or 'precompute' (with --robot).",
            show_default=False,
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
        int | None,
        typer.Option(
            min=1, max=MAX_REACH_SAMPLES, help="'precompute': arm samples (default 400000)."
        ),
    ] = None,
    rebuild: Annotated[bool, typer.Option(help="'precompute': rebuild even if cached.")] = False,
    out: Annotated[
        Path | None, typer.Option(help="Regions grid file (default results/<scene>-regions.npz).")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Also write a top-down PNG (the paper's Fig. 2).")
    ] = None,
    html: Annotated[
        Path | None,
        typer.Option(
            "--html", help="Also write a 3D page: R_m cells as translucent boxes, the GVG."
        ),
    ] = None,
    seed: Annotated[
        int,
        typer.Option(min=0, max=MAX_SEED, help="Seed of goal resolution and region probes."),
    ] = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the JSON summary instead of a table.")
    ] = False,
) -> None:
    """Manipulation regions R_m: `hsplan regions precompute --robot NAME` builds and caches the
    arm's reachability map; `hsplan regions SCENE` computes R_m for a scene and writes the grid
    (.npz), a JSON summary beside it and, with --plot, a PNG."""
    from hsplan.problem import load_problem
    from hsplan.regions.reachability import ReachabilityParams, load_or_build
    from hsplan.robot.model import RobotModel

    with (
        interruptible("nothing written (a reachability map being built is not kept)"),
        user_errors(),
    ):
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

        scene_path = resolve_scene(target)
        default_out = out is None
        if out is not None:
            if out.suffix == ".json":
                raise ConfigError(
                    f"option '--out': {out} is the regions grid (.npz); its JSON summary is "
                    "written beside it with the suffix .json, so give the grid another suffix"
                )
            check_output(out, "--out")
            check_output(out.with_suffix(".json"), "--out")
        if plot is not None:
            check_output(plot, "--plot")
        if html is not None:
            from hsplan.viewer.three import require_viewer

            check_output(html, "--html")
            require_viewer()
        name = load_scene(scene_path).name
        grid_file = out if out is not None else Path("results") / f"{name}-regions.npz"
        check_distinct(
            {
                "--out": grid_file,
                "--out (its .json summary)": grid_file.with_suffix(".json"),
                "--plot": plot,
                "--html": html,
            },
            {"the scene file": scene_path},
        )
        with build_progress("reachability map") as progress:
            problem = load_problem(scene_path, seed=seed, cache_dir=cache, progress=progress)
        reach, _, _ = load_or_build(problem.robot, cache_dir=cache)
        result = compute_regions(problem.region_inputs(), reach)
        save_regions(result, grid_file, create_parent=default_out)
        summary = {**result.summary(), "file": str(grid_file)}
        summary_file = grid_file.with_suffix(".json")
        write_atomic(summary_file, json.dumps(summary, indent=2) + "\n")
        if plot is not None:
            from hsplan.figures import plot_regions

            plot_regions(problem, result, plot)
        if html is not None:
            from hsplan.viewer.replay import write_regions

            write_regions(problem, result, html)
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
        f"grid: {grid_file}, summary: {summary_file}"
        + (f", plot: {plot}" if plot else "")
        + (f", page: {html}" if html else ""),
        markup=False,
    )
