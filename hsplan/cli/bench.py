"""`hsplan bench` and `hsplan report`: batch comparisons and their tables, plots and logs."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import typer
from rich.text import Text

from hsplan.bench.spec import DEFAULT_SIMPLIFY_TIME, BenchSpec
from hsplan.cli.base import Table, app
from hsplan.cli.output import bench_progress, console, interruptible, user_errors
from hsplan.limits import MAX_SAMPLES, MAX_SEED, MAX_TIME, MAX_TRIALS, MAX_WORKERS


@app.command()
def bench(
    source: Annotated[
        list[str],
        typer.Argument(
            help="A bench file (configs/benchmarks/table1.yaml), or scenes with --planners.",
            show_default=False,
        ),
    ],
    planners: Annotated[
        str | None,
        typer.Option(help="Comma-separated planners, one entry each (with scenes)."),
    ] = None,
    trials: Annotated[
        int | None, typer.Option(min=1, max=MAX_TRIALS, help="Runs per entry and scene.")
    ] = None,
    time: Annotated[
        float | None, typer.Option(min=0.001, max=MAX_TIME, help="Budget of each run [s].")
    ] = None,
    max_samples: Annotated[
        int | None,
        typer.Option(min=1, max=MAX_SAMPLES, help="Sample cap of each run (with the time)."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(min=0, max=MAX_SEED, help="Base seed of the runs.")
    ] = None,
    raw: Annotated[
        bool, typer.Option("--raw", help="Keep the planners' paths unsimplified (as plan --raw).")
    ] = False,
    simplify_time: Annotated[
        float | None,
        typer.Option(
            min=0.001,
            max=MAX_TIME,
            help="Simplification time of each path [s] (default: the bench file's, else "
            f"{DEFAULT_SIMPLIFY_TIME:g}).",
            show_default=False,
        ),
    ] = None,
    no_trajectory: Annotated[
        bool, typer.Option("--no-trajectory", help="Do not time the paths (no durations).")
    ] = False,
    workers: Annotated[
        int | None,
        typer.Option(
            min=1, max=MAX_WORKERS, help="Local worker processes (default: one per core)."
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Bench folder (default results/bench-NAME).")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Finish the bench in --out, skipping done runs.")
    ] = False,
    executor: Annotated[
        Literal["local", "dask"], typer.Option(help="Where runs execute.")
    ] = "local",
    scheduler: Annotated[
        str | None, typer.Option(help="Dask scheduler address (default: a LocalCluster).")
    ] = None,
    claims: Annotated[
        bool, typer.Option("--claims", help="Check the paper's claims on the runs.")
    ] = False,
) -> None:
    """Run every entry on every scene, trials times, into a folder that survives crashes;
    each path is simplified and timed after planning, off its clock. Then write the Table I
    report (the planners' own costs, the simplified ones beside), plots and OMPL logs."""
    from hsplan.bench.bench import run_bench, spec_from_options

    with user_errors():
        spec = spec_from_options(
            source,
            planners,
            trials,
            time,
            seed,
            max_samples,
            raw=raw,
            simplify_time=simplify_time,
            trajectory=not no_trajectory,
        )
        folder = out if out is not None else Path("results") / f"bench-{spec.name}"
        labels = [e.label for e in spec.entries]
        resume_hint = (
            f"the finished runs are in {folder / 'runs.jsonl'}; finish the bench with the same "
            "command and --resume"
        )
        with interruptible(resume_hint), bench_progress(labels) as (start, finished):
            done = run_bench(
                spec,
                folder,
                resume=resume,
                workers=workers,
                executor=executor,
                scheduler=scheduler,
                on_start=start,
                on_record=finished,
            )
    _show(done.folder, done.spec, done.records, claims)


@app.command()
def report(
    folder: Annotated[Path, typer.Argument(help="A bench folder.", show_default=False)],
    claims: Annotated[
        bool, typer.Option("--claims", help="Check the paper's claims on the runs.")
    ] = False,
) -> None:
    """Write and print the report of a bench folder (tables, plots, OMPL logs)."""
    from hsplan.bench.bench import load_folder
    from hsplan.bench.report import write_reports

    with user_errors():
        spec, records = load_folder(folder)
        write_reports(folder, spec, records)
    _show(folder, spec, records, claims)


def _show(folder: Path, spec: BenchSpec, records: list[dict[str, Any]], claims: bool) -> None:
    from hsplan.bench.claims import check_claims
    from hsplan.bench.report import (
        AFTER_COLUMNS,
        COLUMNS,
        after_cells,
        after_note,
        rows,
        table_cells,
    )

    found = rows(spec, records)
    table = Table(title=f"{spec.name}: {len(records)} runs (best of each column per scene: *)")
    for column in COLUMNS:
        table.add_column(Text(column))  # literal: "[s]" is not rich markup
    for cells in table_cells(found, mark="*"):
        table.add_row(*cells)
    after = Table(title="after planning, off its clock (shortest trajectory per scene: *)")
    for column in AFTER_COLUMNS:
        after.add_column(Text(column))
    for cells in after_cells(found, mark="*"):
        after.add_row(*cells)
    out = console()
    out.print(table)
    out.print(f"{after_note(spec)}.", markup=False)
    out.print(after)
    if claims:
        for claim in check_claims(spec, records):
            verdict = {True: "held", False: "NOT held", None: "not tested"}[claim.held]
            out.print(f"{verdict}: {claim.text}: {claim.numbers}", markup=False)
    out.print(
        f"report: {folder / 'report.md'}, {folder / 'report.csv'}, logs and plots in {folder}",
        markup=False,
    )
