"""The six test problems of the paper (Section V, "Test problems") as scene files.

Every scene must load (valid start, reachable collision-free goal) and must mean what the
paper means: ground obstacles in the base's way (2, 4), a predefined posture that parks the
arm under the table (5), a corridor the base passes only after changing the arm's posture (6).
"""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
import yaml

from hsplan.config.scene import BoxObstacle, CylinderObstacle, Obstacle, Scene
from hsplan.errors import GoalUnreachableError
from hsplan.problem import Problem, build_problem
from hsplan.robot.metric import edge_points
from tests.scene_checks import (
    assert_start_and_goal_valid,
    footprint,
    hit_obstacles,
    pr2,
    scene_problem,
)

SCENES = Path(__file__).resolve().parents[1] / "scenes"
NAMES = (
    "p1_table",
    "p2_table_obstacles",
    "p3_shelf",
    "p4_shelf_obstacles",
    "p5_bad_posture",
    "p6_narrow_passage",
)
SEEDS = (0, 1, 2, 3, 4)
START_BASE = (-1.8, -1.0, 0.0)
ROOM = ((-2.5, 2.5), (-2.0, 2.0))
GROUND_OBSTACLES = {"crate_south", "drum", "crate_north"}
#: Base waypoints (x, y), heading 0, of a detour that must stay free with the arm tucked.
DETOURS = {
    "p2_table_obstacles": [(-1.8, -1.0), (-1.2, 1.3), (0.4, 1.3), (1.2, 0.0)],
    "p4_shelf_obstacles": [(-1.8, -1.0), (-0.6, -1.35), (0.9, -1.35), (1.3, 0.7)],
    "p5_bad_posture": [(-1.8, -1.0), (-1.2, 1.3), (0.4, 1.3), (1.2, 0.0)],
    "p6_narrow_passage": [(-1.8, -1.0), (-1.8, 0.0), (1.0, 0.0)],
}


def _obstacles(problem: Problem) -> dict[str, Obstacle]:
    return {o.name: o for o in problem.scene.obstacles}


def _with_arm(base: tuple[float, float, float], arm: np.ndarray) -> np.ndarray:
    return np.concatenate([np.asarray(base, dtype=float), arm])


def _route(problem: Problem, waypoints: list[tuple[float, float]], arm: np.ndarray) -> np.ndarray:
    qs = [_with_arm((x, y, 0.0), arm) for x, y in waypoints]
    return np.concatenate(
        [edge_points(a, b, 0.01, problem.weights, problem.wraps) for a, b in pairwise(qs)]
    )


# --- every scene -----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", NAMES)
def test_scene_loads_with_valid_start_and_goal(name: str, seed: int) -> None:
    problem = scene_problem(name, seed)
    assert_start_and_goal_valid(problem, name, seed)
    np.testing.assert_allclose(
        problem.start[:3], START_BASE, err_msg=f"{name}: start base is not (-1.8, -1.0, 0)"
    )


@pytest.mark.parametrize("name", NAMES)
def test_scene_is_the_paper_room(name: str) -> None:
    scene = scene_problem(name).scene
    assert (scene.workspace.x, scene.workspace.y) == ROOM, f"{name}: not the 5 m x 4 m room"
    assert scene.robot == "pr2_right_arm", f"{name}: robot is {scene.robot}"
    for obstacle in scene.obstacles:
        assert isinstance(obstacle, BoxObstacle | CylinderObstacle), (
            f"{name}: obstacle '{obstacle.name}' is neither a box nor a cylinder"
        )
        lower, upper = footprint(obstacle)
        inside = (
            ROOM[0][0] - 1e-9 <= lower[0]
            and upper[0] <= ROOM[0][1] + 1e-9
            and ROOM[1][0] - 1e-9 <= lower[1]
            and upper[1] <= ROOM[1][1] + 1e-9
            and lower[2] >= -1e-9
        )
        assert inside, f"{name}: obstacle '{obstacle.name}' ({lower}, {upper}) leaves the room"


@pytest.mark.parametrize("name", NAMES)
def test_obstacle_names_survive_collision_reports(name: str) -> None:
    # The checker's reports strip a trailing "_<digit>" from body names (pinocchio's geometry
    # suffix), so "table_leg_1" would be reported as "table_leg".
    for obstacle in scene_problem(name).scene.obstacles:
        head, _, tail = obstacle.name.rpartition("_")
        assert not (head and tail.isdigit()), f"{name}: obstacle name '{obstacle.name}'"


