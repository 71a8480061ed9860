"""The ``hsplan`` command line: one module per command group, all on one typer app."""

from hsplan.cli import (
    bench,
    catalog,
    export,
    plan,
    regions,
    replay,
    roadmap,
    robots,
    schema,
    validate,
)
from hsplan.cli.base import app
from hsplan.cli.main import main

__all__ = [
    "app",
    "bench",
    "catalog",
    "export",
    "main",
    "plan",
    "regions",
    "replay",
    "roadmap",
    "robots",
    "schema",
    "validate",
]
