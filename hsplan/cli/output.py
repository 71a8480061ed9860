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

from hsplan.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NO_PATH, EXIT_OK, HsplanError

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "EXIT_NO_PATH", "EXIT_OK"]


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


def _printable(text: str) -> str:
    """``text`` with what a terminal cannot show (lone surrogates, control characters other
    than newline and tab) escaped, so that printing a message never fails."""
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return "".join(c if c.isprintable() or c in "\n\t" else repr(c)[1:-1] for c in text)


def report_error(error: HsplanError) -> None:
    """One paragraph on stderr naming the file, field and valid choices."""
    error_console().print(f"error: {_printable(str(error))}", markup=False)


@contextmanager
def interruptible(what: str) -> Iterator[None]:
    """Ctrl-C and SIGTERM end the command with a message and exit code 130 (no traceback).

    SIGTERM is made to act like Ctrl-C (KeyboardInterrupt) inside the block, so that planners
    stop the same way and files being written are removed, never left half-written.
    """
    from hsplan.interrupt import raise_if_interrupted, recorded_interrupts, sigterm_interrupts

    try:
        with recorded_interrupts(), sigterm_interrupts():
            yield
            raise_if_interrupted()  # one whose KeyboardInterrupt CPython dropped
    except (KeyboardInterrupt, Exception) as error:
        if not _caused_by_interrupt(error):
            raise
        error_console().print(f"interrupted: {what}", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED) from None


def _caused_by_interrupt(error: BaseException) -> bool:
    """Whether ``error`` is, or was raised because of, a KeyboardInterrupt: a compiled kernel
    interrupted by Ctrl-C surfaces as a ``SystemError`` caused by it."""
    seen: set[int] = set()
    current: BaseException | None = error
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False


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


#: Seconds between two refreshes of the live planning line.
LIVE_PERIOD = 0.1


@contextmanager
def live_planning(
    title: str, time_budget: float | None, max_samples: int | None, *, enabled: bool
) -> Iterator[Callable[[Any], None] | None]:
    """An observer of :class:`hsplan.planning.Progress` drawing one live line on stderr
    (elapsed against the budget, samples, vertices, goals, best cost, solutions), refreshed
    every 0.1 s; None (no display) unless ``enabled`` and stderr is a terminal."""
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from time import perf_counter

    from rich.progress import BarColumn, Progress, TextColumn

    with Progress(
        TextColumn(title),
        BarColumn(bar_width=12),
        TextColumn("{task.fields[line]}"),
        console=error_console(),
        transient=True,
        auto_refresh=False,
    ) as bar:
        total = time_budget if time_budget is not None else float(max_samples or 1)
        task = bar.add_task(title, total=total, line="starting")
        last = [0.0]

        def observe(progress: Any) -> None:
            now = perf_counter()
            if now - last[0] < LIVE_PERIOD:
                return
            last[0] = now
            budget = f"{progress.elapsed:.1f}/{time_budget:g} s " if time_budget else ""
            best = f"{progress.best_cost:.3f}" if progress.best_cost is not None else "-"
            line = (
                f"{budget}{progress.samples:,} samples {progress.vertices:,} vertices "
                f"{progress.goals} goals best cost {best} ({progress.solutions} solutions)"
            )
            done = progress.elapsed if time_budget is not None else progress.samples
            bar.update(task, completed=min(done, total), line=line)
            bar.refresh()

        yield observe


@contextmanager
def bench_progress(
    labels: list[str],
) -> Iterator[tuple[Callable[[int, int], None], Callable[[dict[str, Any]], None]]]:
    """``(start(todo, done_before), finished(record))`` for a bench: a rich bar on a
    terminal (done/total, elapsed, ETA, solved per entry), a plain line per run otherwise."""
    solved = dict.fromkeys(labels, 0)
    ran = dict.fromkeys(labels, 0)

    def counts() -> str:
        return ", ".join(f"{k} {solved[k]}/{ran[k]}" for k in labels)

    if not sys.stderr.isatty():
        out = error_console()
        state = {"done": 0, "total": 0}

        def start(todo: int, before: int) -> None:
            state["total"] = todo
            out.print(f"bench: {todo} runs to do, {before} already done", markup=False)

        def finished(record: dict[str, Any]) -> None:
            state["done"] += 1
            label = record["entry"]
            ran[label] = ran.get(label, 0) + 1
            solved[label] = solved.get(label, 0) + (record.get("status") == "SUCCESS")
            out.print(
                f"[{state['done']}/{state['total']}] {record['scene']} / {label} / trial "
                f"{record['trial']}: {record.get('status')}",
                markup=False,
            )

        yield start, finished
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(
        TextColumn("bench"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[line]}"),
        console=error_console(),
    ) as bar:
        task = bar.add_task("bench", total=None, line="")

        def start(todo: int, before: int) -> None:
            bar.update(task, total=todo, completed=0, line=f"({before} done before)")

        def finished(record: dict[str, Any]) -> None:
            label = record["entry"]
            ran[label] = ran.get(label, 0) + 1
            solved[label] = solved.get(label, 0) + (record.get("status") == "SUCCESS")
            bar.update(task, advance=1, line=f"solved: {counts()}")

        yield start, finished
