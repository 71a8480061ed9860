"""Goal regions, task sequences and reused roadmaps (issue 27)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.loading import load_scene
from hsplan.errors import ConfigError
from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.registry import make_planner
from hsplan.planning.roadmaps import load_roadmap, save_roadmap
from hsplan.planning.tasks import step_budget
from hsplan.problem import Problem, _moved, load_problem
from hsplan.regions.grid import target_in_base
from hsplan.robot.ik import pose_error
from hsplan.robot.metric import path_length
from hsplan.robot.targets import TargetRegion, axis_rotation

from .conftest import SCENES

runner = CliRunner()
P1 = yaml.safe_load((SCENES / "p1_table.yaml").read_text())
#: Problem 1's object: a cylinder whose axis is vertical through (1.75, 0).
CUP_AXIS = {"direction": [0, 0, 1], "point": [1.75, 0.0, 0.8]}


def _write(tmp_path: Path, name: str, **changes: Any) -> Path:
    doc = {**P1, "name": name, **changes}
    doc = {k: v for k, v in doc.items() if v is not None}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = axis_rotation(np.array([0.0, 0.0, 1.0]), yaw)
    pose[:3, 3] = [x, y, z]
    return pose


# -- target regions ----------------------------------------------------------------------------


def test_an_exact_region_measures_as_pose_error() -> None:
    target = _pose(1.0, 0.0, 0.8, 0.3)
    region = TargetRegion.exact(target)
    assert region.is_exact and len(region.representatives()) == 1
    other = _pose(1.01, 0.02, 0.8, 0.35)
    position, rotation, alternative = region.error(other)
    assert (position, rotation) == pytest.approx(pose_error(other, target))
    assert alternative == 0


def test_a_free_axis_accepts_every_turn_about_it_and_nothing_else() -> None:
    nominal = _pose(1.67, 0.0, 0.8, 0.0)  # 8 cm from the axis, facing it
    region = TargetRegion(
        nominal[None], np.zeros(3), 0.0, np.array([0.0, 0.0, 1.0]), np.array([1.75, 0.0, 0.8])
    )
    assert len(region.representatives()) == 8
    for angle in np.linspace(-3.0, 3.0, 13):
        turned = region.turned(nominal, angle)
        assert np.hypot(*(turned[:2, 3] - [1.75, 0.0])) == pytest.approx(0.08)
        position, rotation, _ = region.error(turned)
        assert position < 1e-6 and rotation < 1e-5
    # facing away from the axis, or off the circle: outside
    position, rotation, _ = region.error(_pose(1.67, 0.0, 0.8, np.pi))
    assert rotation > 1.0
    position, _, _ = region.error(_pose(1.60, 0.0, 0.8, 0.0))
    assert position > 0.05


def test_tolerances_and_alternatives() -> None:
    a, b = _pose(1.0, 0.0, 0.8, 0.0), _pose(0.0, 1.0, 0.8, 1.57)
    region = TargetRegion(np.stack([a, b]), np.array([0.05, 0.05, 0.0]), 0.1)
    assert region.error(_pose(1.04, -0.03, 0.8, 0.08))[:2] == (0.0, 0.0)
    position, rotation, which = region.error(_pose(0.0, 1.1, 0.8, 1.57))
    assert which == 1 and position == pytest.approx(0.05) and rotation == 0.0


def test_a_drawn_pose_is_reached_from_the_moved_base_as_the_representative_is() -> None:
    """The planar motion draw() returns carries a base reaching a representative to one
    reaching the drawn pose: the target seen from the base is the same."""
    nominal = _pose(1.67, 0.0, 0.8, 0.0)
    region = TargetRegion(
        nominal[None], np.zeros(3), 0.0, np.array([0.0, 0.0, 1.0]), np.array([1.75, 0.0, 0.8])
    )
    rng = np.random.default_rng(4)
    base = np.array([1.0, -0.3, 0.2])
    for k, representative in enumerate(region.representatives()):
        pose, motion, pivot = region.draw(rng, k)
        assert region.error(pose)[:2] == pytest.approx((0.0, 0.0), abs=1e-6)
        moved = _moved(base, pivot, motion)
        seen = target_in_base(moved[None], pose)
        expected = target_in_base(base[None], representative)
        np.testing.assert_allclose(seen, expected, atol=1e-9)


# -- goal regions in scenes ------------------------------------------------------------------


def test_exact_scenes_digest_as_before() -> None:
    """The new goal and task fields at their defaults leave a scene's digest as it was, so
    that results recorded before still replay (problem 1's digest before issue 27)."""
    scene = load_scene(SCENES / "p1_table.yaml")
    digest = "fd85fc5c1d9a836d797c617aa944980065d587683ac1a5a12a687d568138bf4c"
    assert scene.digest(SCENES / "p1_table.yaml") == digest


def test_a_cylinder_from_any_side_plans_and_reports_the_pose_reached(tmp_path: Path) -> None:
    goal = {**P1["goal"], "free_axis": CUP_AXIS, "tolerance": {"position": [0.01, 0.01, 0.01]}}
    path = _write(tmp_path, "p1_any_side", goal=goal)
    problem = load_problem(path)
    assert not problem.target.is_exact and len(problem.target.representatives()) == 8
    position, rotation, _ = problem.target.error(problem.robot.ee_pose(problem.goal))
    assert position <= 1e-3 and rotation <= 1e-2  # IK's tolerance
    result = plan(problem, "harmonious", Budget(max_samples=600), seed=1)
    assert result.status is PlanStatus.SUCCESS, result.message
    reached = result.goal_reached
    assert reached is not None and reached.alternative == 0
    assert reached.position_error <= 1e-3 and reached.rotation_error <= 1e-2
    radius = np.hypot(reached.position[0] - 1.75, reached.position[1])
    assert 0.07 <= radius <= 0.095  # on the circle about the cup, within the 1 cm box


def test_a_region_refuses_an_explicit_configuration(tmp_path: Path) -> None:
    goal = {**P1["goal"], "free_axis": CUP_AXIS, "configuration": [0.0] * 10}
    path = _write(tmp_path, "p1_bad", goal=goal)
    with pytest.raises(ConfigError, match="an explicit configuration needs an exact target"):
        load_scene(path)
    both = _write(tmp_path, "p1_both", task=[{"name": "pick", "goal": P1["goal"]}])
    with pytest.raises(ConfigError, match="give either 'goal'"):
        load_scene(both)


# -- tasks -----------------------------------------------------------------------------------

PLACE = {"position": [1.67, -0.4, 0.80], "orientation": {"rpy": [0.0, 0.0, 0.0]}}


def _task(tmp_path: Path) -> Path:
    steps = [
        {"name": "pick", "goal": P1["goal"]},
        {
            "name": "place",
            "hold": "tucked",
            "goal": {**PLACE, "tolerance": {"position": [0.05, 0.05, 0.0]}},
        },
    ]
    return _write(tmp_path, "p1_task", goal=None, task=steps)


def test_the_budget_is_split_by_the_steps_left() -> None:
    budget = Budget(time=20.0, max_samples=1000)
    first = step_budget(budget, 2, 0.0, 0, reserve=0.5)
    assert first.time == pytest.approx(9.5) and first.max_samples == 500
    second = step_budget(budget, 1, 6.0, 300, reserve=0.5)  # the first used 6 s, 300 samples
    assert second.time == pytest.approx(13.5) and second.max_samples == 700
    assert step_budget(budget, 1, 25.0, 2000).time == pytest.approx(0.05)  # still a try


def test_a_task_plans_its_steps_in_order_on_one_roadmap(tmp_path: Path) -> None:
    problem = load_problem(_task(tmp_path))
    assert problem.step == "pick"
    result = plan(problem, "coupled", Budget(max_samples=800), seed=0)
    assert result.status is PlanStatus.SUCCESS, result.message
    assert result.steps is not None and [s.name for s in result.steps] == ["pick", "place"]
    pick, place = result.steps
    assert pick.path is not None and place.path is not None
    assert place.path.waypoints[0] == pick.path.waypoints[-1]  # from where the pick ended
    assert place.counters.recalled == pick.counters.vertices  # the pick's roadmap, kept
    assert pick.counters.recalled == 0
    assert result.path is not None
    assert len(result.path.waypoints) == len(pick.path.waypoints) + len(place.path.waypoints) - 1
    assert result.final_cost == pytest.approx(pick.final_cost + place.final_cost)
    assert place.budget.max_samples == 800 - pick.counters.samples
    reached = place.goal_reached
    assert reached is not None and abs(reached.position[1] + 0.4) <= 0.05 + 1e-3
    again = plan(problem, "coupled", Budget(max_samples=800), seed=0)
    assert again.path == result.path  # seeded: the same task


def test_a_task_result_is_timed_step_by_step_and_replays(tmp_path: Path) -> None:
    out = tmp_path / "task.json"
    done = runner.invoke(
        app,
        [
            "plan",
            str(_task(tmp_path)),
            "--planner",
            "harmonious",
            "--max-samples",
            "800",
            "--quiet",
            "--out",
            str(out),
            "--html",
            str(tmp_path / "task.html"),
        ],
    )
    assert done.exit_code == 0, done.stderr
    result = json.loads(out.read_text())
    steps = result["steps"]
    durations = [s["trajectory"]["duration"] for s in steps]
    assert result["trajectory"]["duration"] == pytest.approx(sum(durations))
    times = np.asarray(result["trajectory"]["time"])
    assert np.all(np.diff(times) > 0)
    # at rest where the pick ends: the robot stops at its target
    junction = int(np.searchsorted(times, durations[0] - 1e-9))
    assert np.abs(result["trajectory"]["velocities"][junction]).max() < 1e-6
    assert "var hsplanCommands" in (tmp_path / "task.html").read_text()
    shown = runner.invoke(app, ["validate", "--json", str(_task(tmp_path))])
    assert [s["name"] for s in json.loads(shown.stdout)[0]["steps"]] == ["pick", "place"]


def test_a_step_that_cannot_be_reached_is_named(tmp_path: Path) -> None:
    far = {"position": [2.4, 1.9, 1.9], "orientation": {"rpy": [0.0, 0.0, 0.0]}}
    steps = [{"name": "pick", "goal": P1["goal"]}, {"name": "shelf", "goal": far}]
    path = _write(tmp_path, "p1_far", goal=None, task=steps)
    done = runner.invoke(app, ["validate", str(path)])
    assert done.exit_code == 2 and "task[1].goal" in done.stderr


# -- roadmaps ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def p1_run() -> tuple[Problem, Any, Any]:
    problem = load_problem(SCENES / "p1_table.yaml")
    planner = make_planner("coupled")
    result = plan(problem, planner, Budget(max_samples=400), seed=0)
    return problem, planner, result


def test_a_warm_start_uses_the_roadmap_and_its_verdicts(p1_run: tuple[Problem, Any, Any]) -> None:
    problem, _planner, cold = p1_run
    memory = cold._memory
    assert len(memory) == cold.counters.vertices and memory.valid.sum() > 0
    assert not (memory.fine & ~memory.valid).any()
    warm = plan(problem, make_planner("coupled"), Budget(max_samples=64), seed=3, roadmap=memory)
    assert warm.status is PlanStatus.SUCCESS
    assert warm.counters.recalled == len(memory)
    # The cold run's path is in the roadmap, checked: the warm one checks no more than that
    # path's neighbourhood, far fewer states than the cold run did.
    assert warm.counters.state_checks < cold.counters.state_checks / 4
    assert warm.raw_cost <= cold.raw_cost + 1e-9
    # Recalled unchecked edges weigh more until the first path (RECALL_INFLATION), but the
    # costs reported are the paths' own.
    raw = np.asarray(warm.raw_path.waypoints)
    assert warm.raw_cost == pytest.approx(path_length(raw, problem.weights, problem.wraps))
    for point in warm.cost_trace:
        assert point.cost >= warm.raw_cost - 1e-9


def test_roadmap_files_round_trip_and_guard_their_world(
    p1_run: tuple[Problem, Any, Any], tmp_path: Path
) -> None:
    problem, planner, result = p1_run
    file = save_roadmap(tmp_path / "p1.npz", result._memory, problem, planner).path
    loaded = load_roadmap(file, problem, planner)
    back = loaded.memory
    for name in ("states", "edges", "costs", "valid", "fine"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result._memory, name))
    assert loaded.refreshed.change.none and loaded.refreshed.suspect_vertices == 0
    # the same world with another target: used
    other = load_problem(_write(tmp_path, "p1_other", goal=PLACE))
    assert len(load_roadmap(file, other, planner).memory) == len(back)
    # a mostly different world, robot settings or engine settings: refused, saying which
    p3 = load_problem(SCENES / "p3_shelf.yaml")
    with pytest.raises(ConfigError, match=r"another environment: .* obstacles differ"):
        load_roadmap(file, p3, planner)
    with pytest.raises(ConfigError, match="the engine parameters"):
        load_roadmap(file, problem, make_planner("coupled", {"resolution": 0.02}))
    # damaged: refused
    data = file.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ConfigError, match="damaged or not a roadmap"):
        load_roadmap(tmp_path / "cut.npz", problem, planner)
    bad = dict(np.load(file))
    bad["edges"] = bad["edges"][:, ::-1].copy()
    np.savez(tmp_path / "bad.npz", **bad)
    with pytest.raises(ConfigError, match="lower first"):
        load_roadmap(tmp_path / "bad.npz", problem, planner)


