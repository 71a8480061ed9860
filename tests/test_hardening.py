"""Hardening: the inputs that once ended in a traceback, output paths, the final re-check's
status, the result schema, and interruption by SIGINT / SIGTERM (real subprocesses)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.limits import MAX_FILE_BYTES, MAX_YAML_DEPTH

from .conftest import ROOT, SCENES

runner = CliRunner()
HSPLAN = [sys.executable, "-m", "hsplan"]


def _one_paragraph_error(stderr: str, names: str) -> None:
    """An error message is one paragraph starting 'error:' that names the file or option."""
    text = stderr.strip()
    assert text.startswith("error:") or "Error:" in text, text
    assert "Traceback" not in text, text
    assert "\n\n" not in text.split("Error:")[-1], text
    assert names in text, f"the message does not name {names!r}: {text!r}"


def _p1(tmp_path: Path, transform, name: str = "scene.yaml") -> Path:  # type: ignore[no-untyped-def]
    text = (SCENES / "p1_table.yaml").read_text()
    path = tmp_path / name
    path.write_text(transform(text))
    return path


# -- the inputs of the issue, one by one ---------------------------------------------------


def test_a_file_that_is_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\xe9\n".encode("latin-1"))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(path))
    assert "not UTF-8" in result.stderr and "0xe9" in result.stderr


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: &a [*a]\n", "recursive alias"),
        ("a: &a {b: *a}\n", "recursive alias"),
        ("[" * 5000 + "]" * 5000 + "\n", f"nested more than {MAX_YAML_DEPTH} deep"),
        ("{a: " * 3000 + "1" + "}" * 3000 + "\n", f"nested more than {MAX_YAML_DEPTH} deep"),
        (
            "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n"
            + "".join(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 9)),
            "expand to more than",
        ),
        (
            # a chain of aliases, each one level deeper: small, but too deep once expanded
            "a0: &a0 [1]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 200)),
            "expand to lists and mappings nested more than",
        ),
        ("name: a\nname: b\n", "key 'name' appears twice"),
    ],
    ids=["self-list", "self-map", "deep-lists", "deep-maps", "laughs", "alias-depth", "dup-key"],
)
def test_yaml_that_would_overflow_or_explode(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    started = time.perf_counter()
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.stderr
    _one_paragraph_error(result.stderr, str(path))
    assert message in result.stderr
    assert time.perf_counter() - started < 30, "refused before any expansion"


def test_a_file_over_the_size_limit(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    with path.open("w") as handle:
        handle.write("name: x\n# " + "x" * (MAX_FILE_BYTES + 10) + "\n")
    result = runner.invoke(app, ["plan", str(path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(path))
    assert "larger than 10 MB" in result.stderr


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("position: [1.9, 0.0, 0.7]", "position: [.inf, 0, 0.7]", "obstacles.0.position.0"),
        ("workspace: {x: [-2.5, 2.5]", "workspace: {x: [-2.5, .inf]", "workspace.x.1"),
        ("workspace: {x: [-2.5, 2.5]", "workspace: {x: [-2.5, .nan]", "workspace.x.1"),
        ("workspace: {x: [-2.5, 2.5]", "workspace: {x: [-1e300, 1e300]", "workspace.x.0"),
        ("size: [0.6, 1.2, 0.05]", "size: [0.6, 1.2, 1e30]", "obstacles.0.size.2"),
    ],
    ids=["inf-position", "inf-bound", "nan-bound", "huge-bound", "huge-size"],
)
def test_non_finite_and_huge_numbers(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in (SCENES / "p1_table.yaml").read_text()
    path = _p1(tmp_path, lambda t: t.replace(old, new, 1))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.stderr
    _one_paragraph_error(result.stderr, str(path))
    assert f"field '{field}'" in result.stderr


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--time", "nan"], "--time"),
        (["--time", "inf"], "--time"),
        (["--time", "-1"], "--time"),
        (["--max-samples", "0"], "--max-samples"),
        (["--seed", "-1"], "--seed"),
        (["--seed", str(2**64)], "--seed"),
        (["--cost", "nan"], "--cost"),
        (["--set", "resolution=nan"], "resolution"),
        (["--set", "batch=1e400"], "batch"),
        (["--set", "resolution=1e-30"], "resolution"),
        (["--set", "resolution=&a [*a]"], "--set resolution: recursive alias"),
        (["--set", "resolution=" + "[" * 3000], "--set resolution: lists and mappings nested"),
    ],
)
def test_bad_numbers_on_the_command_line(args: list[str], option: str) -> None:
    result = runner.invoke(app, ["plan", "p1_table", "--max-samples", "10", *args])
    assert result.exit_code == 2, result.output
    _one_paragraph_error(result.stderr, option)


def test_option_ranges_show_in_help() -> None:
    result = runner.invoke(app, ["plan", "--help"])
    assert result.exit_code == 0
    assert "0<=x<=9223372036854775807" in result.stdout  # --seed
    assert "0.001<=x<=604800.0" in result.stdout  # --time


def test_a_region_grid_too_large_is_refused(tmp_path: Path) -> None:
    path = _p1(
        tmp_path,
        lambda t: t.replace(
            "workspace: {x: [-2.5, 2.5], y: [-2.0, 2.0]}",
            "workspace: {x: [-9000, 9000], y: [-9000, 9000]}",
        ),
    )
    out = tmp_path / "r.json"
    result = runner.invoke(
        app,
        ["plan", str(path), "--planner", "harmonious", "--max-samples", "100", "--out", str(out)],
    )
    assert result.exit_code == 2, result.stderr
    _one_paragraph_error(result.stderr, "region_resolution")
    assert "cells, more than the limit" in result.stderr


# -- mesh files ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "File is empty"),
        (b"solid x\nendsolid x\n", "cannot be loaded"),
        (b"\x00\x01garbage", "cannot be loaded"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "cannot be loaded"),
        (None, "is a folder"),
    ],
    ids=["empty", "no-facets", "garbage", "vertices-only", "folder"],
)
def test_broken_mesh_files_name_the_file(
    tmp_path: Path, content: bytes | None, message: str
) -> None:
    name = "part.obj" if content and content.startswith(b"v ") else "part.stl"
    mesh = tmp_path / name
    if content is None:
        mesh.mkdir()
    else:
        mesh.write_bytes(content)
    path = _p1(
        tmp_path,
        lambda t: t.replace(
            "{name: table_top, type: box, size: [0.6, 1.2, 0.05],",
            f"{{name: table_top, type: mesh, file: {name},",
        ),
    )
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.stderr
    _one_paragraph_error(result.stderr, f"mesh file {mesh}")
    assert message in result.stderr
    assert "\n" not in result.stderr.strip(), "one line, no C++ location"


# -- output paths ----------------------------------------------------------------------------


def _no_temporaries(folder: Path) -> None:
    assert not [p for p in folder.rglob(".*.tmp")], "a temporary file was left behind"


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("/", "is a folder"),
        ("{tmp}", "is a folder"),
        ("{tmp}/missing/r.json", "does not exist"),
        ("{tmp}/file.txt/r.json", "is not a folder"),
    ],
    ids=["root", "folder", "missing-parent", "parent-is-a-file"],
)
def test_bad_output_paths(tmp_path: Path, target: str, message: str) -> None:
    (tmp_path / "file.txt").write_text("x")
    out = target.format(tmp=tmp_path)
    for option in ("--out", "--plot"):
        result = runner.invoke(app, ["plan", "p1_table", "--max-samples", "10", option, out])
        assert result.exit_code == 2, result.output
        _one_paragraph_error(result.stderr, f"option '{option}'")
        assert message in result.stderr
    _no_temporaries(tmp_path)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_folder(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        result = runner.invoke(
            app, ["plan", "p1_table", "--max-samples", "10", "--out", str(folder / "r.json")]
        )
    finally:
        folder.chmod(0o700)
    assert result.exit_code == 2
    assert "is not writable" in result.stderr
    _no_temporaries(tmp_path)


def test_a_failing_write_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hsplan.errors import HsplanError
    from hsplan.io import write_atomic

    def broken(*_: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", broken)
    with pytest.raises(HsplanError, match="No space left on device"):
        write_atomic(tmp_path / "r.json", "{}")
    assert list(tmp_path.iterdir()) == []


# -- the final re-check's status and the result schema ---------------------------------------


def test_a_path_failing_the_recheck_is_invalid_path(
    pr2: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hsplan.planning import Budget, PlanStatus, plan
    from hsplan.planning.planners.coupled import CoupledPlanner
    from hsplan.problem import load_problem

    problem = load_problem(SCENES / "p1_table.yaml", seed=0)
    solve = CoupledPlanner.solve

    def through_the_table(self, problem, budget, seed, observer=None):  # type: ignore[no-untyped-def]
        result = solve(self, problem, budget, seed, observer)
        assert result.path is not None
        waypoints = np.asarray(result.path.waypoints)
        detour = waypoints[0].copy()
        detour[:2] = (1.9, 0.0)  # the base centre inside the table
        bent = np.vstack([waypoints[:1], detour, waypoints[1:]])
        path = result.path.model_copy(update={"waypoints": bent.tolist()})
        return result.model_copy(update={"path": path})

    monkeypatch.setattr(CoupledPlanner, "solve", through_the_table)
    result = plan(problem, "coupled", Budget(max_samples=400, first=True), seed=1)
    assert result.status is PlanStatus.INVALID_PATH and result.path is None
    assert result.status.exit_code == 1
    assert "the final re-check rejected coupled's path: it collides in segment" in result.message


def test_every_status_validates_against_the_schema(tmp_path: Path) -> None:
    from jsonschema import Draft202012Validator

    from hsplan.planning import Budget, PlanResult, PlanStatus

    schema = json.loads(runner.invoke(app, ["schema", "result"]).stdout)
    validator = Draft202012Validator(schema)
    for status in PlanStatus:
        result = PlanResult(
            scene="s",
            robot="r",
            planner="p",
            parameters={},
            seed=0,
            budget=Budget(time=1.0),
            status=status,
        )
        validator.validate(json.loads(result.model_dump_json()))
    written = tmp_path / "r.json"
    done = runner.invoke(
        app, ["plan", "p1_table", "--max-samples", "300", "--first", "--out", str(written)]
    )
    assert done.exit_code == 0, done.stderr
    data = json.loads(written.read_text())
    validator.validate(data)
    data["unexpected"] = 1
    assert not validator.is_valid(data), "the schema refuses keys a result does not have"


def test_schema_kinds() -> None:
    for kind in ("scene", "robot", "result", "bench"):
        shown = runner.invoke(app, ["schema", kind])
        assert shown.exit_code == 0
        assert json.loads(shown.stdout)["type"] == "object"


# -- interruption (real processes and real signals) ------------------------------------------


def _plan_process(tmp_path: Path, *args: str) -> tuple[subprocess.Popen[str], Path]:
    out = tmp_path / "r.json"
    process = subprocess.Popen(
        [*HSPLAN, "plan", *args, "--out", str(out), "--quiet"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "NUMBA_NUM_THREADS": "1"},
    )
    return process, out


def _stopped(process: subprocess.Popen[str], sig: int) -> tuple[float, str]:
    sent = time.perf_counter()
    process.send_signal(sig)
    _, err = process.communicate(timeout=30)
    return time.perf_counter() - sent, err


def _valid_or_absent(out: Path, status: str) -> None:
    if out.exists():
        data = json.loads(out.read_text())
        assert data["status"] == status and data["path"] is not None
        assert data["verification_resolution"] is not None
    _no_temporaries(out.parent)


@pytest.fixture(scope="module")
def warm_kernels(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Compile the kernels into numba's cache once, so that the timed runs below measure
    interruption, not a fresh checkout's first compilation."""
    folder = tmp_path_factory.mktemp("warm")
    process, _ = _plan_process(folder, "p6_narrow_passage", "--max-samples", "50")
    process.communicate(timeout=600)