# --- how the scenes relate ------------------------------------------------------------------


def _table(scene: Scene) -> list[Obstacle]:
    return [o for o in scene.obstacles if o.name.startswith("table_") or o.name == "object"]


def test_table_scenes_share_problem_1_table_and_target() -> None:
    p1 = scene_problem("p1_table").scene
    assert len(_table(p1)) == 6, "p1_table: expected a table top, four legs and an object"
    for name in ("p2_table_obstacles", "p5_bad_posture", "p6_narrow_passage"):
        scene = scene_problem(name).scene
        assert _table(scene) == _table(p1), f"{name}: table or object differs from p1_table"
        assert scene.goal == p1.goal, f"{name}: target differs from p1_table"


def test_p5_is_p2_with_a_different_predefined_posture() -> None:
    p2, p5 = scene_problem("p2_table_obstacles").scene, scene_problem("p5_bad_posture").scene
    assert p5.obstacles == p2.obstacles, "p5_bad_posture: obstacles differ from p2"
    assert p5.goal == p2.goal and p5.start == p2.start, "p5_bad_posture: start/goal differ"
    assert p2.predefined_posture == "tucked", "p2_table_obstacles: q_pre is not tucked"
    assert p5.predefined_posture == "low_forward", "p5_bad_posture: q_pre is not low_forward"


def test_p4_is_p3_plus_ground_obstacles() -> None:
    p3, p4 = scene_problem("p3_shelf").scene, scene_problem("p4_shelf_obstacles").scene
    extra = {o.name for o in p4.obstacles} - {o.name for o in p3.obstacles}
    assert extra == GROUND_OBSTACLES, f"p4_shelf_obstacles: extra obstacles {extra}"
    assert [o for o in p4.obstacles if o.name not in extra] == list(p3.obstacles), (
        "p4_shelf_obstacles: the shelf differs from p3_shelf"
    )
    assert p4.goal == p3.goal, "p4_shelf_obstacles: target differs from p3_shelf"


# --- problems 3 and 4: the shelf ------------------------------------------------------------


@pytest.mark.parametrize("name", ["p3_shelf", "p4_shelf_obstacles"])
def test_shelf_matches_reference_and_target_is_inside(name: str) -> None:
    problem = scene_problem(name)
    obstacles = _obstacles(problem)
    boards = sorted(
        (o for o in problem.scene.obstacles if o.name.startswith("shelf_board")),
        key=lambda o: o.position[2],
    )
    assert len(boards) == 5, f"{name}: {len(boards)} shelf boards, expected 5"
    for board in boards:
        assert isinstance(board, BoxObstacle), f"{name}: {board.name} is not a box"
        np.testing.assert_allclose(board.size, (0.8, 0.28, 0.02), err_msg=f"{name}: {board.name}")
        np.testing.assert_allclose(board.position[:2], (2.0, 1.6), err_msg=f"{name}: {board.name}")
    heights = [b.position[2] for b in boards]
    np.testing.assert_allclose(heights, np.linspace(0.01, 1.33, 5), err_msg=f"{name}: heights")
    for wall in ("shelf_side_left", "shelf_side_right", "shelf_back"):
        assert wall in obstacles, f"{name}: no {wall}"

    target = problem.goal_pose
    np.testing.assert_allclose(target[:3, 3], (2.0, 1.6, 0.95), err_msg=f"{name}: grasp position")
    # Inside the compartment between the third and fourth boards, within the side walls.
    assert heights[2] + 0.01 < target[2, 3] < heights[3] - 0.01, f"{name}: target height"
    assert 1.6 < target[0, 3] < 2.4, f"{name}: target outside the side walls"
    # The tool frame's approach axis (x) points into the shelf (+y), towards the back wall.
    approach = target[:3, 0]
    assert approach @ (0.0, 1.0, 0.0) > 0.99, f"{name}: approach axis {approach} is not +y"
    for seed in SEEDS:
        goal = scene_problem(name, seed).goal
        assert goal[1] < 1.46, f"{name} seed {seed}: goal base {goal[:3]} inside the shelf"


