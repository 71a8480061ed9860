"""A roadmap used again after the building changed (issue 37, :mod:`hsplan.planning.changes`):
what it keeps is free in the new world, a path through where a new obstacle stands is never
returned, and a mostly different world is refused."""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.errors import ConfigError
from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.changes import (
    _edges_near_boxes,
    _point_box_distance,
    _segment_box_distance,
    _segments_near_boxes,
    new_boxes,
    refresh,
    settle,
    shape_box,
)
from hsplan.planning.engine.edges import VALID, check_edges
from hsplan.planning.registry import make_planner
from hsplan.planning.roadmaps import (
    check_ahead,
    guard,
    load_roadmap,
    read_roadmap,
    roadmap_info,
    save_roadmap,
)
from hsplan.problem import Problem, load_problem
from hsplan.robot.metric import edge_points

from .conftest import SCENES

runner = CliRunner()
P2 = yaml.safe_load((SCENES / "p2_table_obstacles.yaml").read_text())


def _scene(tmp_path: Path, name: str, obstacles: list[dict[str, Any]]) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({**P2, "name": name, "obstacles": obstacles}, sort_keys=False))
    return path


def _collides_along(problem: Problem, waypoints: np.ndarray, resolution: float) -> int:
    """States every ``resolution`` along ``waypoints`` that the problem's checker refuses."""
    states = np.concatenate(
        [
            edge_points(a, b, resolution, problem.weights, problem.wraps)
            for a, b in itertools.pairwise(waypoints)
        ]
    )
    return int((~problem.checker.are_free(states)).sum())