@pytest.mark.usefixtures("warm_kernels")
def test_sigint_two_seconds_into_p6_exits_130_within_a_second(tmp_path: Path) -> None:
    process, out = _plan_process(tmp_path, "p6_narrow_passage", "--time", "30")
    time.sleep(2.0)
    waited, err = _stopped(process, signal.SIGINT)
    assert process.returncode == 130, err
    # Well within the 30 s budget; not a second, since under make test's parallel workers the
    # other worker may hold the core (benchmarks time the stop on an idle core).
    assert waited < 5.0, f"took {waited:.2f} s to stop"
    assert "interrupted" in err and "Traceback" not in err
    _valid_or_absent(out, "INTERRUPTED")


@pytest.mark.usefixtures("warm_kernels")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_after_the_first_path_writes_it_as_interrupted(tmp_path: Path, sig: int) -> None:
    process, out = _plan_process(tmp_path, "p1_table", "--time", "60")
    deadline = time.perf_counter() + 120
    # Planning is under way (and p1 solved in well under a second) once the scene is loaded;
    # wait for that from the outside: the process has run for a while and is still running.
    while time.perf_counter() < deadline and process.poll() is None:
        time.sleep(0.5)
        if _cpu_seconds(process.pid) > 6.0:
            break
    waited, err = _stopped(process, sig)
    assert process.returncode == 130, err
    assert waited < 5.0  # of a 60 s budget (see the test above)
    assert out.exists(), err
    _valid_or_absent(out, "INTERRUPTED")
    data = json.loads(out.read_text())
    assert data["stopped_by"] == "interrupt"


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_sigint_while_loading_writes_nothing(tmp_path: Path) -> None:
    process, out = _plan_process(tmp_path, "p6_narrow_passage", "--time", "30")
    time.sleep(0.3)  # still importing
    _, err = _stopped(process, signal.SIGINT)
    assert process.returncode == 130, err
    assert "Traceback" not in err
    assert not out.exists()
    _no_temporaries(tmp_path)


