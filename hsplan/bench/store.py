"""A bench's folder: ``bench.json`` (the bench and the hsplan version) and ``runs.jsonl`` (one
JSON line per finished run, appended, flushed and fsynced at once).

A bench that is interrupted in any way (Ctrl-C, kill -9, a crashed worker, a reboot) loses at
most the runs in flight: every finished run is on disk as a whole line. A torn last line (the
process killed during a write) is ignored on reading, and that run is run again on resume.

The format grows by new keys only, and what older hsplan versions wrote is read as what they
did (:func:`upgrade_bench`, :func:`upgrade_record`): benches recorded before paths were
simplified and timed (no ``raw`` key in ``bench.json``, no ``raw_cost`` in a run) read as
``raw: true, trajectory: false``, their runs' ``final_cost`` as the planner's own cost.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from hsplan._version import __version__
from hsplan.bench.spec import DEFAULT_SIMPLIFY_TIME, BenchSpec, RunKey
from hsplan.errors import ConfigError
from hsplan.io import write_atomic

BENCH_FILE = "bench.json"
RUNS_FILE = "runs.jsonl"


#: What a bench recorded before paths were simplified and timed did, for each key it lacks
#: (its simplification time: the default, which ``raw`` requires).
_BENCH_BEFORE_SIMPLIFICATION = {
    "raw": True,
    "simplify_time": DEFAULT_SIMPLIFY_TIME,
    "trajectory": False,
}


def key_of(record: dict[str, Any]) -> RunKey:
    return RunKey(str(record["scene"]), str(record["entry"]), int(record["trial"]))


def upgrade_bench(bench: dict[str, Any]) -> dict[str, Any]:
    """A recorded bench (``bench.json``'s ``bench``) in the current format: one recorded
    before simplification existed (without ``raw``) says that it neither simplified nor
    timed its paths."""
    if "raw" in bench:
        return bench
    return {**_BENCH_BEFORE_SIMPLIFICATION, **bench}


def upgrade_record(record: dict[str, Any]) -> dict[str, Any]:
    """A run's record in the current format: one written before simplification existed
    (without ``raw_cost``) had its ``final_cost`` from the planner, unsimplified and untimed."""
    if "raw_cost" in record:
        return record
    return {
        **record,
        "raw_cost": record.get("final_cost"),
        "simplified": False,
        "trajectory_duration": None,
    }


class RunStore:
    """The runs of one bench folder."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.runs_path = self.folder / RUNS_FILE
        self.bench_path = self.folder / BENCH_FILE

    @classmethod
    def open(cls, folder: Path, spec: BenchSpec, *, resume: bool) -> RunStore:
        """The store of ``folder`` for ``spec``: a new one (the folder must hold no bench) or,
        with ``resume``, the existing one, which must hold the same bench."""
        store = cls(folder)
        if store.folder.exists() and not store.folder.is_dir():
            raise ConfigError(f"--out {store.folder} is not a folder")
        recorded = store.recorded()
        if recorded is None:
            if store.runs_path.exists():
                raise ConfigError(
                    f"--out {store.folder} holds {RUNS_FILE} but no {BENCH_FILE}: not a bench "
                    "folder of hsplan; choose another folder"
                )
            write_atomic(
                store.bench_path,
                json.dumps(
                    {"hsplan": __version__, "bench": spec.model_dump(mode="json")}, indent=2
                ),
                create_parent=True,
            )
            return store
        if not resume:
            raise ConfigError(
                f"--out {store.folder} already holds a bench ('{recorded.get('bench', {}).get('name')}'); "
                "pass --resume to finish it, or choose another folder"
            )
        wanted = spec.model_dump(mode="json")
        had = upgrade_bench(recorded["bench"])
        if had != wanted:
            differ = sorted(k for k in {*had, *wanted} if had.get(k) != wanted.get(k))
            raise ConfigError(
                f"--resume: {store.bench_path} records a different bench than the one given "
                f"(it differs in {', '.join(differ)}); resume it with the same bench, or "
                "choose another folder"
            )
        return store

    def recorded(self) -> dict[str, Any] | None:
        """The folder's ``bench.json``, None if there is none."""
        if not self.bench_path.exists():
            return None
        try:
            data = json.loads(self.bench_path.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(
                f"{self.bench_path} cannot be read as a bench record: {exc}"
            ) from None
        if not isinstance(data, dict) or not isinstance(data.get("bench"), dict):
            raise ConfigError(f"{self.bench_path} is not a bench record of hsplan")
        return data

    def read(self) -> list[dict[str, Any]]:
        """Every whole run recorded, in order; a torn or unreadable line is skipped."""
        if not self.runs_path.exists():
            return []
        records = []
        with self.runs_path.open("rb") as handle:
            for line in handle:
                if not line.endswith(b"\n"):
                    break  # a torn last line: the run is done again
                try:
                    record = json.loads(line)
                    key_of(record)
                except (ValueError, KeyError, TypeError):
                    continue
                records.append(upgrade_record(record))
        return records

    def done(self) -> set[RunKey]:
        return {key_of(r) for r in self.read()}

    def append(self, record: dict[str, Any]) -> None:
        """Add one finished run as one whole line, on disk before this returns."""
        self.folder.mkdir(parents=True, exist_ok=True)
        line = (json.dumps(record, separators=(",", ":")) + "\n").encode()
        self._heal()
        fd = os.open(self.runs_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)

    def _heal(self) -> None:
        """Cut a torn last line (a killed writer) so that the next line starts whole."""
        if not self.runs_path.exists():
            return
        with self.runs_path.open("rb+") as handle:
            handle.seek(0, os.SEEK_END)
            size = handle.tell()
            if size == 0:
                return
            handle.seek(size - 1)
            if handle.read(1) == b"\n":
                return
            handle.seek(0)
            whole = handle.read().rfind(b"\n") + 1
            handle.truncate(whole)
