"""`hsplan bench` and `hsplan report`: seeds, the runs file, resume, executors, reports."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.bench.bench import load_folder, run_bench
from hsplan.bench.report import COLUMNS, after_cells, ompl_log, rows, table_cells
from hsplan.bench.runner import RunTask, run_one
from hsplan.bench.spec import DEFAULT_SIMPLIFY_TIME, BenchSpec, Entry, RunKey, run_seed
from hsplan.bench.store import RunStore
from hsplan.cli import app

from .conftest import ROOT

runner = CliRunner()


def _spec(**changes: Any) -> BenchSpec:
    data: dict[str, Any] = {
        "name": "small",
        "scenes": ["p1_table"],
        "entries": [
            {"label": "coupled", "planner": "coupled"},
            {"label": "decoupled", "planner": "decoupled"},
        ],
        "trials": 2,
        "time": 5.0,
        "max_samples": 400,
        "seed": 3,
    }
    data.update(changes)
    return BenchSpec.model_validate(data)


def test_run_seeds_are_deterministic_and_distinct() -> None:
    keys = [RunKey(f"s{s}", f"e{e}", t) for s in range(5) for e in range(8) for t in range(50)]
    seeds = [run_seed(7, k) for k in keys]
    assert len(set(seeds)) == len(keys)
    assert seeds == [run_seed(7, k) for k in keys]
    assert run_seed(8, keys[0]) != seeds[0]
    assert all(0 <= s < 2**63 for s in seeds)


def _record(scene: str, entry: str, trial: int, **extra: Any) -> dict[str, Any]:
    return {"scene": scene, "entry": entry, "trial": trial, "status": "SUCCESS", **extra}


def test_a_torn_last_line_is_ignored_and_healed(tmp_path: Path) -> None:
    spec = _spec()
    store = RunStore.open(tmp_path / "b", spec, resume=False)
    store.append(_record("p1_table", "coupled", 0))
    store.append(_record("p1_table", "coupled", 1))
    with store.runs_path.open("ab") as handle:  # killed in the middle of a write
        handle.write(b'{"scene": "p1_table", "entry": "decou')
    assert store.done() == {RunKey("p1_table", "coupled", 0), RunKey("p1_table", "coupled", 1)}
    store.append(_record("p1_table", "decoupled", 0))
    lines = store.runs_path.read_bytes().splitlines()
    assert len(lines) == 3 and all(json.loads(line) for line in lines)
    assert RunKey("p1_table", "decoupled", 0) in store.done()


def test_a_bench_folder_refuses_another_bench(tmp_path: Path) -> None:
    folder = tmp_path / "b"
    RunStore.open(folder, _spec(), resume=False)
    with pytest.raises(Exception, match="already holds a bench"):
        RunStore.open(folder, _spec(), resume=False)
    with pytest.raises(Exception, match="different bench"):
        RunStore.open(folder, _spec(trials=3), resume=True)
    RunStore.open(folder, _spec(), resume=True)


def test_bench_runs_resumes_and_reports(tmp_path: Path) -> None:
    """A bench, then a simulated kill (the last runs lost, a torn line), then --resume: every
    run exactly once; a worker that raises is recorded and the bench goes on."""
    spec = _spec(
        entries=[
            {"label": "coupled", "planner": "coupled"},
            {"label": "decoupled", "planner": "decoupled"},
            {"label": "broken", "planner": "harmonious", "set": {"regions": "/nonexistent.npz"}},
        ]
    )
    folder = tmp_path / "bench"
    first = run_bench(spec, folder, workers=2)
    assert first.ran == 6 and first.skipped == 0
    records = first.records
    assert sorted(tuple(r[k] for k in ("scene", "entry", "trial")) for r in records) == sorted(
        spec.runs()
    )
    broken = [r for r in records if r["entry"] == "broken"]
    assert all(r["status"] == "CRASHED" and "nonexistent" in r["message"] for r in broken)
    others = [(r["entry"], r["status"], r["message"]) for r in records if r["entry"] != "broken"]
    assert all(status == "SUCCESS" for _, status, _ in others), others
    for r in records:
        if r["status"] != "SUCCESS":
            continue
        name = f"{r['entry']} trial {r['trial']}"
        assert r["simplified"] and r["final_cost"] <= r["raw_cost"] + 1e-9, name
        assert r["trajectory_duration"] > 0, name
        assert r["counters"]["time_simplify"] > 0 and r["counters"]["time_trajectory"] > 0, name
        assert r["counters"]["time_simplify"] <= spec.simplify_time + 0.5, name
    assert {r["seed"] for r in records} == {run_seed(3, key) for key in spec.runs()}
    for name in ("report.md", "report.csv", "p1_table.log", "p1_table.png", "bench.json"):
        assert (folder / name).stat().st_size > 0, name

    runs_file = folder / "runs.jsonl"
    lines = runs_file.read_bytes().splitlines(keepends=True)
    runs_file.write_bytes(b"".join(lines[:-2]) + lines[-2][:20])
    again = run_bench(spec, folder, workers=1, resume=True)
    assert again.ran == 2 and again.skipped == 4
    keys = [(r["scene"], r["entry"], r["trial"]) for r in again.records]
    assert sorted(keys) == sorted(spec.runs()) and len(keys) == len(set(keys))

    loaded_spec, loaded = load_folder(folder)
    assert loaded_spec == spec and len(loaded) == 6
    report = runner.invoke(app, ["report", str(folder)])
    assert report.exit_code == 0, report.stderr
    assert "coupled" in report.stdout and "decoupled" in report.stdout
    for column in ("raw cost median", "simplified cost median", "trajectory median [s]"):
        assert column in report.stdout, column
    text = (folder / "report.md").read_text()
    assert "simplified cost median" in text and "## Simplification and timing" in text


def _task(**changes: Any) -> RunTask:
    data: dict[str, Any] = {
        "scene": "p1_table",
        "scene_file": str(ROOT / "scenes" / "p1_table.yaml"),
        "label": "coupled",
        "planner": "coupled",
        "overrides": {},
        "trial": 0,
        "seed": 11,
        "goal_seed": 3,
        "time": 30.0,
        "max_samples": 400,
    }
    data.update(changes)
    return RunTask(**data)


def test_simplification_and_timing_leave_the_planners_record_alone() -> None:
    """The same run raw and untimed, then simplified and timed: the planner's own cost is the
    same (simplification is after planning), the simplified one no higher."""
    raw = run_one(_task(raw=True, trajectory=False))
    done = run_one(_task())
    assert raw["status"] == done["status"] == "SUCCESS", (raw["message"], done["message"])
    assert raw["raw_cost"] == done["raw_cost"] == raw["final_cost"]
    assert raw["raw_path_states"] == done["raw_path_states"] == raw["path_states"]
    assert not raw["simplified"] and raw["trajectory_duration"] is None
    assert raw["counters"]["time_simplify"] == raw["counters"]["time_trajectory"] == 0.0
    assert done["simplified"] and done["final_cost"] <= done["raw_cost"]
    assert done["trajectory_duration"] > 0

    def planned(record: dict[str, Any]) -> Any:
        trace = [(p["cost"], p["samples"]) for p in record["cost_trace"]]
        return trace, record["counters"]["samples"], record["counters"]["vertices"]

    assert planned(raw) == planned(done)


def test_report_numbers_match_a_hand_made_runs_file() -> None:
    spec = BenchSpec(
        name="hand",
        scenes=["p6_narrow_passage"],
        entries=[Entry(label="A", planner="coupled"), Entry(label="B", planner="decoupled")],
        trials=3,
        time=10,
    )
    stages = [
        {"name": "base", "time": 1.5, "initial_solution_time": 0.5},
        {"name": "arm", "time": 8.5, "initial_solution_time": 2.0},
    ]
    records = [
        _solved("p6_narrow_passage", "A", 0, 1.0, raw=10.0, final=6.0, simplify=0.5, length=4.0),
        _solved("p6_narrow_passage", "A", 1, 3.0, raw=8.0, final=7.0, simplify=0.3, length=6.0),
        _record("p6_narrow_passage", "A", 2, status="TIMED_OUT"),
        _solved("p6_narrow_passage", "B", 0, 2.5, raw=7.0, final=5.0, simplify=0.2, length=None),
        _record("p6_narrow_passage", "B", 1, status="CRASHED"),
        _record("p6_narrow_passage", "B", 2, status="OVERRAN"),
    ]
    records[3]["stages"] = stages
    a, b = rows(spec, records)
    assert (a.runs, a.solved, a.timeouts, a.failed) == (3, 2, 1, 0)
    assert a.initial_mean == pytest.approx(2.0) and a.initial_median == pytest.approx(2.0)
    assert a.cost_mean == pytest.approx(9.0) and a.cost_median == pytest.approx(9.0)
    assert a.simplified_mean == pytest.approx(6.5) and a.simplified_median == pytest.approx(6.5)
    assert a.simplify_median == pytest.approx(0.4)
    assert a.timed == 2 and a.trajectory_median == pytest.approx(5.0)
    assert (b.solved, b.timeouts, b.failed) == (1, 2, 2)
    assert (b.base_mean, b.arm_mean) == (pytest.approx(0.5), pytest.approx(2.0))
    assert b.cost_mean == pytest.approx(7.0) and a.base_mean is None
    assert b.simplified_median == pytest.approx(5.0) and b.timed == 0
    assert b.trajectory_median is None

    # Table I's cost columns are the planners' own costs (the paper's), the simplified beside.
    cells = {(c[0], c[1]): dict(zip(COLUMNS, c, strict=True)) for c in table_cells([a, b], "")}
    assert cells["p6_narrow_passage", "A"]["raw cost mean"] == "9.00"
    assert cells["p6_narrow_passage", "A"]["raw cost median"] == "9.00"
    assert cells["p6_narrow_passage", "A"]["simplified cost median"] == "6.50"
    assert cells["p6_narrow_passage", "B"]["raw cost median"] == "7.00"
    assert after_cells([a, b], "") == [
        ["p6_narrow_passage", "A", "2", "0.40", "2", "5.00"],
        ["p6_narrow_passage", "B", "1", "0.20", "0", "-"],
    ]


def _solved(
    scene: str,
    entry: str,
    trial: int,
    initial: float,
    *,
    raw: float,
    final: float,
    simplify: float,
    length: float | None,
) -> dict[str, Any]:
    """A solved run's record as the runner writes it: simplified, timed unless ``length``
    is None."""
    return _record(
        scene,
        entry,
        trial,
        initial_solution_time=initial,
        raw_cost=raw,
        final_cost=final,
        simplified=True,
        trajectory_duration=length,
        counters={"time_simplify": simplify, "time_trajectory": 0.1 if length else 0.0},
    )


def test_a_bench_recorded_before_simplification_still_reads(tmp_path: Path) -> None:
    """bench.json without the simplification keys and runs with only final_cost (what
    benches wrote before paths were simplified): read as raw, untimed runs of the planners'
    own costs; resuming them with today's defaults names the settings that differ."""
    folder = tmp_path / "old"
    folder.mkdir()
    bench = _spec(trials=2).model_dump(mode="json")
    for key in ("raw", "simplify_time", "trajectory"):
        del bench[key]
    (folder / "bench.json").write_text(json.dumps({"hsplan": "0.1.0", "bench": bench}))
    lines = [
        _record("p1_table", label, t, initial_solution_time=0.2, final_cost=5.0 + t, wall=1.0)
        for label in ("coupled", "decoupled")
        for t in range(2)
    ]
    (folder / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    spec, records = load_folder(folder)
    assert spec.raw and not spec.trajectory
    assert [r["raw_cost"] for r in records] == [5.0, 6.0, 5.0, 6.0]
    assert not any(r["simplified"] for r in records)
    coupled = rows(spec, records)[0]
    assert coupled.cost_median == pytest.approx(5.5) and coupled.simplified_median is None
    assert coupled.timed == 0 and coupled.simplify_median is None
    report = runner.invoke(app, ["report", str(folder)])
    assert report.exit_code == 0, report.stderr
    assert "5.50" in report.stdout and "not simplified" in report.stdout
    with pytest.raises(Exception, match="differs in raw, trajectory"):
        RunStore.open(folder, _spec(trials=2), resume=True)
    RunStore.open(folder, _spec(trials=2, raw=True, trajectory=False), resume=True)


def test_bench_simplification_options_are_validated() -> None:
    from hsplan.planning.simplify import SimplifyOptions

    spec = _spec()
    assert (spec.raw, spec.simplify_time, spec.trajectory) == (False, 0.5, True)
    assert SimplifyOptions().time == DEFAULT_SIMPLIFY_TIME
    assert _spec(simplify_time=2.0, trajectory=False).simplify_time == 2.0
    for bad in ({"simplify_time": 0}, {"simplify_time": -1.0}, {"trajectory": "maybe"}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            _spec(**bad)
    with pytest.raises(ValueError, match="no effect with raw: true"):
        _spec(raw=True, simplify_time=2.0)
    schema = BenchSpec.model_json_schema()["properties"]
    assert all(schema[k]["description"] for k in ("raw", "simplify_time", "trajectory"))


def test_ompl_benchmark_statistics_reads_the_logs(tmp_path: Path) -> None:
    spec = _spec(trials=3)
    trace = [{"time": 0.5, "cost": 9.0, "samples": 10}, {"time": 2.0, "cost": 7.5, "samples": 90}]
    records = [
        _record(
            "p1_table",
            label,
            t,
            wall=5.0,
            initial_solution_time=0.5,
            raw_cost=7.5,
            final_cost=6.0,
            simplified=True,
            trajectory_duration=9.0,
            cost_trace=trace,
            counters={"vertices": 100, "state_checks": 1000, "time_simplify": 0.4},
            seed=t,
        )
        for label in ("coupled", "decoupled")
        for t in range(3)
    ]
    records[-1] = _record("p1_table", "decoupled", 2, status="TIMED_OUT", wall=5.0, seed=2)
    log = tmp_path / "p1_table.log"
    log.write_text(ompl_log(spec, "p1_table", records))
    script = Path(sys.executable).parent / "ompl_benchmark_statistics"
    database = tmp_path / "results.db"
    done = subprocess.run(
        [str(script), str(log), "-d", str(database)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(database) as db:
        runs = db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        planners = {r[0] for r in db.execute("SELECT name FROM plannerConfigs")}
        solved = db.execute("SELECT SUM(solved) FROM runs").fetchone()[0]
        progress = db.execute("SELECT COUNT(*) FROM progress").fetchone()[0]
        after = db.execute(
            "SELECT best_cost, simplified_cost, simplification_time, trajectory_duration "
            "FROM runs WHERE solved = 1"
        ).fetchall()
    assert runs == 6 and planners == {"coupled", "decoupled"} and solved == 5
    assert set(after) == {(7.5, 6.0, 0.4, 9.0)}
    assert progress == 2 * 5


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["p1_table", "--planners", "nope"], "unknown planner 'nope'"),
        (["no_such_scene", "--planners", "coupled"], "no_such_scene"),
        (["p1_table", "--planners", "coupled", "--trials", "0"], "--trials"),
        (["p1_table"], "--planners is needed"),
        (["p1_table", "--planners", "coupled", "--simplify-time", "0"], "--simplify-time"),
        (
            ["p1_table", "--planners", "coupled", "--raw", "--simplify-time", "2"],
            "no effect with raw: true",
        ),
    ],
)
def test_bench_refuses_bad_input(tmp_path: Path, args: list[str], message: str) -> None:
    result = runner.invoke(app, ["bench", *args, "--out", str(tmp_path / "b")])
    assert result.exit_code == 2, result.stdout + result.stderr
    assert message in result.stderr
    assert "Traceback" not in result.stderr


def test_bench_refuses_foreign_folders_and_bad_bench_files(tmp_path: Path) -> None:
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "runs.jsonl").write_text("{}\n")
    args = ["bench", "p1_table", "--planners", "coupled", "--out", str(foreign)]
    result = runner.invoke(app, args)
    assert result.exit_code == 2 and "not a bench folder" in result.stderr
    afile = tmp_path / "file"
    afile.write_text("x")
    result = runner.invoke(app, ["bench", "p1_table", "--planners", "coupled", "--out", str(afile)])
    assert result.exit_code == 2 and "is not a folder" in result.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: x\nscenes: [p1_table]\nentries: [{label: a, planner: coupled}]\ntrials: 1\n"
        "time: 1\ncolour: red\n"
    )
    result = runner.invoke(app, ["bench", str(bad), "--out", str(tmp_path / "c")])
    assert result.exit_code == 2 and "colour" in result.stderr
    result = runner.invoke(app, ["report", str(tmp_path / "nothing")])
    assert result.exit_code == 2 and "not a folder" in result.stderr