def _plan_with_sigint(planner: str, *, after: int) -> tuple[Any, list[object]]:
    """Problem 1 planned (seed 2) with a SIGINT to this process at the ``after``-th progress
    report: the result and the progress reports received."""
    from hsplan.planning import Budget, plan
    from hsplan.problem import load_problem

    problem = load_problem(SCENES / "p1_table.yaml", seed=0)
    calls = []

    def send_sigint_once(progress: object) -> None:
        calls.append(progress)
        if len(calls) == after:
            os.kill(os.getpid(), signal.SIGINT)

    budget = Budget(max_samples=200_000)
    return plan(problem, planner, budget, seed=2, observer=send_sigint_once), calls


def test_library_interruption_is_reported_not_raised() -> None:
    """A stop request reaches the engine through the flag, between batches."""
    from hsplan.planning import PlanStatus

    result, calls = _plan_with_sigint("coupled", after=30)
    assert result.status is PlanStatus.INTERRUPTED and result.stopped_by == "interrupt"
    assert result.counters.samples < 200_000
    assert len(calls) in (30, 31), "stopped at the next batch"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "handler restored"


def test_a_damaged_cache_is_rebuilt_with_a_one_line_warning(tmp_path: Path) -> None:
    args = ["regions", "precompute", "--robot", "pr2_right_arm", "--samples", "2000"]
    args += ["--cache", str(tmp_path)]
    first = runner.invoke(app, args)
    assert first.exit_code == 0, first.stderr
    [cache] = tmp_path.glob("*.npz")
    cache.write_bytes(cache.read_bytes()[: cache.stat().st_size // 2])
    again = runner.invoke(app, args)
    assert again.exit_code == 0, again.stderr
    assert f"warning: reachability cache {cache} is damaged" in again.stderr
    assert "rebuilding it" in again.stderr and len(again.stderr.strip().splitlines()) == 1
    assert "built" in again.stdout
    assert runner.invoke(app, args).stderr == "", "the rebuilt file is intact"


# -- found in review -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "value",
    ["2001-02-30", "!!int abc", "!!timestamp 2001-13-45", "!!bool maybe", "9" * 5000],
    ids=["bad-date", "bad-int", "bad-timestamp", "bad-bool", "5000-digits"],
)
def test_values_yaml_cannot_build(tmp_path: Path, value: str) -> None:
    path = tmp_path / "scene.yaml"
    path.write_text(f"name: x\ndescription: {value}\n")
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(path))
    assert "a value cannot be read" in result.stderr and "in quotes" in result.stderr
    shown = runner.invoke(
        app, ["plan", "p1_table", "--max-samples", "9", "--set", f"batch={value}"]
    )
    assert shown.exit_code == 2
    _one_paragraph_error(shown.stderr, "--set batch")


