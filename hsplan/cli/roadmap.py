"""`hsplan roadmap`: what a roadmap file (``plan --roadmap``) holds and what it is valid for."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from hsplan.cli.base import app
from hsplan.cli.output import console, print_json, user_errors

roadmap_app = typer.Typer(
    help="What a roadmap file of `hsplan plan --roadmap` holds (roadmap info FILE).",
    rich_markup_mode=None,
    no_args_is_help=True,
)
app.add_typer(roadmap_app, name="roadmap")


@roadmap_app.command("info")
def info(
    file: Annotated[Path, typer.Argument(help="A roadmap file (.npz) of plan --roadmap.")],
    scene: Annotated[
        str | None,
        typer.Option(
            "--scene",
            help="Also say what differs between the file's world and robot and this scene's "
            "(name or file): the obstacles added, moved and removed, or why it is refused.",
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Print a roadmap file's counts (vertices, edges checked, confirmed and unchecked), the
    hsplan that wrote it, and its guard: the digests of the robot, the engine parameters,
    the workspace and each obstacle with its bounding box."""
    from hsplan.config.data import resolve_scene
    from hsplan.planning.roadmaps import roadmap_info
    from hsplan.problem import load_problem

    with user_errors():
        problem = load_problem(resolve_scene(scene)) if scene is not None else None
        found = roadmap_info(file, problem)
    if as_json:
        print_json(found)
        return
    _print(found)


def _print(found: dict[str, Any]) -> None:
    out = console()
    lines = [
        f"{found['file']}: {found['bytes'] / 2**20:.1f} MiB, roadmap format "
        f"{found['version']}, written by hsplan {found['hsplan']}",
        f"  {found['vertices']} vertices, {found['edges']} edges: {found['checked']} checked "
        f"free ({found['confirmed']} confirmed at the re-check resolution), "
        f"{found['unchecked']} unchecked",
        f"  joints: {', '.join(found['joint_names'])}",
    ]
    guard = found["guard"]
    lines.append(f"  robot digest   {guard.get('robot')}")
    engine = guard.get("engine_parameters")
    shown = ", ".join(f"{k}={v}" for k, v in engine.items()) if isinstance(engine, dict) else ""
    lines.append(f"  engine digest  {guard.get('engine')}  ({shown})")
    world: dict[str, Any] = guard["world"] if isinstance(guard.get("world"), dict) else {}
    lines.append(f"  workspace      {world.get('workspace')}")
    obstacles: dict[str, Any] = (
        world["obstacles"] if isinstance(world.get("obstacles"), dict) else {}
    )
    lines.append(f"  {len(obstacles)} obstacles:")
    for name, entry in obstacles.items():
        entry = entry if isinstance(entry, dict) else {}
        box = entry.get("box")
        where = (
            " box [" + ", ".join(f"{v:.2f}" for v in box) + "]"
            if isinstance(box, list) and all(isinstance(v, (int, float)) for v in box)
            else ""
        )
        lines.append(f"    {name}  {entry.get('digest')}{where}")
    if "changes" in found:
        changes = found["changes"]
        said = "; ".join(f"{k} {', '.join(v)}" for k, v in changes.items() if v)
        lines.append(f"  against the scene: {said or 'the same world'}")
    if "refused" in found:
        lines.append(f"  against the scene: refused: {found['refused']}")
    for line in lines:
        out.print(line, markup=False, soft_wrap=True)