def test_sigkill_midway_then_resume_completes_every_run_once(tmp_path: Path) -> None:
    folder = tmp_path / "killed"
    command = [sys.executable, "-c", "from hsplan.cli import main; main()", "bench", "p1_table"]
    command += ["--planners", "coupled,decoupled", "--trials", "4", "--time", "5"]
    command += ["--max-samples", "400", "--workers", "1", "--out", str(folder)]
    command += ["--simplify-time", "0.05"]
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    runs = folder / "runs.jsonl"
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        if runs.exists() and len(runs.read_bytes().splitlines()) >= 2:
            break
        time.sleep(0.2)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    before = len(RunStore(folder).read())
    assert 2 <= before < 8
    done = subprocess.run([*command, "--resume"], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    records = RunStore(folder).read()
    keys = [(r["scene"], r["entry"], r["trial"]) for r in records]
    assert len(keys) == 8 and len(set(keys)) == 8
    assert load_folder(folder)[0].simplify_time == 0.05
    assert all(r["counters"]["time_simplify"] < 0.5 for r in records if r["simplified"])


def test_dask_executor_gives_the_same_rows(tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    spec = _spec(trials=1)
    local = run_bench(spec, tmp_path / "local", workers=2)
    dask = run_bench(spec, tmp_path / "dask", executor="dask")
    timings = ("pid", "wall", "cost_trace", "counters", "initial_solution_time", "stages")
    # Simplification has a time limit, so what it does depends on the machine's speed.
    simplified = ("final_cost", "path_states", "trajectory_duration")
    strip = timings + simplified
    assert [
        {k: v for k, v in r.items() if k not in strip}
        for r in sorted(dask.records, key=lambda r: (r["entry"], r["trial"]))
    ] == [
        {k: v for k, v in r.items() if k not in strip}
        for r in sorted(local.records, key=lambda r: (r["entry"], r["trial"]))
    ]
    assert [(r.entry, r.runs) for r in rows(spec, dask.records)] == [
        (r.entry, r.runs) for r in rows(spec, local.records)
    ]


def test_bundled_bench_files_validate() -> None:
    from hsplan.bench.bench import check_spec
    from hsplan.bench.spec import load_bench

    for name in ("table1", "table2"):
        spec = load_bench(ROOT / "configs" / "benchmarks" / f"{name}.yaml")
        check_spec(spec)
        assert spec.trials == 50 and spec.time == 100


def test_bundled_table3_records_the_seeded_posture_draw() -> None:
    """configs/benchmarks/table3.yaml holds exactly what scripts/draw_table3_postures.py
    draws with its recorded seed, and every posture is a collision-free start."""
    import importlib.util

    from hsplan.bench.bench import check_spec
    from hsplan.bench.spec import load_bench

    path = ROOT / "configs" / "benchmarks" / "table3.yaml"
    spec = load_bench(path)
    check_spec(spec)  # also loads each posture's start and checks it
    script = importlib.util.spec_from_file_location(
        "draw_table3_postures", ROOT / "scripts" / "draw_table3_postures.py"
    )
    assert script is not None and script.loader is not None
    module = importlib.util.module_from_spec(script)
    script.loader.exec_module(module)
    assert module.render(0, module.draw(0)) == path.read_text()
    assert [len(p) for p in spec.postures.values()] == [5, 5, 5]
    assert {Path(s).stem for s in spec.postures} == {
        "p1_table",
        "p4_shelf_obstacles",
        "p6_narrow_passage",
    }


def test_postures_cycle_over_trials_and_become_start_and_q_pre() -> None:
    from hsplan.bench.runner import tasks
    from hsplan.problem import load_problem, with_arm_posture

    arms = [[0.0] * 7, [0.1] * 7]
    spec = _spec(trials=5, postures={"p1_table": arms})
    todo = tasks(spec, {"p1_table": str(ROOT / "scenes" / "p1_table.yaml")}, set())
    assert [t.posture for t in todo if t.label == "coupled"] == [0, 1, 0, 1, 0]
    assert {t.arm for t in todo if t.posture == 1} == {tuple(arms[1])}
    problem = load_problem(ROOT / "scenes" / "p1_table.yaml")
    tucked = problem.start.copy()
    changed = with_arm_posture(problem, [0.2, 0.3, 0.0, -0.5, 0.0, -0.4, 0.0])
    assert np.allclose(changed.start[3:], [0.2, 0.3, 0.0, -0.5, 0.0, -0.4, 0.0])
    assert np.allclose(changed.predefined, changed.start[3:])
    assert np.allclose(changed.start[:3], tucked[:3]) and np.allclose(changed.goal, problem.goal)
    assert np.allclose(problem.start, tucked)  # the loaded problem is left alone
    record = run_one(_task(posture=1, arm=(0.2, 0.3, 0.0, -0.5, 0.0, -0.4, 0.0)))
    assert record["status"] == "SUCCESS" and record["posture"] == 1, record.get("message")


@pytest.mark.parametrize(
    ("postures", "message"),
    [
        ({"p2_table_obstacles": [[0.0] * 7]}, "postures: scene 'p2_table_obstacles' is not in"),
        ({"p1_table": []}, "has no posture"),
    ],
)
def test_postures_are_validated_with_the_bench(postures: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _spec(postures=postures)


@pytest.mark.parametrize(
    ("arm", "message"),
    [
        ([0.0] * 6, r"field 'postures.p1_table\[0\]': 6 values, expected 7"),
        ([0.0, 9.0, 0, 0, 0, 0, 0], r"postures.p1_table\[0\]'.*outside its bounds"),
        # The gripper folded back into the head.
        ([0.2, -0.4, 0.0, -1.9, -0.7, -1.4, 1.1], r"postures.p1_table\[0\]'.*collides"),
    ],
)
def test_a_bad_posture_is_refused_before_any_run(arm: list[float], message: str) -> None:
    from hsplan.bench.bench import check_spec
    from hsplan.errors import HsplanError

    with pytest.raises(HsplanError, match=message):
        check_spec(_spec(postures={"p1_table": [arm]}))


def test_table3_claims_hold_or_name_the_posture_that_breaks_them() -> None:
    from hsplan.bench.claims import check_claims

    spec = _spec(
        entries=[
            {"label": "D", "planner": "decoupled"},
            {"label": "C", "planner": "coupled"},
            {"label": "H", "planner": "harmonious"},
        ],
        trials=4,
        postures={"p1_table": [[0.0] * 7, [0.1] * 7]},
    )

    def runs(h_cost_posture_1: float) -> list[dict[str, Any]]:
        out = []
        for trial in range(4):
            posture = trial % 2
            for label, (t, c) in {"D": (3.0, 8.0), "C": (2.0, 9.0), "H": (1.0, 6.0)}.items():
                cost = h_cost_posture_1 if label == "H" and posture == 1 else c
                out.append(
                    _record(
                        "p1_table",
                        label,
                        trial,
                        posture=posture,
                        initial_solution_time=t,
                        raw_cost=cost,
                    )
                )
        return out

    def table3(records: list[dict[str, Any]]) -> list[Any]:
        return [c for c in check_claims(spec, records) if "Table III" in c.text]

    sooner, shorter = table3(runs(6.0))
    assert sooner.held and shorter.held and "ahead with every one" in shorter.numbers
    sooner, shorter = table3(runs(8.5))
    assert sooner.held and shorter.held is False
    assert "p1_table posture 1: 8.50, not ahead of D 8.00" in shorter.numbers
    assert "C" not in shorter.numbers.split("not ahead of")[1]
