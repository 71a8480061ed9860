"""``hsplan bench``: run a bench into a folder that survives interruption, then report it."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import ValidationError

from hsplan.bench.runner import run_dask, run_local, tasks
from hsplan.bench.spec import BenchSpec, Entry, load_bench
from hsplan.bench.store import RunStore, upgrade_bench
from hsplan.config.data import find_config, resolve_scene
from hsplan.config.loading import load_scene
from hsplan.errors import ConfigError
from hsplan.planning.registry import planner_class, resolve_params

Executor = Literal["local", "dask"]


@dataclass(frozen=True)
class BenchRun:
    """What a bench did: its folder, every run recorded, and how many ran this time."""

    folder: Path
    spec: BenchSpec
    records: list[dict[str, Any]]
    ran: int
    skipped: int


def spec_from_options(
    source: list[str],
    planners: str | None,
    trials: int | None,
    time: float | None,
    seed: int | None,
    max_samples: int | None = None,
    raw: bool = False,
    simplify_time: float | None = None,
    trajectory: bool = True,
) -> BenchSpec:
    """A bench from the command line: one bench file (options override its fields) or scene
    names with ``--planners`` (each planner an entry labelled by its name). ``raw`` and
    ``trajectory=False`` (``--raw``, ``--no-trajectory``) turn simplification and timing off;
    left at their defaults they keep the file's settings."""
    if len(source) == 1 and not source[0].endswith((".yaml", ".yml")):
        bundled = find_config("benchmarks", source[0])
        if bundled is not None:
            source = [str(bundled[0])]
    files = [s for s in source if s.endswith((".yaml", ".yml")) and _is_bench(s)]
    if files:
        if len(source) > 1:
            raise ConfigError(
                "a bench file comes alone: give either one bench file or scenes with --planners"
            )
        spec = load_bench(files[0])
        if planners is not None:
            spec = spec.model_copy(update={"entries": _entries(planners)})
    else:
        if not source:
            raise ConfigError("give a bench file or at least one scene (hsplan scenes lists them)")
        if planners is None:
            raise ConfigError(
                "--planners is needed with scenes, e.g. --planners harmonious,coupled"
            )
        data: dict[str, Any] = {
            "name": "bench",
            "scenes": list(source),
            "entries": _entries(planners),
            "trials": trials or 10,
            "time": time or 30.0,
            "max_samples": max_samples,
            "seed": seed or 0,
            "raw": raw,
            "trajectory": trajectory,
        }
        if simplify_time is not None:
            data["simplify_time"] = simplify_time
        return _validated(data)
    update: dict[str, Any] = {}
    if trials is not None:
        update["trials"] = trials
    if time is not None:
        update["time"] = time
    if seed is not None:
        update["seed"] = seed
    if max_samples is not None:
        update["max_samples"] = max_samples
    if raw:
        update["raw"] = True
    if simplify_time is not None:
        update["simplify_time"] = simplify_time
    if not trajectory:
        update["trajectory"] = False
    return _validated({**spec.model_dump(), **update})


def _validated(data: dict[str, Any]) -> BenchSpec:
    """The bench the options make; a contradiction between them (``--raw`` with a
    simplification time) is a message, not a traceback."""
    try:
        return BenchSpec.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        message = str(first["msg"]).removeprefix("Value error, ")
        raise ConfigError(
            f"the bench with these options is not valid: {where + ': ' if where else ''}{message}"
        ) from None


def _is_bench(path: str) -> bool:
    """Whether a YAML file is a bench file (it has ``entries``) rather than a scene."""
    from hsplan.config.loading import load_yaml_mapping

    candidate = Path(path)
    return candidate.is_file() and "entries" in load_yaml_mapping(candidate)


def _entries(planners: str) -> list[Entry]:
    """``--planners a,b,c``: one entry per planner, labelled by its name, without overrides
    (a bench file gives entries overrides)."""
    names = [p.strip() for p in planners.split(",") if p.strip()]
    if not names:
        raise ConfigError("--planners: no planner given")
    return [Entry(label=name, planner=name) for name in names]


def check_spec(spec: BenchSpec) -> dict[str, str]:
    """Every scene readable and every entry's planner and overrides valid, before anything
    runs; the scene files by the bench's names."""
    files = {}
    for ref in spec.scenes:
        path = resolve_scene(ref, option="scene")
        load_scene(path)
        files[ref] = str(path.resolve())
    for entry in spec.entries:
        cls = planner_class(entry.planner)
        reason = cls.unavailable()
        if reason is not None:
            raise ConfigError(
                f"entry '{entry.label}': planner '{entry.planner}' is unavailable: {reason}"
            )
        resolve_params(entry.planner, entry.set)
    for ref, postures in spec.postures.items():
        from hsplan.problem import load_problem, with_arm_posture

        problem = load_problem(files[ref], seed=spec.seed)
        for i, arm in enumerate(postures):
            with_arm_posture(problem, arm, field=f"postures.{ref}[{i}]")
    return files


def run_bench(
    spec: BenchSpec,
    folder: Path,
    *,
    resume: bool = False,
    workers: int | None = None,
    executor: Executor = "local",
    scheduler: str | None = None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
) -> BenchRun:
    """Run every (scene, entry, trial) of ``spec`` not yet in ``folder`` and write the
    reports. ``on_start(todo, done_before)`` and ``on_record(record)`` report progress."""
    files = check_spec(spec)
    store = RunStore.open(folder, spec, resume=resume)
    before = store.done()
    todo = tasks(spec, files, before)
    if on_start is not None:
        on_start(len(todo), len(before))

    def finished(record: dict[str, Any]) -> None:
        if record.get("status") == "INTERRUPTED":
            # Cut short by Ctrl-C (which reaches the workers too): not a result; --resume
            # runs it again.
            return
        store.append(record)
        if on_record is not None:
            on_record(record)

    if executor == "dask":
        run_dask(todo, scheduler, finished)
    else:
        run_local(todo, workers or os.cpu_count() or 1, finished)
    records = store.read()
    from hsplan.bench.report import write_reports

    write_reports(store.folder, spec, records)
    return BenchRun(store.folder, spec, records, len(todo), len(before))


def load_folder(folder: Path) -> tuple[BenchSpec, list[dict[str, Any]]]:
    """The bench and runs recorded in a bench folder (for ``hsplan report``)."""
    store = RunStore(folder)
    if not store.folder.is_dir():
        raise ConfigError(f"DIR {folder} is not a folder")
    recorded = store.recorded()
    if recorded is None:
        raise ConfigError(f"DIR {folder} holds no bench.json: not a bench folder of hsplan")
    try:
        spec = BenchSpec.model_validate(upgrade_bench(recorded["bench"]))
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise ConfigError(
            f"{store.bench_path}: the recorded bench is not valid for this hsplan "
            f"(field '{where}': {first['msg']}); it was written by hsplan "
            f"{recorded.get('hsplan', '?')}"
        ) from None
    return spec, store.read()
