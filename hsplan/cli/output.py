"""Console output: rich on a terminal, plain text (no colour, no spinners) otherwise."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import typer
from rich.console import Console

from hsplan.errors import HsplanError

#: Exit codes of every command.
EXIT_OK = 0
EXIT_NO_PATH = 1
EXIT_BAD_INPUT = 2


def _console(stderr: bool) -> Console:
    stream = sys.stderr if stderr else sys.stdout
    tty = stream.isatty()
    plain = not tty or "NO_COLOR" in os.environ
    return Console(
        file=stream,
        color_system=None if plain else "auto",
        highlight=False,
        soft_wrap=not tty,
        width=None if tty else 200,
    )


def console() -> Console:
    """Console on stdout."""
    return _console(stderr=False)


def error_console() -> Console:
    """Console on stderr."""
    return _console(stderr=True)


def print_json(data: Any) -> None:
    """Machine-readable output on stdout: one JSON document."""
    sys.stdout.write(json.dumps(data, indent=2, sort_keys=False) + "\n")


def report_error(error: HsplanError) -> None:
    """One paragraph on stderr naming the file, field and valid choices."""
    error_console().print(f"error: {error}", markup=False)


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn hsplan's errors into a message and exit code 2 (never a traceback)."""
    try:
        yield
    except HsplanError as error:
        report_error(error)
        raise typer.Exit(EXIT_BAD_INPUT) from None


@contextmanager
def build_progress(description: str) -> Iterator[Callable[[int, int], None]]:
    """A progress callback ``(done, total)``: a rich bar on a terminal (stderr), silent otherwise."""
    if not sys.stderr.isatty():
        yield lambda done, total: None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn(description),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeRemainingColumn(),
        console=error_console(),
        transient=True,
    ) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update