def test_the_cli_saves_and_reuses_a_roadmap(tmp_path: Path) -> None:
    file = tmp_path / "flat.npz"
    args = ["plan", "p1_table", "--max-samples", "200", "--quiet", "--no-trajectory"]
    first = runner.invoke(app, [*args, "--roadmap", str(file), "--out", str(tmp_path / "a.json")])
    assert first.exit_code == 0, first.stderr and file.exists()
    second = runner.invoke(app, [*args, "--roadmap", str(file), "--out", str(tmp_path / "b.json")])
    assert second.exit_code == 0, second.stderr
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in "ab")
    assert a["counters"]["recalled"] == 0 and b["counters"]["recalled"] == a["counters"]["vertices"]
    refused = runner.invoke(
        app,
        [
            *args,
            "--planner",
            "decoupled",
            "--roadmap",
            str(file),
            "--out",
            str(tmp_path / "c.json"),
        ],
    )
    assert refused.exit_code == 2 and "cannot start from a roadmap" in refused.stderr
    (tmp_path / "junk.npz").write_bytes(b"not a roadmap")
    damaged = runner.invoke(app, [*args, "--roadmap", str(tmp_path / "junk.npz")])
    assert damaged.exit_code == 2 and "junk.npz" in damaged.stderr
    assert "Traceback" not in damaged.stderr
