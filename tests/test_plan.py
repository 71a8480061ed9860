"""`hsplan plan` end to end, and the path guarantees of every registered planner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.scene import Scene
from hsplan.planning import Budget, PlanStatus, SimplifyOptions, plan, planner_names
from hsplan.planning.engine.lazyprm import VERIFY_FACTOR
from hsplan.planning.verify import first_invalid_segment
from hsplan.problem import Problem, load_problem
from hsplan.robot.ik import pose_error
from hsplan.robot.metric import path_length

from .conftest import SCENES

runner = CliRunner()
P1 = SCENES / "p1_table.yaml"


@pytest.fixture(scope="module")
def p1(pr2) -> Problem:  # type: ignore[no-untyped-def]
    return load_problem(P1, robot=pr2)


@pytest.mark.parametrize("planner", planner_names())
def test_planner_path_properties(p1: Problem, planner: str) -> None:
    # OMPL's peers: to their first solution (FMT needs ~3,200 queries, RRT* ~300 per second).
    peer = planner.startswith("ompl:")
    budget = Budget(max_samples=20000, time=60, first=True) if peer else Budget(max_samples=3000)
    # hsplan's simplifier on a round budget (deterministic); OMPL's takes a time.
    simplify = SimplifyOptions(time=0.3) if peer else SimplifyOptions(time=None, rounds=30)
    result = plan(p1, planner, budget, seed=1, simplify=simplify)
    assert result.status is PlanStatus.SUCCESS, f"{planner}: {result.status} {result.message}"
    assert result.path is not None
    path = np.asarray(result.path.waypoints)
    assert result.path.joint_names == p1.robot.joint_names
    assert np.allclose(path[0], p1.start), f"{planner}: path does not begin at the start"
    pos, rot = pose_error(p1.robot.ee_pose(path[-1]), p1.goal_pose)
    assert pos <= 1e-3 and rot <= 1e-2, f"{planner}: path does not end at the target pose"
    fine = 0.01 / (2 * VERIFY_FACTOR)
    assert first_invalid_segment(p1, path, fine) is None, f"{planner}: path collides at {fine}"
    assert all(p1.in_bounds(q) for q in path), f"{planner}: path leaves the bounds"
    costs = [point.cost for point in result.cost_trace]
    assert costs == sorted(costs, reverse=True), f"{planner}: cost trace increases"
    assert result.raw_cost == pytest.approx(costs[-1])
    assert result.final_cost == pytest.approx(path_length(path, p1.weights, p1.wraps))
    # Simplification never lengthens the path and never moves its ends; the raw path is kept.
    assert result.raw_path is not None
    raw = np.asarray(result.raw_path.waypoints)
    assert result.raw_cost == pytest.approx(path_length(raw, p1.weights, p1.wraps))
    assert result.final_cost <= result.raw_cost + 1e-9, f"{planner}: simplified path is longer"
    assert np.array_equal(path[0], raw[0]) and np.array_equal(path[-1], raw[-1]), planner
    assert first_invalid_segment(p1, raw, fine) is None, f"{planner}: raw path collides"
    if result.stages is None:
        assert result.initial_solution_time == pytest.approx(result.cost_trace[0].time)
    else:  # staged: the sum of the stages' times to their first paths (the --first wait)
        assert result.initial_solution_time is not None
        assert result.initial_solution_time <= result.cost_trace[0].time + 1e-9


def _plan(tmp_path: Path, *args: str) -> tuple[int, dict, str]:  # type: ignore[type-arg]
    out = tmp_path / "result.json"
    result = runner.invoke(app, ["plan", str(P1), "--out", str(out), *args])
    data = json.loads(out.read_text()) if out.exists() else {}
    return result.exit_code, data, result.stderr


def test_plan_writes_json_and_is_deterministic(tmp_path: Path) -> None:
    code, first, err = _plan(tmp_path, "--max-samples", "1500", "--seed", "3")
    assert code == 0, err
    assert first["status"] == "SUCCESS" and first["scene"] == "p1_table" and first["seed"] == 3
    assert first["path"]["joint_names"][:3] == ["base_x", "base_y", "base_theta"]
    assert first["counters"]["samples"] == 1500
    assert first["verification_resolution"] == pytest.approx(0.01 / VERIFY_FACTOR)
    code, second, _ = _plan(tmp_path, "--max-samples", "1500", "--seed", "3")
    assert json.dumps(second["path"]) == json.dumps(first["path"]), "same seed, different path"
    assert second["final_cost"] == first["final_cost"]


def test_plan_json_stdout_and_plot(tmp_path: Path) -> None:
    png = tmp_path / "plot.png"
    code, data, err = _plan(tmp_path, "--max-samples", "800", "--json", "--plot", str(png))
    assert code in (0, 1), err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert data["planner"] == "coupled"


def test_plot_legend_shows_markers_at_the_text_size(
    p1: Problem, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The legend's markers stand beside their text (they were drawn 4 times their plot
    size, over it), for both plots: vertices by region, and the vertex density."""
    from matplotlib.lines import Line2D

    import hsplan.figures

    figures = []
    monkeypatch.setattr(hsplan.figures, "_save_png", lambda fig, path: figures.append(fig))
    for planner in ("harmonious", "coupled"):
        result = plan(p1, planner, Budget(max_samples=300), seed=0)
        hsplan.figures.plot_plan(p1, result, tmp_path / f"{planner}.png")
    for planner, figure in zip(("harmonious", "coupled"), figures, strict=True):
        legend = figure.axes[0].get_legend()
        texts = [t.get_text() for t in legend.get_texts()]
        assert {"start", "goal base", "target end effector"} <= set(texts), planner
        assert ("R_m vertices" in texts) == (planner == "harmonious"), texts
        size = legend.prop.get_size_in_points()
        markers = [h for h in legend.legend_handles if isinstance(h, Line2D) and h.get_marker()]
        assert markers and legend.markerscale == 1, planner
        for handle in markers:
            if handle.get_marker() not in ("None", ""):
                assert handle.get_markersize() <= 1.25 * size, (planner, handle.get_label())