def test_p3_reference_orientation_is_blocked_by_the_board_above() -> None:
    # REFERENCE.md's quaternion points the PR2 tool frame's approach axis straight down: fine
    # in the open, impossible 4 cm under the fourth board (hence the adjusted orientation).
    data = yaml.safe_load((SCENES / "p3_shelf.yaml").read_text())
    data["goal"]["orientation"] = {"quaternion": [0.5, -0.5, 0.5, 0.5]}
    scene = Scene.model_validate(data)
    with pytest.raises(GoalUnreachableError):
        build_problem(scene, seed=0, robot=pr2())
    open_room = scene.model_copy(update={"obstacles": []})
    problem = build_problem(open_room, seed=0, robot=pr2())
    approach = problem.goal_pose[:3, 0]
    assert approach @ (0.0, 0.0, -1.0) > 0.99, f"p3_shelf: reference approach axis {approach}"


# --- problems 2, 4, 5: ground obstacles in the base's way ----------------------------------


@pytest.mark.parametrize("name", ["p2_table_obstacles", "p4_shelf_obstacles", "p5_bad_posture"])
def test_ground_obstacles_block_the_straight_base_route(name: str) -> None:
    problem = scene_problem(name)
    obstacles = _obstacles(problem)
    assert set(obstacles) >= GROUND_OBSTACLES, f"{name}: missing ground obstacles"
    for ground in GROUND_OBSTACLES:
        lower, _ = footprint(obstacles[ground])
        assert abs(lower[2]) < 1e-9, f"{name}: {ground} does not stand on the floor"
    tucked = problem.robot.posture("tucked")
    for seed in SEEDS:
        goal = scene_problem(name, seed).goal
        line = edge_points(
            _with_arm(START_BASE, tucked),
            _with_arm(tuple(goal[:3]), tucked),
            0.02,
            problem.weights,
            problem.wraps,
        )
        hits = hit_obstacles(problem, line, GROUND_OBSTACLES)
        assert hits, (
            f"{name} seed {seed}: the straight base line to the goal base {goal[:3]} with the "
            "arm tucked touches no ground obstacle"
        )


@pytest.mark.parametrize("name", ["p2_table_obstacles", "p4_shelf_obstacles", "p5_bad_posture"])
def test_ground_obstacles_leave_a_way_through(name: str) -> None:
    problem = scene_problem(name)
    for arm_name in sorted({"tucked", problem.scene.predefined_posture}):
        route = _route(problem, DETOURS[name], problem.robot.posture(arm_name))
        free = problem.checker.are_free(route)
        assert free.all(), (
            f"{name}: the detour {DETOURS[name]} collides with the arm {arm_name} at "
            f"{route[~free][0][:3]}"
        )


# --- problem 5: the arm under the table ----------------------------------------------------

#: Base poses facing the table at its near edge (x = 1.6), next to the target (y = 0).
TABLE_EDGE = [(x, y, 0.0) for x in (1.2, 1.25, 1.3) for y in (-0.2, 0.0, 0.2)]


def test_p5_predefined_posture_puts_the_arm_under_the_table() -> None:
    problem = scene_problem("p5_bad_posture")
    robot, checker = problem.robot, problem.checker
    table = _obstacles(problem)["table_top"]
    lower, upper = footprint(table)
    tucked = robot.posture("tucked")
    wrist = next(j.pin_id for j in robot.arm_joints if j.name == "r_wrist_flex_joint")
    for base in TABLE_EDGE:
        q = _with_arm(base, problem.predefined)
        assert checker.is_free(q), f"p5_bad_posture: q_pre collides at the table edge {base}"
        assert checker.is_free(_with_arm(base, tucked)), (
            f"p5_bad_posture: the tucked robot collides at the table edge {base}"
        )
        # The gripper and the wrist are under the table top.
        points = [robot.ee_pose(q)[:3, 3], robot.joint_placements(q[None])[0, wrist, :3, 3]]
        for point in points:
            under = (
                lower[0] < point[0] < upper[0]
                and lower[1] < point[1] < upper[1]
                and point[2] < lower[2] - 0.05
            )
            assert under, f"p5_bad_posture: at {base} the arm point {point} is not under the table"
        # The arm cannot simply be raised into the basic posture: it is trapped under the table.
        motion = edge_points(q, _with_arm(base, tucked), 0.01, problem.weights, problem.wraps)
        hits = hit_obstacles(problem, motion, {"table_top"})
        assert hits == {"table_top"}, (
            f"p5_bad_posture: at {base} the arm moves from q_pre to tucked without touching "
            "the table top"
        )


# --- problem 6: the narrow passage ---------------------------------------------------------


