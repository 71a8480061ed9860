"""Manipulation regions: the reachability map and its cache, inverse reachability, narrow
passages along the GVG, and `hsplan regions`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.robot import RobotConfig
from hsplan.config.scene import BoxObstacle
from hsplan.problem import Problem, load_problem
from hsplan.regions.grid import BaseGrid, target_in_base
from hsplan.regions.inverse import inverse_reachability
from hsplan.regions.models import sphere_models
from hsplan.regions.narrow import narrow_passage_cells
from hsplan.regions.reachability import (
    CacheError,
    CacheWarning,
    ReachabilityParams,
    build_map,
    cache_path,
    load_or_build,
    read_map,
    robot_fingerprint,
)
from hsplan.regions.regions import NARROW, REACHABLE, compute_regions, load_regions, save_regions
from hsplan.robot.ik import pose_error, solve_ik
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.shapes import build_shape

from .conftest import SCENES

SMALL = ReachabilityParams(samples=4000)
runner = CliRunner()


@pytest.fixture(scope="module")
def reach(pr2: RobotModel):  # type: ignore[no-untyped-def]
    return load_or_build(pr2)[0]


@pytest.fixture(scope="module")
def problems(pr2: RobotModel) -> dict[str, Problem]:
    return {
        name: load_problem(SCENES / f"{name}.yaml", robot=pr2)
        for name in ("p1_table", "p3_shelf", "p6_narrow_passage")
    }


def test_cache_round_trip_and_corruption(pr2: RobotModel, tmp_path: Path) -> None:
    built, path, fresh = load_or_build(pr2, SMALL, tmp_path)
    assert fresh and path.is_file()
    again, path2, fresh2 = load_or_build(pr2, SMALL, tmp_path)
    assert not fresh2 and path2 == path
    assert np.array_equal(again.keys, built.keys) and np.array_equal(again.counts, built.counts)
    assert np.allclose(again.seeds, built.seeds)
    path.write_bytes(b"not an npz file")
    with pytest.warns(CacheWarning, match="is damaged"):
        assert read_map(path, built.fingerprint) is None
    with pytest.warns(CacheWarning, match="rebuilding it"):
        rebuilt, _, fresh3 = load_or_build(pr2, SMALL, tmp_path)
    assert fresh3 and np.array_equal(rebuilt.keys, built.keys), "a corrupt cache must be rebuilt"


def test_cache_invalidated_by_robot_or_parameter_change(pr2: RobotModel, tmp_path: Path) -> None:
    data = pr2.config.model_dump()
    data["locked_joints"] = {**data["locked_joints"], "torso_lift_joint": 0.2}
    taller = RobotModel(RobotConfig.model_validate(data), pr2.config_path)
    assert robot_fingerprint(taller, SMALL) != robot_fingerprint(pr2, SMALL)
    assert cache_path(taller, SMALL, tmp_path) != cache_path(pr2, SMALL, tmp_path)
    other = ReachabilityParams(samples=4000, position_resolution=0.1)
    assert robot_fingerprint(pr2, other) != robot_fingerprint(pr2, SMALL)
    _built, path, _ = load_or_build(pr2, SMALL, tmp_path)
    # A file whose header does not match what is asked for is stale, never used.
    stale = cache_path(taller, SMALL, tmp_path)
    stale.write_bytes(path.read_bytes())
    assert read_map(stale, robot_fingerprint(taller, SMALL)) is None


def test_unwritable_cache(pr2: RobotModel, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(CacheError, match="not writable"):
        load_or_build(pr2, SMALL, blocker / "cache")


def test_map_voxels_hold_their_seeds(pr2: RobotModel) -> None:
    small = build_map(pr2, SMALL)
    qs = np.column_stack([np.zeros((len(small.seeds), 3)), small.seeds])
    scores, rows = small.lookup(pr2.ee_poses(qs))
    assert np.all(scores > 0)
    assert np.array_equal(rows, np.arange(len(small.keys))), "each seed lies in its own voxel"


def test_reachability_cells_surround_the_target(problems: dict[str, Problem], reach) -> None:  # type: ignore[no-untyped-def]
    for name in ("p1_table", "p3_shelf"):
        problem = problems[name]
        regions = compute_regions(problem.region_inputs(), reach)
        grid = regions.grid
        cells = np.argwhere((regions.labels & REACHABLE) > 0)
        assert len(cells) > 20, f"{name}: too few reachability cells"
        centers = grid.centers()[cells[:, 0], cells[:, 1], cells[:, 2]]
        dist = np.hypot(*(centers[:, :2] - problem.goal_pose[:2, 3]).T)
        assert dist.max() <= problem.checker.reach_radius + 0.2, (
            f"{name}: a cell beyond arm's reach"
        )
        assert dist.min() < 0.9, f"{name}: no cell near the target"
        # No reachability cell puts the armless robot into an obstacle.
        assert not regions.inverse.base_blocked[cells[:, 0], cells[:, 1], cells[:, 2]].any()
        blocked = regions.inverse.base_blocked
        assert blocked.any(), f"{name}: obstacles should block some candidate cells"


def test_inverse_reachability_draws_reach_the_target(problems: dict[str, Problem], reach) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(0)
    for name in ("p1_table", "p3_shelf"):
        problem = problems[name]
        grid = BaseGrid.cover(problem.scene.workspace.x, problem.scene.workspace.y, 0.1, np.pi / 6)
        inverse = inverse_reachability(reach, grid, problem.goal_pose, rng=rng)
        bases = inverse.draw(rng, 40)
        reached = 0
        for base in bases:
            _, row = reach.lookup(target_in_base(base[None], problem.goal_pose))
            seed = reach.seeds[row[0]] if row[0] >= 0 else None
            result = solve_ik(
                problem.robot, base, problem.goal_pose, rng, seed_arm=seed, attempts=2
            )
            pos, rot = pose_error(problem.robot.ee_pose(result.configuration), problem.goal_pose)
            reached += pos <= 1e-3 and rot <= 1e-2
        assert reached >= 0.3 * len(bases), (
            f"{name}: only {reached}/{len(bases)} draws reach the target"
        )


def test_narrow_passage_of_p6(problems: dict[str, Problem], reach) -> None:  # type: ignore[no-untyped-def]
    problem = problems["p6_narrow_passage"]
    regions = compute_regions(problem.region_inputs(), reach)
    grid = regions.grid
    narrow = ((regions.labels & NARROW) > 0).any(axis=2)
    xs = grid.x0 + grid.resolution * (np.arange(grid.nx) + 0.5)
    ys = grid.y0 + grid.resolution * (np.arange(grid.ny) + 0.5)
    # The corridor runs along y = 0 from x = -1.4 to 0.5 (see the scene file).
    inside = (xs > -1.2) & (xs < 0.3)
    corridor = narrow[np.ix_(inside, np.abs(ys) < 0.2)]
    assert corridor.any(axis=1).mean() > 0.8, "narrow-passage cells must line the corridor"
    assert regions.timings["total"] < 5.0


@pytest.mark.parametrize("name", ["p1_table", "p6_narrow_passage"])
def test_no_narrow_passage_on_open_floor(problems: dict[str, Problem], reach, name: str) -> None:  # type: ignore[no-untyped-def]
    problem = problems[name]
    regions = compute_regions(problem.region_inputs(), reach)
    grid = regions.grid
    cells = np.argwhere(((regions.labels & NARROW) > 0).any(axis=2))
    assert len(cells), f"{name}: expected narrow-passage cells near obstacles"
    xy = np.array([grid.x0, grid.y0]) + grid.resolution * (cells + 0.5)
    # Distance to the nearest obstacle over the robot's height.
    heights = np.linspace(0.0, 1.5, 7)
    points = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in heights])
    nearest = (
        problem.checker.field.distances(points).min(axis=1).reshape(len(heights), -1).min(axis=0)
    )
    _s_b, s_m = sphere_models(problem.checker, problem.predefined)
    arm_reach = float((np.hypot(s_m.centers[:, 0], s_m.centers[:, 1]) + s_m.radii).max())
    assert nearest.max() <= arm_reach + grid.resolution, (
        f"{name}: a narrow-passage cell on open floor"
    )


def test_synthetic_doorway(pr2: RobotModel) -> None:
    wall = [
        BoxObstacle(name="left", type="box", size=(0.2, 1.6, 1.5), position=(0.0, -1.2, 0.75)),
        BoxObstacle(name="right", type="box", size=(0.2, 1.6, 1.5), position=(0.0, 1.2, 0.75)),
    ]
    checker = CollisionChecker(pr2, [build_shape(o) for o in wall])
    s_b, s_m = sphere_models(checker, pr2.posture("side"))
    grid = BaseGrid.cover((-2.0, 2.0), (-2.0, 2.0), 0.1, np.pi / 6)
    # GVG points through the 0.8 m doorway at x = 0, and on open floor at x = -1.5.
    door = np.column_stack([np.zeros(5), np.linspace(-0.1, 0.1, 5)])
    open_floor = np.column_stack([np.full(5, -1.5), np.linspace(-0.1, 0.1, 5)])
    marked = narrow_passage_cells(
        checker, grid, np.vstack([door, open_floor]), s_b, s_m, np.random.default_rng(0)
    )
    door_cells = grid.cell_of(np.column_stack([door, np.zeros(5)]))
    open_cells = grid.cell_of(np.column_stack([open_floor, np.zeros(5)]))
    assert marked[door_cells[:, 0], door_cells[:, 1]].any(), "the doorway must be a narrow passage"
    assert not marked[open_cells[:, 0], open_cells[:, 1]].any()


def test_regions_file_round_trip(problems: dict[str, Problem], reach, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    regions = compute_regions(problems["p1_table"].region_inputs(), reach)
    path = save_regions(regions, tmp_path / "r.npz")
    again = load_regions(path)
    assert np.array_equal(again.labels, regions.labels)
    assert again.grid == regions.grid
    assert len(again.gvg_edges) == len(regions.gvg_edges)
    (tmp_path / "bad.npz").write_text("nope")
    with pytest.raises(Exception, match="not a readable hsplan regions file"):
        load_regions(tmp_path / "bad.npz")


def test_cli_regions_writes_files(tmp_path: Path) -> None:
    out, png = tmp_path / "p3.npz", tmp_path / "p3.png"
    result = runner.invoke(
        app,
        ["regions", str(SCENES / "p3_shelf.yaml"), "--out", str(out), "--plot", str(png), "--json"],
    )
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["reachability_cells"] > 0
    assert json.loads(out.with_suffix(".json").read_text())["scene"] == "p3_shelf"
    assert load_regions(out).scene == "p3_shelf"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["precompute"], "needs --robot NAME; valid choices: pr2_right_arm"),
        (["precompute", "--robot", "pr3"], "unknown robot 'pr3'; valid choices: pr2_right_arm"),
        (
            ["precompute", "--robot", "pr2_right_arm", "--cache", "/proc/hsplan-nope"],
            "is not writable",
        ),
        (["absent.yaml"], "scene file absent.yaml not found"),
    ],
)
def test_cli_regions_bad_input(args: list[str], message: str) -> None:
    result = runner.invoke(app, ["regions", *args])
    assert result.exit_code == 2
    assert message in result.stderr


def test_cli_regions_target_outside_workspace(tmp_path: Path) -> None:
    scene = tmp_path / "far.yaml"
    scene.write_text(
        (SCENES / "p1_table.yaml")
        .read_text()
        .replace("position: [1.67, 0.0, 0.80]", "position: [9.0, 0.0, 0.80]")
    )
    result = runner.invoke(app, ["regions", str(scene)])
    assert result.exit_code == 2
    assert "lies outside the workspace" in result.stderr


def _reference_collides(model, checker: CollisionChecker, poses: np.ndarray, shrink: float):  # type: ignore[no-untyped-def]
    """Every fine sphere against every obstacle with the shape field: the model's answer."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x, y, z = model.centers[:, 0], model.centers[:, 1], model.centers[:, 2]
    world = np.stack(
        [
            poses[:, 0, None] + c[:, None] * x - s[:, None] * y,
            poses[:, 1, None] + s[:, None] * x + c[:, None] * y,
            np.broadcast_to(z, (len(poses), len(z))),
        ],
        axis=-1,
    )
    gap = checker.field.distances(world)  # (N, spheres, obstacles)
    return (gap <= np.maximum(model.radii - shrink, 0.0)[None, :, None]).any(axis=(1, 2))


