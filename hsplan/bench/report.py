"""Reports of a bench folder: the paper's Table I shape per scene (Markdown, CSV, a rich
table), OMPL benchmark logs that ``ompl_benchmark_statistics`` reads, and plots.

Statistics follow the paper: time-outs (runs without a path), the mean and median initial
solution time over the solved runs (with the decoupled planner's base / arm split beside it),
and the mean and median final cost over the solved runs: the cost of the planner's own path
(``raw_cost``), as the paper compares them, with the median cost after simplification beside
it. Runs that crashed or overran count as time-outs and are reported in their own column. A
second table gives what happens after planning, off its clock: the median simplification time
and the median duration of the timed trajectories.
"""

from __future__ import annotations

import csv
import io
import math
import socket
import statistics
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from hsplan._version import __version__
from hsplan.bench.spec import BenchSpec
from hsplan.io import write_atomic

#: Statuses of a finished run, as OMPL's enum in the logs.
#: Every status a bench record can have, in the OMPL log's enumeration order (new ones last, so
#: that the codes of older logs keep their meaning).
STATUSES = (
    "SUCCESS",
    "TIMED_OUT",
    "CRASHED",
    "OVERRAN",
    "INVALID_START",
    "GOAL_UNREACHABLE",
    "INVALID_INPUT",
    "INVALID_PATH",
)


@dataclass(frozen=True)
class Row:
    """One entry on one scene."""

    scene: str
    entry: str
    runs: int
    solved: int
    timeouts: int  #: runs without a path (crashed and overran included)
    failed: int  #: crashed or overran
    initial_mean: float | None
    initial_median: float | None
    base_mean: float | None  #: decoupled: mean first-path time of the base stage(s)
    arm_mean: float | None  #: decoupled: mean first-path time of the tuck and arm stages
    cost_mean: float | None  #: of the planners' own paths (raw_cost), as the paper
    cost_median: float | None
    simplified_mean: float | None  #: of the simplified paths (None: not simplified)
    simplified_median: float | None
    simplify_median: float | None  #: [s] simplification time
    timed: int  #: solved runs with a trajectory
    trajectory_median: float | None  #: [s] trajectory duration


def _mean(values: list[float]) -> float | None:
    return statistics.fmean(values) if values else None


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def solved(record: dict[str, Any]) -> bool:
    return record.get("status") == "SUCCESS"