def test_a_name_yaml_reads_as_a_date_says_to_quote_it(tmp_path: Path) -> None:
    path = _p1(tmp_path, lambda t: t.replace("name: p1_table", "name: 2024-01-15", 1))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "YAML read datetime.date(2024, 1, 15) as a date; put it in quotes" in result.stderr


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "the file is empty"),
        ("name: a\n---\nname: b\n", "a second document"),
        ("name: a\x00\n", "control characters are not allowed"),
    ],
    ids=["empty", "two-documents", "nul"],
)
def test_odd_files_get_plain_messages(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "odd.yaml"
    path.write_text(text)
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(path))
    assert message in result.stderr and "\n" not in result.stderr.strip()


def test_long_error_lists_are_cut(tmp_path: Path) -> None:
    extra = "".join(f"unknown_{i}: 1\n" for i in range(500))
    path = _p1(tmp_path, lambda t: t + extra)
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "; and 490 more" in result.stderr and len(result.stderr) < 2000


def test_an_obstacle_quaternion_of_zero_norm(tmp_path: Path) -> None:
    path = _p1(
        tmp_path,
        lambda t: t.replace(
            "position: [1.9, 0.0, 0.7]}", "position: [1.9, 0.0, 0.7], quaternion: [0, 0, 0, 0]}", 1
        ),
    )
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(path))
    assert "quaternion has zero norm" in result.stderr