def _corridor(problem: Problem) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x range, y range) of the free corridor between the two walls."""
    obstacles = _obstacles(problem)
    south_lo, south_hi = footprint(obstacles["wall_south"])
    north_lo, north_hi = footprint(obstacles["wall_north"])
    np.testing.assert_allclose(
        (south_lo[0], south_hi[0]), (north_lo[0], north_hi[0]), err_msg="p6: walls misaligned"
    )
    return (float(south_lo[0]), float(south_hi[0])), (float(south_hi[1]), float(north_lo[1]))


def test_p6_corridor_is_the_only_way_through() -> None:
    problem = scene_problem("p6_narrow_passage")
    obstacles = _obstacles(problem)
    (x0, x1), (y0, y1) = _corridor(problem)
    south_lo, _ = footprint(obstacles["wall_south"])
    _, north_hi = footprint(obstacles["wall_north"])
    assert south_lo[1] <= ROOM[1][0] + 1e-9 and north_hi[1] >= ROOM[1][1] - 1e-9, (
        "p6_narrow_passage: the walls do not reach the room's sides"
    )
    assert x1 - x0 >= 1.8, f"p6_narrow_passage: corridor only {x1 - x0} m long"
    for wall in ("wall_south", "wall_north"):
        assert footprint(obstacles[wall])[1][2] >= 1.45, f"p6_narrow_passage: {wall} too low"
    start, target = problem.start, problem.goal_pose[:3, 3]
    assert start[0] < x0 - 0.35 and target[0] > x1 + 0.35, (
        "p6_narrow_passage: the corridor is not between the start and the target"
    )
    for seed in SEEDS:
        goal = scene_problem("p6_narrow_passage", seed).goal
        assert goal[0] > x1, f"p6_narrow_passage seed {seed}: goal base {goal[:3]} not past it"
    assert 0.7 < y1 - y0 < 0.85, f"p6_narrow_passage: corridor {y1 - y0} m wide"


def test_p6_predefined_posture_cannot_pass_but_tucked_can() -> None:
    problem = scene_problem("p6_narrow_passage")
    checker = problem.checker
    (x0, x1), (y0, y1) = _corridor(problem)
    q_pre, tucked = problem.predefined, problem.robot.posture("tucked")
    assert problem.scene.predefined_posture == "side", "p6_narrow_passage: q_pre is not side"
    for base in ((1.3, -1.2, 0.0), (-1.8, -1.0, -0.5 * np.pi)):
        assert checker.is_free(_with_arm(base, q_pre)), (
            f"p6_narrow_passage: q_pre collides even in the open, at {base}"
        )
    # Along the middle of the corridor, more than 0.8 m from both ends: nearer an end, the
    # arm in q_pre can point out of the corridor and the base fits.
    assert x1 - x0 >= 1.8, f"p6_narrow_passage: corridor only {x1 - x0} m long"
    xs = np.linspace(x0 + 0.8, x1 - 0.8, 6)

    # With q_pre, every base pose in the corridor collides: any heading, any lateral offset.
    thetas = np.radians(np.arange(-180.0, 180.0, 5.0))
    ys = np.linspace(y0, y1, 5)
    poses = np.array([(x, y, t) for x in xs for y in ys for t in thetas])
    free = checker.are_free(np.hstack([poses, np.tile(q_pre, (len(poses), 1))]))
    assert not free.any(), (
        f"p6_narrow_passage: with q_pre the base fits in the corridor at {poses[free][:3]}"
    )

    # With the arm tucked, every pose on the centre line heading along the corridor is free.
    yc = 0.5 * (y0 + y1)
    xs = np.linspace(x0 + 0.05, x1 - 0.05, 12)
    headings = np.radians([-180.0, -175.0, -95.0, -90.0, -85.0, -5.0, 0.0, 5.0, 85.0, 90.0, 95.0])
    poses = np.array([(x, yc, t) for x in xs for t in headings])
    free = checker.are_free(np.hstack([poses, np.tile(tucked, (len(poses), 1))]))
    assert free.all(), f"p6_narrow_passage: tucked collides in the corridor at {poses[~free][:3]}"

    # The whole route through the corridor: free tucked, blocked by the walls with q_pre.
    route = DETOURS["p6_narrow_passage"]
    assert checker.are_free(_route(problem, route, tucked)).all(), (
        "p6_narrow_passage: the tucked route through the corridor collides"
    )
    hits = hit_obstacles(problem, _route(problem, route, q_pre), {"wall_south", "wall_north"})
    assert hits, "p6_narrow_passage: the route with q_pre touches no corridor wall"