def rows(spec: BenchSpec, records: list[dict[str, Any]]) -> list[Row]:
    """The table rows, scene by scene in the bench's order, entries in its order."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for record in records:
        by.setdefault((record["scene"], record["entry"]), []).append(record)
    out = []
    for scene in spec.scenes:
        for entry in spec.entries:
            runs = by.get((scene, entry.label), [])
            good = [r for r in runs if solved(r)]
            stages = [r["stages"] for r in good if r.get("stages")]
            base = [_stage_sum(s, ("base",)) for s in stages]
            arm = [_stage_sum(s, ("tuck", "arm")) for s in stages]
            simplified = [r for r in good if r.get("simplified")]
            durations = [
                r["trajectory_duration"] for r in good if r.get("trajectory_duration") is not None
            ]
            out.append(
                Row(
                    scene=scene,
                    entry=entry.label,
                    runs=len(runs),
                    solved=len(good),
                    timeouts=len(runs) - len(good),
                    failed=sum(r.get("status") in ("CRASHED", "OVERRAN") for r in runs),
                    initial_mean=_mean([r["initial_solution_time"] for r in good]),
                    initial_median=_median([r["initial_solution_time"] for r in good]),
                    base_mean=_mean(base) if stages else None,
                    arm_mean=_mean(arm) if stages else None,
                    cost_mean=_mean([r["raw_cost"] for r in good]),
                    cost_median=_median([r["raw_cost"] for r in good]),
                    simplified_mean=_mean([r["final_cost"] for r in simplified]),
                    simplified_median=_median([r["final_cost"] for r in simplified]),
                    simplify_median=_median([r["counters"]["time_simplify"] for r in simplified]),
                    timed=len(durations),
                    trajectory_median=_median(durations),
                )
            )
    return out


def _stage_sum(stages: list[dict[str, Any]], names: tuple[str, ...]) -> float:
    """Time to the first path of the named stages (a stage without one: its whole time)."""
    total = 0.0
    for stage in stages:
        if stage["name"] in names:
            first = stage.get("initial_solution_time")
            total += first if first is not None else stage["time"]
    return total


COLUMNS = (
    "scene",
    "entry",
    "runs",
    "time-outs",
    "crashed/overran",
    "initial mean [s]",
    "initial median [s]",
    "base / arm mean [s]",
    "raw cost mean",
    "raw cost median",
    "simplified cost median",
)
#: The table of what follows planning (simplification and timing, off the planning clock).
AFTER_COLUMNS = (
    "scene",
    "entry",
    "solved",
    "simplification median [s]",
    "timed",
    "trajectory median [s]",
)


def _num(value: float | None, spec: str = ".2f") -> str:
    return "-" if value is None else format(value, spec)


def _best(values: list[float | None]) -> float | None:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return min(finite) if finite else None


def _scenes(table: list[Row]) -> list[list[Row]]:
    """The rows scene by scene."""
    return [[r for r in table if r.scene == s] for s in dict.fromkeys(r.scene for r in table)]


def _marker(group: list[Row], names: tuple[str, ...], mark: str) -> Callable[[Row, str, str], str]:
    """``cell(row, name, text)``: ``text``, marked when the row has the scene's best (lowest)
    value of ``name``."""
    best = {name: _best([getattr(r, name) for r in group]) for name in names}

    def cell(row: Row, name: str, text: str) -> str:
        value = getattr(row, name)
        hit = value is not None and best[name] is not None and value == best[name]
        return f"{mark}{text}{mark}" if hit and mark else text

    return cell


def table_cells(table: list[Row], mark: str = "**") -> list[list[str]]:
    """The rows as text cells; the best (lowest) value of each column per scene marked."""
    cells = []
    for group in _scenes(table):
        names = ("timeouts", "initial_mean", "initial_median", "cost_mean", "cost_median")
        cell = _marker(group, (*names, "simplified_median"), mark)
        for row in group:
            split = (
                f"{_num(row.base_mean)} / {_num(row.arm_mean)}" if row.base_mean is not None else ""
            )
            cells.append(
                [
                    row.scene,
                    row.entry,
                    str(row.runs),
                    cell(row, "timeouts", str(row.timeouts)),
                    str(row.failed),
                    cell(row, "initial_mean", _num(row.initial_mean)),
                    cell(row, "initial_median", _num(row.initial_median)),
                    split,
                    cell(row, "cost_mean", _num(row.cost_mean)),
                    cell(row, "cost_median", _num(row.cost_median)),
                    cell(row, "simplified_median", _num(row.simplified_median)),
                ]
            )
    return cells


def after_cells(table: list[Row], mark: str = "**") -> list[list[str]]:
    """The rows' simplification and timing as text cells (:data:`AFTER_COLUMNS`); the
    shortest trajectory of each scene marked."""
    cells = []
    for group in _scenes(table):
        cell = _marker(group, ("trajectory_median",), mark)
        for row in group:
            cells.append(
                [
                    row.scene,
                    row.entry,
                    str(row.solved),
                    _num(row.simplify_median),
                    str(row.timed),
                    cell(row, "trajectory_median", _num(row.trajectory_median)),
                ]
            )
    return cells


def after_note(spec: BenchSpec) -> str:
    """What the costs and the second table mean for this bench."""
    simplified = (
        "the planners' paths were not simplified (raw)"
        if spec.raw
        else f"simplified cost: after up to {spec.simplify_time:g} s of path simplification"
    )
    paths = "the planners' paths" if spec.raw else "the simplified paths"
    timed = (
        f"trajectories: {paths} timed under the robot's limits"
        if spec.trajectory
        else "paths not timed"
    )
    return f"raw cost: the planner's own path, as in the paper's Table I; {simplified}; {timed}"


def markdown(spec: BenchSpec, table: list[Row]) -> str:
    head = f"# {spec.name}\n\n"
    if spec.description:
        head += f"{spec.description.strip()}\n\n"
    budget = f"{spec.trials} trials of {spec.time:g} s per entry and scene, base seed {spec.seed}"
    lines = [f"{head}{budget}; best of each column per scene in bold.\n"]
    lines.append(f"{after_note(spec)}.\n")
    lines += _markdown_table(COLUMNS, table_cells(table))
    lines.append("\n## Simplification and timing\n")
    lines.append(
        "After planning, off its clock: median simplification time, runs timed, median "
        "trajectory duration (the shortest in bold).\n"
    )
    lines += _markdown_table(AFTER_COLUMNS, after_cells(table))
    return "\n".join(lines) + "\n"


def _markdown_table(columns: tuple[str, ...], cells: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    return lines + ["| " + " | ".join(row) + " |" for row in cells]


def csv_text(table: list[Row]) -> str:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow([f.name for f in Row.__dataclass_fields__.values()])
    for row in table:
        writer.writerow(["" if v is None else v for v in row.__dict__.values()])
    return out.getvalue()


def ompl_log(spec: BenchSpec, scene: str, records: list[dict[str, Any]]) -> str:
    """The runs of one scene as an OMPL benchmark log (``ompl_benchmark_statistics`` input):
    one experiment, one planner configuration per entry, one line per run, and each run's
    cost trace as progress data."""
    runs = [r for r in records if r["scene"] == scene]
    total = sum(float(r.get("wall") or 0.0) for r in runs)
    name = Path(scene).stem if scene.endswith((".yaml", ".yml")) else scene
    lines = [
        f"hsplan version {__version__}",
        "Experiment " + f"{spec.name}-{name}".replace(" ", "_"),
        f"Running on {socket.gethostname() or 'localhost'}",
        f"Starting at {datetime.now(UTC).strftime('%Y-%m-%d %H:%M:%S')}",
        "<<<|",
        f"scene {scene}; bench {spec.name}; trials {spec.trials}",
        "|>>>",
        "<<<|",
        "|>>>",
        f"{spec.seed} is the random seed",
        f"{spec.time:g} seconds per run",
        "0 MB per run",
        f"{spec.trials} runs per planner",
        f"{total:.6f} seconds spent to collect the data",
        "1 enum types",
        "status|" + "|".join(STATUSES),
        f"{len(spec.entries)} planners",
    ]
    properties = (
        ("time", "REAL"),
        ("solved", "BOOLEAN"),
        ("status", "ENUM"),
        ("initial solution time", "REAL"),
        ("best cost", "REAL"),
        ("simplification time", "REAL"),
        ("simplified cost", "REAL"),
        ("trajectory duration", "REAL"),
        ("graph states", "INTEGER"),
        ("valid state checks", "INTEGER"),
        ("seed", "INTEGER"),
    )
    for entry in spec.entries:
        mine = sorted((r for r in runs if r["entry"] == entry.label), key=lambda r: r["trial"])
        lines.append(entry.label)
        settings = [f"planner = {entry.planner}"]
        settings += [f"{key} = {value}" for key, value in sorted(entry.set.items())]
        lines.append(f"{len(settings)} common properties")
        lines += settings
        lines.append(f"{len(properties)} properties for each run")
        lines += [f"{key} {kind}" for key, kind in properties]
        lines.append(f"{len(mine)} runs")
        for r in mine:
            counters = r.get("counters") or {}
            simplified = solved(r) and bool(r.get("simplified"))
            status = r.get("status", "CRASHED")
            values = [
                _log(r.get("wall")),
                "1" if solved(r) else "0",
                str(STATUSES.index(status) if status in STATUSES else STATUSES.index("CRASHED")),
                _log(r.get("initial_solution_time") if solved(r) else None),
                _log(r.get("raw_cost") if solved(r) else None),
                _log(counters.get("time_simplify") if simplified else None),
                _log(r.get("final_cost") if simplified else None),
                _log(r.get("trajectory_duration") if solved(r) else None),
                str(int(counters.get("vertices", 0))),
                str(int(counters.get("state_checks", 0))),
                str(int(r.get("seed", 0))),
            ]
            lines.append("; ".join(values) + "; ")
        lines.append("2 progress properties for each run")
        lines += ["time REAL", "best cost REAL"]
        lines.append(f"{len(mine)} runs")
        for r in mine:
            trace = r.get("cost_trace") or []
            lines.append("".join(f"{p['time']:.6f},{p['cost']:.6f},;" for p in trace))
        lines.append(".")
    return "\n".join(lines) + "\n"


def _log(value: float | None) -> str:
    return "nan" if value is None or not math.isfinite(value) else f"{value:.6f}"


def write_reports(folder: Path, spec: BenchSpec, records: list[dict[str, Any]]) -> list[Path]:
    """Write ``report.md``, ``report.csv``, one OMPL log per scene and the plots into
    ``folder``; return the files written."""
    table = rows(spec, records)
    written = [
        write_atomic(folder / "report.md", markdown(spec, table)),
        write_atomic(folder / "report.csv", csv_text(table)),
    ]
    for scene in spec.scenes:
        stem = Path(scene).stem if scene.endswith((".yaml", ".yml")) else scene
        written.append(write_atomic(folder / f"{stem}.log", ompl_log(spec, scene, records)))
    from hsplan.bench.plots import write_plots

    written += write_plots(folder, spec, records)
    return written
