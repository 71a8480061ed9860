"""Commands about what hsplan ships and finds: scenes, examples (robots: cli/robots.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hsplan.cli.base import Table, app
from hsplan.cli.output import console, print_json, user_errors
from hsplan.config.catalog import scene_catalog
from hsplan.config.data import copy_examples


@app.command()
def scenes(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List the bundled scenes: `hsplan plan NAME` plans one from any folder."""
    with user_errors():
        rows = scene_catalog()
    if as_json:
        print_json(rows)
        return
    table = Table(title="bundled scenes (use the name in place of a path)")
    for column in ("name", "robot", "description"):
        table.add_column(column)
    for row in rows:
        table.add_row(row["name"], row["robot"], row["description"])
    console().print(table)


@app.command()
def examples(
    directory: Annotated[Path, typer.Argument(metavar="DIR", help="Folder to copy into.")],
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing files.")] = False,
) -> None:
    """Copy the bundled scenes and configs into DIR for editing (DIR/configs is then found
    when hsplan runs in DIR)."""
    with user_errors():
        written = copy_examples(directory, force=force)
    console().print(
        f"wrote {len(written)} files under {directory}/ (scenes/, configs/robots/, "
        f"configs/planners/); run hsplan in {directory} to use its configs"
    )