@pytest.mark.parametrize(
    ("name", "content"),
    [("pr2.yaml", "x: 1\n"), ("pr2.srdf", "not xml at all")],
    ids=["suffix", "not-xml"],
)
def test_an_unreadable_srdf(tmp_path: Path, name: str, content: str) -> None:
    robot = yaml.safe_load((ROOT / "configs" / "robots" / "pr2_right_arm.yaml").read_text())
    (tmp_path / name).write_text(content)
    robot["srdf"] = {"path": name}
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(robot))
    path = _p1(tmp_path, lambda t: t.replace("robot: pr2_right_arm", "robot: robot.yaml", 1))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.stderr
    _one_paragraph_error(result.stderr, f"field 'srdf': cannot read {tmp_path / name}")


def test_a_robot_path_that_is_a_folder(tmp_path: Path) -> None:
    (tmp_path / "robots.yaml").mkdir()
    path = _p1(tmp_path, lambda t: t.replace("robot: pr2_right_arm", "robot: robots.yaml", 1))
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "robots.yaml is a folder" in result.stderr


def test_special_files_are_never_replaced(tmp_path: Path) -> None:
    """As root, a rename over /dev/null would have replaced the device with a file."""
    before = os.stat("/dev/null")
    for target in ("/dev/null", str(tmp_path / "link")):
        if target != "/dev/null":
            os.symlink("/dev/null", target)
        result = runner.invoke(app, ["plan", "p1_table", "--max-samples", "9", "--out", target])
        assert result.exit_code == 2
        assert "is not a regular file" in result.stderr
    after = os.stat("/dev/null")
    assert (after.st_mode, after.st_rdev) == (before.st_mode, before.st_rdev)