@pytest.fixture(scope="module")
def first(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A roadmap of problem 2, saved; and a world where a parcel stands on its path, the
    drum moved and crate_south taken away."""
    folder = tmp_path_factory.mktemp("changes")
    problem = load_problem(SCENES / "p2_table_obstacles.yaml")
    planner = make_planner("coupled")
    result = plan(problem, planner, Budget(max_samples=600), seed=0, simplify=None)
    assert result.status is PlanStatus.SUCCESS
    # One chunk of edges checked ahead (whatever the time): checked edges to keep or uncheck.
    memory, _ = check_ahead(result._memory, problem, planner, 1e-9, [problem.start])
    file = save_roadmap(folder / "p2.npz", memory, problem, planner).path
    path = np.asarray(result.raw_path.waypoints)
    # A parcel on the path, where the base passes far from the start and the goal.
    ends = np.stack([path[0, :2], path[-1, :2]])
    far = np.linalg.norm(path[:, None, :2] - ends[None], axis=2).min(axis=1)
    x, y = path[int(np.argmax(far)), :2]
    obstacles = [o for o in P2["obstacles"] if o["name"] != "crate_south"]
    obstacles = [
        {**o, "position": [-0.4, -0.9, 0.4]} if o["name"] == "drum" else o for o in obstacles
    ]
    parcel = {
        "name": "parcel",
        "type": "box",
        "size": [0.3, 0.3, 0.6],
        "position": [float(x), float(y), 0.3],
    }
    changed = load_problem(_scene(folder, "p2_changed", [*obstacles, parcel]))
    return {
        "problem": problem,
        "planner": planner,
        "result": result,
        "file": file,
        "changed": changed,
        "folder": folder,
    }


def test_distances_to_boxes_are_exact() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-3, 3, (300, 2)), rng.uniform(-3, 3, (300, 2))
    lo, hi = np.array([[0.0, 0.0], [1.0, -2.0]]), np.array([[1.0, 0.5], [1.2, 2.0]])
    found = _segment_box_distance(a, b, lo, hi)
    t = np.linspace(0.0, 1.0, 4001)
    for i in range(0, 300, 7):
        points = a[i] + t[:, None] * (b[i] - a[i])
        brute = _point_box_distance(points, lo, hi).min(axis=0)
        np.testing.assert_allclose(found[i], brute, atol=2e-3)
        assert (found[i] <= brute + 1e-9).all()  # never more than the true distance
    # The compiled test agrees with the reference at every reach.
    # As edges between rows of one point array (the refresh's form, boxes tested first).
    points = np.concatenate([a, b])
    low, high = np.arange(300), np.arange(300, 600)
    for reach in (0.0, 0.3, 1.0, 2.5):
        near = (found <= reach).any(axis=1)
        np.testing.assert_array_equal(_segments_near_boxes(a, b, lo, hi, reach), near)
        np.testing.assert_array_equal(_edges_near_boxes(points, low, high, lo, hi, reach), near)


def test_shape_boxes_hold_their_shapes() -> None:
    problem = load_problem(SCENES / "p2_table_obstacles.yaml")
    for shape in problem.checker.shapes:
        box = shape_box(shape)
        assert (box[0] <= shape.pose[:3, 3] + 1e-12).all()
        assert (shape.pose[:3, 3] <= box[1] + 1e-12).all()
    drum = next(s for s in problem.checker.shapes if s.name == "drum")
    np.testing.assert_allclose(shape_box(drum), [[-0.7, -0.9, 0.0], [-0.1, -0.3, 0.8]], atol=1e-9)


def test_the_old_path_crosses_the_parcel(first: dict[str, Any]) -> None:
    path = np.asarray(first["result"].raw_path.waypoints)
    assert _collides_along(first["changed"], path, 0.01) > 0
    assert _collides_along(first["problem"], path, 0.01) == 0


def test_what_a_refreshed_roadmap_keeps_is_free_in_the_new_world(first: dict[str, Any]) -> None:
    changed, planner = first["changed"], first["planner"]
    loaded = load_roadmap(first["file"], changed, planner)
    report, memory = loaded.refreshed, loaded.memory
    assert report.change.added == ("parcel",)
    assert report.change.moved == ("drum",) and report.change.removed == ("crate_south",)
    # The vertices whose coarse spheres touch the parcel or the drum where it stands now are
    # dropped (all that collide among them); every vertex kept is free in the new world.
    assert 0 < report.dropped_vertices < report.near_vertices < report.vertices
    assert len(memory) == report.vertices - report.dropped_vertices and memory.suspect is None
    assert report.suspect_vertices == 0 and report.dropped_edges > 0
    assert changed.checker.are_free(memory.states).all()
    # Without the shapes of each obstacle (a problem built by hand) the near vertices are
    # suspect instead, and some collide; no checked edge ends at a suspect one.
    _header, stored = read_roadmap(first["file"])
    change, boxes = report.change, new_boxes(report.change, guard(changed, planner)["world"])
    unknown, by_box = refresh(stored, changed.checker, change, boxes, "test")
    suspect = unknown.suspect
    assert by_box.suspect_vertices == by_box.near_vertices == report.near_vertices
    assert changed.checker.are_free(unknown.states[~suspect]).all()
    assert not changed.checker.are_free(unknown.states[suspect]).all()
    assert not suspect[unknown.edges[unknown.valid]].any()
    # Every edge kept as checked is free at the edge resolution, and confirmed ones at the
    # verification resolution too.
    for flags, resolution in ((memory.valid, 0.01), (memory.fine, 0.0025)):
        ids = np.flatnonzero(flags)
        assert len(ids)
        verdicts = check_edges(
            changed.checker.are_free,
            memory.states[memory.edges[ids, 0]],
            memory.states[memory.edges[ids, 1]],
            resolution,
            changed.weights,
            changed.wraps,
        ).verdicts
        assert (verdicts == VALID).all()
    # Settled before a save: the colliding suspects dropped with their edges, the rest kept.
    settled, dropped, dropped_edges = settle(unknown, changed.checker)
    assert dropped > 0 and dropped_edges > 0 and settled.suspect is None
    assert len(settled) == len(unknown) - dropped
    assert changed.checker.are_free(settled.states).all()
    # Edges near the parcel that were checked are unchecked again, and some stayed checked.
    assert report.unchecked_again > 0 and report.kept_checked > 0


def test_a_warm_start_in_the_changed_world_avoids_the_parcel(
    first: dict[str, Any], tmp_path: Path
) -> None:
    changed, planner = first["changed"], first["planner"]
    memory = load_roadmap(first["file"], changed, planner).memory
    warm = plan(changed, planner, Budget(max_samples=200), seed=1, roadmap=memory)
    assert warm.status is PlanStatus.SUCCESS
    assert warm.counters.recalled == len(memory)
    for path in (warm.raw_path, warm.path):
        assert _collides_along(changed, np.asarray(path.waypoints), 0.0025) == 0


def test_the_cli_says_what_changed_and_refuses_a_mostly_different_world(
    first: dict[str, Any], tmp_path: Path
) -> None:
    file = tmp_path / "p2.npz"
    file.write_bytes(first["file"].read_bytes())
    scene = first["folder"] / "p2_changed.yaml"
    args = ["plan", str(scene), "--max-samples", "100", "--no-trajectory", "--raw"]
    shown = runner.invoke(app, [*args, "--roadmap", str(file), "--out", str(tmp_path / "a.json")])
    assert shown.exit_code == 0, shown.stderr
    assert "the world changed (added parcel, moved drum, removed crate_south)" in shown.stdout
    record = json.loads((tmp_path / "a.json").read_text())["roadmap"]
    assert record["recalled"] and record["added"] == ["parcel"] and record["saved_bytes"] > 0
    assert record["near_dropped"] > 0 and record["near_dropped_edges"] > 0
    # What was saved holds only vertices free in the changed world.
    saved = load_roadmap(file, first["changed"], first["planner"]).memory
    assert saved.suspect is None and first["changed"].checker.are_free(saved.states).all()
    # The file now holds the changed world: a second run there changes nothing.
    again = runner.invoke(
        app, [*args, "--roadmap", str(file), "--out", str(tmp_path / "b.json"), "--quiet"]
    )
    assert again.exit_code == 0, again.stderr
    assert json.loads((tmp_path / "b.json").read_text())["roadmap"]["added"] == []
    # Most obstacles different (problem 1's world has none of the crates): refused.
    p3 = runner.invoke(app, ["plan", "p3_shelf", "--max-samples", "10", "--roadmap", str(file)])
    assert p3.exit_code == 2 and "obstacles differ" in p3.stderr and str(file) in p3.stderr
    assert "Traceback" not in p3.stderr


def test_a_changed_workspace_and_a_crowded_change_are_refused(
    first: dict[str, Any], tmp_path: Path
) -> None:
    planner = first["planner"]
    wider = tmp_path / "wider.yaml"
    wider.write_text(
        yaml.safe_dump({**P2, "name": "wider", "workspace": {"x": [-2.5, 2.6], "y": [-2, 2]}})
    )
    with pytest.raises(ConfigError, match="the workspace differs"):
        load_roadmap(first["file"], load_problem(wider), planner)
    # One obstacle over the whole room: every vertex is near it.
    slab = {"name": "slab", "type": "box", "size": [5.0, 4.0, 0.01], "position": [0, 0, 1.9]}
    crowded = load_problem(_scene(tmp_path, "p2_slab", [*P2["obstacles"], slab]))
    with pytest.raises(ConfigError, match=r"near what changed .* mostly"):
        load_roadmap(first["file"], crowded, planner)


def test_roadmap_info(first: dict[str, Any]) -> None:
    info = roadmap_info(first["file"], first["changed"])
    assert info["vertices"] > 0 and info["checked"] + info["unchecked"] == info["edges"]
    assert set(info["guard"]["world"]["obstacles"]) == {o["name"] for o in P2["obstacles"]}
    assert info["changes"] == {"added": ["parcel"], "moved": ["drum"], "removed": ["crate_south"]}
    shown = runner.invoke(app, ["roadmap", "info", str(first["file"]), "--json"])
    assert shown.exit_code == 0 and json.loads(shown.stdout)["edges"] == info["edges"]
    text = runner.invoke(app, ["roadmap", "info", str(first["file"]), "--scene", "p3_shelf"])
    assert text.exit_code == 0 and "refused" in text.stdout and "drum" in text.stdout
    missing = runner.invoke(app, ["roadmap", "info", str(first["folder"] / "none.npz")])
    assert missing.exit_code == 2 and "none.npz" in missing.stderr


def test_a_step_after_a_place_takes_the_roadmap_refreshed_near_the_object() -> None:
    """A task's steps follow the same rules: the step after the place holds nothing, so it
    takes the roadmap of the last step that held nothing (the pick), refreshed near the cup
    where it now stands; the steps that hold the cup start cold."""
    from hsplan.planning.changes import shape_change
    from hsplan.planning.tasks import task_steps

    problem = load_problem(SCENES / "k2_kitchen_carry.yaml")
    problems = task_steps(problem)
    change, boxes, fresh = shape_change(
        list(problems[0].checker.shapes), list(problems[2].checker.shapes)
    )
    assert change.moved == ("cup",) and not change.added and not change.removed
    cup = next(s for s in problems[2].checker.shapes if s.name == "cup")
    assert len(boxes) == 1 and (boxes[0, 0] <= cup.pose[:3, 3]).all()
    assert [problems[2].checker.shapes[i].name for i in fresh] == ["cup"]
    assert (cup.pose[:3, 3] <= boxes[0, 1]).all()
    result = plan(problem, make_planner("coupled"), Budget(max_samples=2400), seed=0)
    assert result.status is PlanStatus.SUCCESS
    pick, carry, after = result.steps
    assert pick.counters.recalled == 0 and carry.counters.recalled == 0
    assert after.counters.recalled > 0
    world = result._step_problems[2]  # the cup where this run's carry step left it
    assert _collides_along(world, np.asarray(after.path.waypoints), 0.0025) == 0
