"""`hsplan schema`: the JSON Schema of the file formats."""

from __future__ import annotations

import json
from enum import StrEnum
from typing import Annotated, Any

import typer

from hsplan.cli.base import app


class SchemaKind(StrEnum):
    scene = "scene"
    robot = "robot"
    result = "result"
    bench = "bench"


def schema_of(kind: SchemaKind) -> dict[str, Any]:
    """The JSON Schema of a file format: the YAML inputs as validated, the result as written."""
    if kind is SchemaKind.scene:
        from hsplan.config.scene import Scene

        return Scene.model_json_schema()
    if kind is SchemaKind.robot:
        from hsplan.config.robot import RobotConfig

        return RobotConfig.model_json_schema()
    if kind is SchemaKind.bench:
        from hsplan.bench.spec import BenchSpec

        return BenchSpec.model_json_schema()
    from hsplan.planning.result import PlanResult

    return PlanResult.model_json_schema(mode="serialization")


@app.command()
def schema(
    kind: Annotated[SchemaKind, typer.Argument(help="Which file format.", show_default=False)],
) -> None:
    """Print the JSON Schema of a scene, robot or bench YAML file, or of a result JSON file
    (what `hsplan plan` writes)."""
    typer.echo(json.dumps(schema_of(kind), indent=2))