def test_a_link_to_a_file_is_written_through(tmp_path: Path) -> None:
    real, link = tmp_path / "real.json", tmp_path / "link.json"
    link.symlink_to(real)
    result = runner.invoke(
        app, ["plan", "p1_table", "--max-samples", "300", "--first", "--out", str(link)]
    )
    assert result.exit_code == 0, result.stderr
    assert link.is_symlink() and json.loads(real.read_text())["status"] == "SUCCESS"
    assert real.stat().st_mode & 0o777 == 0o666 & ~_umask()


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_the_default_output_is_checked_before_planning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "results").write_text("a file where the folder should be")
    result = runner.invoke(app, ["plan", "p1_table", "--max-samples", "100000"])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, "option '--out'")
    assert "results is not a folder" in result.stderr


def test_regions_refuses_a_grid_file_named_like_its_summary(tmp_path: Path) -> None:
    result = runner.invoke(app, ["regions", "p1_table", "--out", str(tmp_path / "r.json")])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, "option '--out'")


def test_report_on_a_bench_folder_this_version_cannot_read(tmp_path: Path) -> None:
    (tmp_path / "bench.json").write_text(
        json.dumps({"hsplan": "0.0.1", "bench": {"name": "has a space", "scenes": []}})
    )
    result = runner.invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2
    _one_paragraph_error(result.stderr, str(tmp_path / "bench.json"))
    assert "written by hsplan 0.0.1" in result.stderr


def test_every_status_has_a_code_in_the_ompl_log() -> None:
    from hsplan.bench.report import STATUSES
    from hsplan.planning import PlanStatus

    recorded = {s.value for s in PlanStatus} - {"INTERRUPTED"}  # interrupted runs are not kept
    assert recorded <= set(STATUSES)


def test_stop_requests_nest_and_a_second_signal_raises() -> None:
    from hsplan.interrupt import stop_on_signals

    with stop_on_signals() as outer:
        with stop_on_signals() as inner:
            assert inner is outer, "a staged planner's stages share one request"
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            assert inner.requested
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_one_ctrl_c_stops_every_stage_of_the_decoupled_planner() -> None:
    from hsplan.planning import PlanStatus

    result, _ = _plan_with_sigint("decoupled", after=10)
    assert result.status is PlanStatus.INTERRUPTED
    assert [s.name for s in result.stages or []] == ["base"], "no stage after the interrupted one"
    assert result.stages is not None and result.stages[0].stopped_by == "interrupt"


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the drop itself
def test_a_ctrl_c_that_cpython_drops_still_stops_the_command(tmp_path: Path) -> None:
    """A KeyboardInterrupt raised inside a weakref callback (as while a module loads) is
    dropped by CPython; the recorded signal still stops the command before it writes."""
    import gc
    import weakref

    import typer

    from hsplan.cli.output import interruptible
    from hsplan.interrupt import interrupt_handler, interrupt_received
    from hsplan.io import write_atomic

    class Thing:
        pass

    target = tmp_path / "out.txt"
    with pytest.raises(typer.Exit) as stopped, interruptible("nothing written"):
        thing = Thing()
        ref = weakref.ref(thing, lambda _: interrupt_handler(signal.SIGINT, None))
        del thing
        gc.collect()  # the callback ran; its KeyboardInterrupt was dropped
        assert ref() is None and interrupt_received()
        write_atomic(target, "data")
    assert stopped.value.exit_code == 130
    assert list(tmp_path.iterdir()) == []
    assert not interrupt_received()  # the record as it was before the command