@pytest.mark.parametrize("name", ["p1_table", "p3_shelf", "p6_narrow_passage"])
def test_sphere_model_kernel_matches_every_sphere(problems: dict[str, Problem], name: str) -> None:
    problem = problems[name]
    s_b, s_m = sphere_models(problem.checker, problem.predefined)
    rng = np.random.default_rng(3)
    ws = problem.scene.workspace
    n = 1000  # the reference's dense distances take ~10 ms a pose
    poses = np.column_stack(
        [rng.uniform(*ws.x, n), rng.uniform(*ws.y, n), rng.uniform(-np.pi, np.pi, n)]
    )
    for model, shrink in ((s_m, 0.0), (s_b, 0.0), (s_b, 0.04)):
        got = model.collides(problem.checker, poses, shrink=shrink)
        expected = _reference_collides(model, problem.checker, poses, shrink)
        assert got.any() and not got.all(), "the test poses must include both answers"
        np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("name", ["p1_table", "p3_shelf"])
def test_lookup_of_a_target_matches_the_full_transform(
    problems: dict[str, Problem],
    reach,  # type: ignore[no-untyped-def]
    name: str,
) -> None:
    target = problems[name].goal_pose
    rng = np.random.default_rng(5)
    n = 50_000
    bases = np.column_stack(
        [
            target[0, 3] + rng.uniform(-1.5, 1.5, n),
            target[1, 3] + rng.uniform(-1.5, 1.5, n),
            rng.uniform(-np.pi, np.pi, n),
        ]
    )
    scores, rows = reach.lookup_target(bases, target)
    expected_scores, expected_rows = reach.lookup(target_in_base(bases, target))
    assert (expected_scores > 0).sum() > 200
    np.testing.assert_array_equal(scores, expected_scores)
    np.testing.assert_array_equal(rows, expected_rows)