def test_plan_times_out_with_exit_1(tmp_path: Path) -> None:
    code, data, _ = _plan(tmp_path, "--max-samples", "1")
    assert code == 1
    assert data["status"] == "TIMED_OUT" and data["path"] is None


def test_plan_start_in_collision_exit_2_with_status(tmp_path: Path) -> None:
    scene = tmp_path / "bad.yaml"
    scene.write_text(P1.read_text().replace("base: [-1.8, -1.0, 0.0]", "base: [1.9, 0.0, 0.0]"))
    out = tmp_path / "bad.json"
    result = runner.invoke(app, ["plan", str(scene), "--out", str(out)])
    assert result.exit_code == 2
    assert "start configuration collides" in result.stderr
    assert json.loads(out.read_text())["status"] == "INVALID_START"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--planner", "nope"], "unknown planner 'nope'; valid choices: coupled"),
        (
            ["--set", "bogus=1"],
            "unknown coupled planner parameter 'bogus'; valid choices: batch, floor_filter, goals, informed, k_rrg, max_edge, max_goals, resolution, rho_goal, search",
        ),
        (["--set", "resolution=-1"], "resolution: Input should be greater than or equal to 0.0001"),
        (["--set", "resolution"], "--set expects KEY=VALUE"),
        (["--time", "-3"], "Invalid value for '--time'"),
        (["--max-samples", "0"], "Invalid value for '--max-samples'"),
    ],
)
def test_plan_refuses_bad_flags(tmp_path: Path, args: list[str], message: str) -> None:
    result = runner.invoke(app, ["plan", str(P1), "--out", str(tmp_path / "r.json"), *args])
    assert result.exit_code == 2, result.stderr
    assert message in result.stderr
    assert not (tmp_path / "r.json").exists()


def test_planners_lists_parameters() -> None:
    result = runner.invoke(app, ["planners", "--json"])
    assert result.exit_code == 0
    rows = {row["name"]: row for row in json.loads(result.stdout)}
    assert set(rows) == set(planner_names())
    assert rows["coupled"]["parameters"]["resolution"]["value"] == 0.01


def _content(scene: Scene) -> str:
    """A scene's content digest as results record it (its default-valued new fields left
    out: :meth:`Scene.digest_exclude`)."""
    from hsplan.config.base import content_digest

    return content_digest(scene, exclude=scene.digest_exclude())


def test_a_result_names_what_was_planned(tmp_path: Path) -> None:
    """Scene and robot files and content digests, for replaying a result later: the digest
    ignores comments and layout and changes with any value."""
    from hsplan.config.base import content_digest
    from hsplan.config.loading import load_robot_config, load_scene
    from hsplan.robot.model import RobotModel

    scene = tmp_path / "scene.yaml"
    scene.write_text((P1).read_text())
    out = tmp_path / "r.json"
    result = runner.invoke(
        app, ["plan", str(scene), "--max-samples", "300", "--first", "--out", str(out)]
    )
    assert result.exit_code == 0, result.stderr
    data = json.loads(out.read_text())
    assert data["scene_file"] == str(scene.resolve())
    assert data["scene_sha256"] == _content(load_scene(scene))
    config, config_path = load_robot_config("pr2_right_arm")
    assert data["robot_file"] == str(config_path.resolve())
    robot = RobotModel(config, config_path)
    assert data["robot_sha256"] == robot.digest()
    # The robot's digest covers its config, URDF and SRDF.
    assert robot.srdf_path is not None
    # (A holonomic base's drive is left out: configs digest as before drives existed.)
    files = [robot.urdf_path, robot.srdf_path]
    assert robot.digest() == content_digest(config, files, config.digest_exclude)
    assert robot.digest() != content_digest(config, exclude=config.digest_exclude)
    scene.write_text("# a comment\n" + scene.read_text())
    assert _content(load_scene(scene)) == data["scene_sha256"]
    scene.write_text(
        scene.read_text().replace("position: [1.9, 0.0, 0.7]", "position: [1.8, 0.0, 0.7]")
    )
    assert _content(load_scene(scene)) != data["scene_sha256"]
