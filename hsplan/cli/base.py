"""The typer application every command module registers on, and what they share."""

from __future__ import annotations

import warnings
from typing import Annotated, Any, TextIO

import typer
from rich.table import Table as RichTable
from rich.text import Text

from hsplan._version import __version__

EXAMPLES = """\b
Examples:
  hsplan plan p6_narrow_passage --first --plot p6.png
  hsplan plan my_scene.yaml --planner coupled --time 20 --seed 3
  hsplan examples my-scenes
"""


class Table(RichTable):
    """A rich table whose cells are literal text (scene data may contain brackets)."""

    def add_row(self, *cells: Any, **kwargs: Any) -> None:
        super().add_row(*(Text(c) if isinstance(c, str) else c for c in cells), **kwargs)


app = typer.Typer(
    name="hsplan",
    help="Harmonious sampling for mobile manipulation planning (Kang, Kim and Yoon, IROS 2019).",
    epilog=EXAMPLES,
    no_args_is_help=True,
    add_completion=True,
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
    warnings.showwarning = _show_warning


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Warnings (a damaged cache being rebuilt) as one line on stderr, without source lines."""
    from hsplan.cli.output import error_console

    error_console().print(f"warning: {message}", markup=False)