def test_base_collision_cells_match_an_exhaustive_check(
    problems: dict[str, Problem],
    reach,  # type: ignore[no-untyped-def]
) -> None:
    import coal

    from hsplan.regions.regions import base_free_cells

    problem = problems["p6_narrow_passage"]
    checker = problem.checker
    grid = BaseGrid.cover(problem.scene.workspace.x, problem.scene.workspace.y, 0.1, np.pi / 6)
    rng = np.random.default_rng(2)
    cells = np.column_stack([rng.integers(0, n, 600) for n in (grid.nx, grid.ny, grid.nt)])
    free = base_free_cells(problem.robot, problem.checker, grid, cells, reach.covers())
    # Exhaustive: every body rigid with the base against every obstacle, by coal directly.
    gm, gd = checker.geom_model, checker.geom_data
    rigid = [k for k, g in enumerate(gm.geometryObjects) if g.parentJoint <= 1]
    request = coal.CollisionRequest()
    arm = np.clip(0.0, problem.robot.arm_lower, problem.robot.arm_upper)
    centers = grid.centers()[cells[:, 0], cells[:, 1], cells[:, 2]]
    expected = []
    for base in centers:
        checker.place(np.concatenate([base, arm]))
        hit = False
        for k in rigid:
            for shape in checker.shapes:
                pose = coal.Transform3s(shape.pose[:3, :3], shape.pose[:3, 3])
                result = coal.CollisionResult()
                body = gm.geometryObjects[k].geometry
                hit = hit or coal.collide(body, gd.oMg[k], shape.geometry, pose, request, result)
        expected.append(not hit)
    assert not all(expected) and any(expected)
    np.testing.assert_array_equal(free, expected)
