"""`hsplan schema`: the JSON Schema of the file formats."""

from __future__ import annotations

import json
from enum import StrEnum
from typing import Annotated

import typer

from hsplan.cli.base import app
from hsplan.config.robot import RobotConfig
from hsplan.config.scene import Scene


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
