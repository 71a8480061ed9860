"""The public Python API (``import hsplan``) and the example scripts that use it."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hsplan
from hsplan.planning import Budget
from hsplan.planning import plan as planning_plan
from hsplan.planning.planners.coupled import CoupledPlanner
from tests.scene_checks import scene_problem

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def test_the_public_surface_is_what_all_names() -> None:
    for name in hsplan.__all__:
        assert getattr(hsplan, name) is not None, name
    assert sorted(dir(hsplan)) == sorted(hsplan.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = hsplan.nope  # type: ignore[attr-defined]


def test_the_readme_shows_one_line_of_the_public_api() -> None:
    """The issue's bar runs this line from an empty folder with only the wheel installed
    (``.ci/wheel-check``); here: it is there, and it is the API's plan and load."""
    lines = [
        line.strip()
        for line in (ROOT / "README.md").read_text().splitlines()
        if line.strip().startswith("python -c ") and "import hsplan" in line
    ]
    assert len(lines) == 1, "the README shows one python -c line with the public API"
    _, flag, code = shlex.split(lines[0])
    assert flag == "-c" and "hsplan.load(" in code and "hsplan.plan(" in code
    compile(code, "README", "exec")


def test_plan_is_the_planning_entry_point_with_a_trajectory() -> None:
    problem = scene_problem("p1_table")
    result = hsplan.plan(problem, "coupled", samples=200, seed=3)
    same = planning_plan(problem, "coupled", Budget(max_samples=200), seed=3)
    assert result.path == same.path and result.final_cost == same.final_cost
    assert result.trajectory is not None and result.trajectory.duration > 0
    assert hsplan.plan(problem, "coupled", samples=200, trajectory=False).trajectory is None
    # a Planner instance, with its own parameters; overrides are for names
    instance = hsplan.plan(problem, CoupledPlanner(), samples=200, seed=3, trajectory=False)
    assert instance.path == same.path
    with pytest.raises(hsplan.ConfigError, match="overrides are for a planner given by name"):
        hsplan.plan(problem, CoupledPlanner(), samples=200, params={"batch": 8})
    raw = hsplan.plan(problem, "coupled", samples=200, seed=3, simplify=False)
    assert raw.path == raw.raw_path == same.raw_path


def test_a_result_in_arrays_and_json(tmp_path: Path) -> None:
    result = hsplan.plan(scene_problem("p1_table"), "harmonious", samples=300)
    assert result.solved and result.waypoints is not None and result.raw_waypoints is not None
    assert result.waypoints.shape == (len(result.path.waypoints), 10)  # type: ignore[union-attr]
    np.testing.assert_array_equal(result.waypoints[0], scene_problem("p1_table").start)
    costs = result.costs
    assert costs.shape == (len(result.cost_trace), 3)
    assert np.all(np.diff(costs[:, 1]) < 0) and costs[-1, 1] == pytest.approx(result.raw_cost)
    assert result.trajectory is not None
    t, q, qd, qdd = result.trajectory.arrays()
    assert t.shape == (len(q),) and q.shape == qd.shape == qdd.shape == (len(t), 10)

    text = result.to_json()
    back = hsplan.PlanResult.from_json(text)
    assert back.to_json() == text and json.loads(text)["status"] == "SUCCESS"
    file = result.save(tmp_path / "r.json")
    assert hsplan.PlanResult.load(file).to_json() == text
    with pytest.raises(hsplan.ConfigError, match="first at 'status'"):
        hsplan.PlanResult.from_json(text.replace('"SUCCESS"', '"MAYBE"'))
    with pytest.raises(hsplan.ConfigError, match=r"missing\.json not found"):
        hsplan.PlanResult.load(tmp_path / "missing.json")

    empty = hsplan.PlanResult(
        scene="p1_table",
        robot="pr2_right_arm",
        planner="coupled",
        parameters={},
        seed=0,
        budget=Budget(time=1),
        status=hsplan.PlanStatus.TIMED_OUT,
    )
    assert not empty.solved and empty.waypoints is None and empty.costs.shape == (0, 3)


def test_plot_and_replay_on_a_result(tmp_path: Path) -> None:
    problem = scene_problem("p1_table")
    result = hsplan.plan(problem, "coupled", samples=200, trajectory=False)
    given = hsplan.plot(result, tmp_path / "given.png", problem=problem)
    rebuilt = hsplan.plot(result, tmp_path / "rebuilt.png")  # from the scene the result names
    assert given.read_bytes()[:8] == rebuilt.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = hsplan.replay(result, tmp_path / "replay.html", problem=problem)
    assert "var hsplanCommands" in page.read_text()
    failed = result.model_copy(update={"path": None, "status": hsplan.PlanStatus.TIMED_OUT})
    with pytest.raises(hsplan.ConfigError, match="no path to replay"):
        hsplan.replay(failed, tmp_path / "none.html")
    moved = result.model_copy(update={"robot_sha256": "0" * 64})
    with pytest.raises(hsplan.ConfigError, match="robot of scene 'p1_table' changed"):
        hsplan.plot(moved, tmp_path / "moved.png")


def test_load_by_name_or_file_and_bad_names(p1_path: Path) -> None:
    assert hsplan.load("p1_table").name == hsplan.load(p1_path).name == "p1_table"
    with pytest.raises(hsplan.ConfigError, match=r"scene: 'nope' is neither"):
        hsplan.load("nope")
    with pytest.raises(hsplan.ConfigError, match="unknown planner 'nope'; valid choices"):
        hsplan.plan(scene_problem("p1_table"), "nope", samples=10)


def test_planners_lists_every_planner_with_its_parameter_model() -> None:
    infos = {info.name: info for info in hsplan.planners()}
    assert {"coupled", "harmonious", "decoupled", "ompl:AORRTC"} <= set(infos)
    assert infos["harmonious"].origin == "hsplan"
    assert "prelude" in infos["harmonious"].params.model_fields
    assert issubclass(infos["coupled"].params, hsplan.PlannerParams)


@pytest.mark.parametrize(
    ("script", "args", "expected"),
    [
        ("plan_and_plot.py", ["--samples", "300"], ["p1_table / harmonious: SUCCESS", "wrote"]),
        ("custom_sampler.py", ["--samples", "200", "--seeds", "1"], ["halton: solved 1/1"]),
        (
            "small_bench.py",
            ["--trials", "1", "--samples", "200", "--workers", "1"],
            ["Coupled: solved 1/1", "Ours + Multi: solved 1/1", "report:"],
        ),
    ],
)
def test_the_examples_run(
    tmp_path: Path, script: str, args: list[str], expected: list[str]
) -> None:
    extra = ["--out", str(tmp_path / "out")] if script != "custom_sampler.py" else []
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args, *extra],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "NUMBA_NUM_THREADS": "1"},
    )
    assert done.returncode == 0, done.stderr
    for line in expected:
        assert line in done.stdout, done.stdout
