"""The two large scenes as scene files: a 10 m x 8 m flat and a 20 m x 16 m house.

Every scene must load (valid start, reachable collision-free goal) and must mean what it says:
a walled floor plan whose rooms are joined only by 0.8-1.0 m doors, the target in the room
farthest from the start by walking route, walls that block the straight way there, and a
route through the doors that the robot drives with its arm tucked.
"""

from __future__ import annotations

from functools import cache
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from hsplan.config.scene import BoxObstacle, Obstacle, Scene
from hsplan.problem import Problem
from hsplan.robot.metric import edge_points
from tests.scene_checks import (
    assert_start_and_goal_valid,
    footprint,
    hit_obstacles,
    scene_problem,
)

SCENES = Path(__file__).resolve().parents[1] / "scenes"
NAMES = ("l1_flat", "l2_house")
SEEDS = (0, 1, 2, 3, 4)
#: Minimum workspace size (x, y) [m], number of rooms and straight start-target distance [m].
MIN_SIZE = {"l1_flat": (9.5, 7.5), "l2_house": (19.0, 15.0)}
MIN_ROOMS = {"l1_flat": 3, "l2_house": 6}
MIN_DISTANCE = {"l1_flat": 7.0, "l2_house": 15.0}
#: Allowed number of obstacles (each one adds collision cost).
OBSTACLE_COUNT = {"l1_flat": (20, 40), "l2_house": (40, 70)}
DOOR_WIDTH = (0.8, 1.0)
WALL_HEIGHT = 1.95  # the arm reaches at most ~1.4 m high
#: Rooms, each named by a point inside it (away from the walls). The corridor counts as a room.
ROOMS = {
    "l1_flat": {
        "living": (-2.5, -1.5),
        "bedroom": (-2.5, 2.5),
        "bathroom": (-0.75, 2.5),
        "hall": (2.5, -2.0),
        "kitchen": (2.5, 2.0),
    },
    "l2_house": {
        "living": (-7.5, -3.0),
        "study": (-7.5, 4.0),
        "corridor": (0.0, 0.0),
        "bathroom": (-3.5, -4.0),
        "guest_bedroom": (-0.25, -4.0),
        "children_bedroom": (3.25, -4.0),
        "main_bedroom": (-2.5, 4.0),
        "office": (2.5, 4.0),
        "dining": (7.5, -2.0),
        "kitchen": (7.5, 4.0),
    },
}
#: Doors: centre (x, y), the axis the robot passes along ("x": the wall runs along y), the
#: room on the axis's negative side and the room on its positive side.
DOORS = {
    "l1_flat": [
        ((0.0, -2.5), "x", "living", "hall"),
        ((-2.5, 1.0), "y", "living", "bedroom"),
        ((-1.5, 2.2), "x", "bedroom", "bathroom"),
        ((2.5, 0.0), "y", "hall", "kitchen"),
    ],
    "l2_house": [
        ((-5.0, 0.0), "x", "living", "corridor"),
        ((-7.5, 1.5), "y", "living", "study"),
        ((-3.5, -0.75), "y", "bathroom", "corridor"),
        ((-0.25, -0.75), "y", "guest_bedroom", "corridor"),
        ((3.25, -0.75), "y", "children_bedroom", "corridor"),
        ((-2.5, 0.75), "y", "corridor", "main_bedroom"),
        ((2.5, 0.75), "y", "corridor", "office"),
        ((5.0, 0.0), "x", "corridor", "dining"),
        ((7.5, 1.5), "y", "dining", "kitchen"),
    ],
}
START_ROOM, TARGET_ROOM = "living", "kitchen"
#: Base waypoints (x, y, heading [deg]) from the start to the target's room, through the doors
#: heading along each door's axis; free with the arm tucked.
ROUTES = {
    "l1_flat": [
        (-3.8, -2.8, 0.0),
        (-0.8, -2.5, 0.0),
        (0.8, -2.5, 0.0),  # through the living-room door at x = 0
        (2.5, -1.0, 90.0),
        (2.5, 0.8, 90.0),  # through the kitchen door at y = 0
        (3.6, 1.5, 0.0),
    ],
    "l2_house": [
        (-7.5, -5.5, 0.0),
        (-6.3, -1.5, 0.0),
        (-6.3, 0.0, 0.0),
        (-4.2, 0.0, 0.0),  # through the living-room door at x = -5
        (4.2, 0.0, 0.0),  # along the corridor
        (5.8, 0.0, 0.0),  # through the dining-room door at x = 5
        (7.5, 0.6, 90.0),
        (7.5, 2.4, 90.0),  # through the kitchen door at y = 1.5
        (8.3, 3.6, 90.0),
    ],
}
CELL = 0.05  # floor-plan raster [m]


def _walls(scene: Scene) -> list[Obstacle]:
    return [o for o in scene.obstacles if o.name.startswith("wall_")]


def _with_arm(base: tuple[float, float, float], arm: np.ndarray) -> np.ndarray:
    return np.concatenate([np.asarray(base, dtype=float), arm])


def _route(problem: Problem, waypoints: list[tuple[float, float, float]]) -> np.ndarray:
    tucked = problem.robot.posture("tucked")
    qs = [_with_arm((x, y, np.radians(t)), tucked) for x, y, t in waypoints]
    return np.concatenate(
        [edge_points(a, b, 0.01, problem.weights, problem.wraps) for a, b in pairwise(qs)]
    )


def _door_gap(scene: Scene, centre: tuple[float, float], axis: str) -> tuple[float, float]:
    """The free interval, along the wall, of the wall line through a door's centre."""
    across = 0 if axis == "x" else 1  # the wall line is at centre[across]
    along = 1 - across
    below, above = -np.inf, np.inf
    for wall in _walls(scene):
        lower, upper = footprint(wall)
        if not lower[across] < centre[across] < upper[across]:
            continue
        assert not lower[along] < centre[along] < upper[along], (
            f"{scene.name}: '{wall.name}' blocks the door at {centre}"
        )
        if upper[along] <= centre[along]:
            below = max(below, upper[along])
        else:
            above = min(above, lower[along])
    return below, above


@cache
def _floor_plan(name: str, doors_closed: bool) -> np.ndarray:
    """Connected regions (``ndimage.label``) of the workspace's floor outside the walls, on a
    CELL raster indexed [ix, iy]; with ``doors_closed`` every door's gap is walled up."""
    scene = scene_problem(name).scene
    (x0, x1), (y0, y1) = scene.workspace.x, scene.workspace.y
    gx, gy = np.meshgrid(
        np.arange(x0 + CELL / 2, x1, CELL), np.arange(y0 + CELL / 2, y1, CELL), indexing="ij"
    )
    boxes = [footprint(wall) for wall in _walls(scene)]
    if doors_closed:
        for centre, axis, _, _ in DOORS[name]:
            across = 0 if axis == "x" else 1
            lower, upper = np.array([*centre, 0.0]), np.array([*centre, 0.0])
            lower[1 - across], upper[1 - across] = _door_gap(scene, centre, axis)
            lower[across] -= 0.05
            upper[across] += 0.05
            boxes.append((lower, upper))
    blocked = np.zeros(gx.shape, dtype=bool)
    for lower, upper in boxes:  # half a cell of margin: no leaks between cells
        blocked |= (
            (gx >= lower[0] - CELL / 2)
            & (gx <= upper[0] + CELL / 2)
            & (gy >= lower[1] - CELL / 2)
            & (gy <= upper[1] + CELL / 2)
        )
    labels, _ = ndimage.label(~blocked)
    return labels


def _region(name: str, point: tuple[float, float], *, doors_closed: bool = True) -> int:
    """The floor-plan region (0: a wall) holding ``point``."""
    scene = scene_problem(name).scene
    ix = int((point[0] - scene.workspace.x[0]) / CELL)
    iy = int((point[1] - scene.workspace.y[0]) / CELL)
    return int(_floor_plan(name, doors_closed)[ix, iy])


def _room_of(name: str, point: tuple[float, float]) -> str | None:
    region = _region(name, point)
    rooms = [room for room, p in ROOMS[name].items() if _region(name, p) == region]
    return rooms[0] if region and rooms else None


# --- every scene -----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", NAMES)
def test_scene_loads_with_valid_start_and_goal(name: str, seed: int) -> None:
    problem = scene_problem(name, seed)
    assert_start_and_goal_valid(problem, name, seed)
    tucked = problem.robot.posture("tucked")
    np.testing.assert_allclose(problem.start[3:], tucked, err_msg=f"{name}: start arm not tucked")
    assert problem.scene.predefined_posture == "tucked", f"{name}: q_pre is not tucked"


@pytest.mark.parametrize("name", NAMES)
def test_scene_is_large_and_walled(name: str) -> None:
    scene = scene_problem(name).scene
    (x0, x1), (y0, y1) = scene.workspace.x, scene.workspace.y
    assert all(a >= b for a, b in zip((x1 - x0, y1 - y0), MIN_SIZE[name], strict=True)), (
        f"{name}: workspace {x1 - x0} m x {y1 - y0} m, expected at least {MIN_SIZE[name]}"
    )
    assert scene.robot == "pr2_right_arm", f"{name}: robot is {scene.robot}"
    low, high = OBSTACLE_COUNT[name]
    assert low <= len(scene.obstacles) <= high, f"{name}: {len(scene.obstacles)} obstacles"
    names = [o.name for o in scene.obstacles]
    assert len(set(names)) == len(names), f"{name}: duplicate obstacle names"
    for obstacle in scene.obstacles:
        # The checker's reports strip a trailing "_<digit>" from body names.
        head, _, tail = obstacle.name.rpartition("_")
        assert not (head and tail.isdigit()), f"{name}: obstacle name '{obstacle.name}'"
        lower, upper = footprint(obstacle)
        assert lower[2] >= -1e-9, f"{name}: '{obstacle.name}' is below the floor"

    walls = _walls(scene)
    for wall in walls:
        assert isinstance(wall, BoxObstacle), f"{name}: wall '{wall.name}' is not a box"
        lower, upper = footprint(wall)
        assert abs(lower[2]) < 1e-9, f"{name}: '{wall.name}' does not stand on the floor"
        assert upper[2] >= WALL_HEIGHT, f"{name}: '{wall.name}' only {upper[2]} m high"
        assert min(upper[:2] - lower[:2]) == pytest.approx(0.1), (
            f"{name}: '{wall.name}' is not 0.1 m thick"
        )
    # Exterior walls along each side of the workspace, at or just outside it, full length.
    for side, axis, edge, outward in (
        ("west", 0, x0, -1),
        ("east", 0, x1, 1),
        ("south", 1, y0, -1),
        ("north", 1, y1, 1),
    ):
        span = (y0, y1) if axis == 0 else (x0, x1)
        found = False
        for wall in walls:
            lower, upper = footprint(wall)
            inner = lower[axis] if outward > 0 else upper[axis]
            found |= (
                0.0 <= outward * (inner - edge) <= 0.05
                and lower[1 - axis] <= span[0] + 1e-9
                and upper[1 - axis] >= span[1] - 1e-9
            )
        assert found, f"{name}: no exterior wall along the {side} side"


@pytest.mark.parametrize("name", NAMES)
def test_rooms_are_joined_only_by_the_doors(name: str) -> None:
    problem = scene_problem(name)
    scene = problem.scene
    rooms, doors = ROOMS[name], DOORS[name]
    assert len(set(rooms) - {"corridor"}) >= MIN_ROOMS[name], f"{name}: only {len(rooms)} rooms"

    # With the doors open, the whole floor is one region: every room can be reached.
    open_plan = _floor_plan(name, doors_closed=False)
    regions = {_region(name, p, doors_closed=False) for p in rooms.values()}
    assert len(regions) == 1 and 0 not in regions, f"{name}: rooms not all connected"
    assert open_plan.max() == 1, f"{name}: {open_plan.max()} separate floor regions"

    # With the doors walled up, the floor falls apart into exactly the rooms: the doors are
    # the only openings, and every door joins the two rooms it names.
    closed_plan = _floor_plan(name, doors_closed=True)
    regions = {room: _region(name, p) for room, p in rooms.items()}
    assert 0 not in regions.values(), f"{name}: a room point lies in a wall"
    assert len(set(regions.values())) == len(rooms), f"{name}: rooms joined without a door"
    sizes = np.bincount(closed_plan.ravel())[1:] * CELL**2
    assert np.count_nonzero(sizes > 1.0) == len(rooms), (
        f"{name}: {np.count_nonzero(sizes > 1.0)} regions of more than 1 m2, "
        f"expected the {len(rooms)} rooms"
    )

    tucked = problem.robot.posture("tucked")
    for centre, axis, negative, positive in doors:
        below, above = _door_gap(scene, centre, axis)
        width = above - below
        assert DOOR_WIDTH[0] <= width <= DOOR_WIDTH[1], (
            f"{name}: door at {centre} is {width} m wide"
        )
        across = 0 if axis == "x" else 1
        for room, sign in ((negative, -1.0), (positive, 1.0)):
            side = np.array(centre)
            side[across] += sign * 0.3
            assert _region(name, tuple(side)) == regions[room], (
                f"{name}: the door at {centre} does not open into the {room}"
            )
        # The tucked robot fits the door heading through it, and nothing blocks either side.
        heading = 0.0 if axis == "x" else 0.5 * np.pi
        for offset in (-0.45, 0.0, 0.45):
            base = np.array([*centre, heading])
            base[across] += offset
            q = _with_arm(tuple(base), tucked)
            assert problem.checker.is_free(q), (
                f"{name}: the tucked robot heading through the door at {centre} collides at "
                f"{base}: {problem.checker.report(q).pairs[:3]}"
            )
    if "corridor" in rooms:
        joined = {room for _, _, a, b in doors for room in (a, b) if "corridor" in (a, b)}
        assert len(joined - {"corridor"}) >= 6, f"{name}: the corridor joins only {joined}"


@pytest.mark.parametrize("name", NAMES)
def test_target_is_in_the_room_farthest_from_the_start(name: str) -> None:
    problem = scene_problem(name)
    start, target = problem.start[:2], problem.goal_pose[:2, 3]
    assert _room_of(name, tuple(start)) == START_ROOM, f"{name}: start not in the {START_ROOM}"
    assert _room_of(name, tuple(target)) == TARGET_ROOM, f"{name}: target not in {TARGET_ROOM}"
    distance = float(np.hypot(*(target - start)))
    assert distance >= MIN_DISTANCE[name], f"{name}: target only {distance:.2f} m from the start"
    for seed in SEEDS:
        goal = scene_problem(name, seed).goal
        assert _room_of(name, tuple(goal[:2])) == TARGET_ROOM, (
            f"{name} seed {seed}: goal base {goal[:3]} not in the {TARGET_ROOM}"
        )

    # Walking distance from the start to each room's nearest door (every room here is a
    # rectangle, so within a room the walk is a straight line), by Bellman-Ford over the doors.
    doors = DOORS[name]
    centres = np.array([centre for centre, _, _, _ in doors])
    walk = np.array(
        [
            np.hypot(*(c - start)) if START_ROOM in (a, b) else np.inf
            for c, (_, _, a, b) in zip(centres, doors, strict=True)
        ]
    )
    for _ in doors:
        for i, (_, _, a, b) in enumerate(doors):
            for j, (_, _, c, d) in enumerate(doors):
                if {a, b} & {c, d}:
                    walk[i] = min(walk[i], walk[j] + np.hypot(*(centres[i] - centres[j])))
    entry = {START_ROOM: 0.0}
    for (_, _, a, b), w in zip(doors, walk, strict=True):
        for room in (a, b):
            entry[room] = min(entry.get(room, np.inf), float(w))
    assert set(entry) == set(ROOMS[name]), f"{name}: rooms without a door: {entry}"
    farthest = max(entry, key=entry.__getitem__)
    assert farthest == TARGET_ROOM, (
        f"{name}: the {farthest} ({entry[farthest]:.2f} m) is a longer walk from the start than "
        f"the {TARGET_ROOM} ({entry[TARGET_ROOM]:.2f} m)"
    )


@pytest.mark.parametrize("name", NAMES)
def test_walls_block_the_straight_base_route(name: str) -> None:
    problem = scene_problem(name)
    walls = {w.name for w in _walls(problem.scene)}
    tucked = problem.robot.posture("tucked")
    start = problem.start[:3]
    for seed in SEEDS:
        goal = scene_problem(name, seed).goal
        line = edge_points(
            _with_arm(tuple(start), tucked),
            _with_arm((goal[0], goal[1], start[2]), tucked),
            0.05,  # the robot is ~0.68 m deep: no wall slips between two states
            problem.weights,
            problem.wraps,
        )
        hits = hit_obstacles(problem, line, walls, first=True)
        assert hits, (
            f"{name} seed {seed}: the straight base line to the goal base {goal[:3]} with the "
            "arm tucked touches no wall"
        )


@pytest.mark.parametrize("name", NAMES)
def test_tucked_route_through_the_doors_reaches_the_goal(name: str) -> None:
    problem = scene_problem(name)
    waypoints = ROUTES[name]
    np.testing.assert_allclose(
        (*waypoints[0][:2], np.radians(waypoints[0][2])),
        problem.start[:3],
        err_msg=f"{name}: the route does not begin at the start",
    )
    route = _route(problem, waypoints)
    inside = np.all((route >= problem.lower) & (route <= problem.upper), axis=1)
    assert inside.all(), f"{name}: the route leaves the workspace at {route[~inside][0][:3]}"
    free = problem.checker.are_free(route)
    assert free.all(), (
        f"{name}: the tucked route collides at {route[~free][0][:3]}: "
        f"{problem.checker.report(route[~free][0]).pairs[:3]}"
    )
    assert _room_of(name, waypoints[-1][:2]) == TARGET_ROOM, (
        f"{name}: the route ends outside the {TARGET_ROOM}"
    )
    # From its end, a straight tucked move within the room reaches each goal's base pose. (The
    # arm's own move from tucked to the goal arm is left to the planner: a straight line in
    # joint space sweeps the gripper through the tucked left forearm.)
    tucked = problem.robot.posture("tucked")
    end = route[-1]
    for seed in SEEDS:
        goal = scene_problem(name, seed).goal
        final = edge_points(
            end, _with_arm(tuple(goal[:3]), tucked), 0.01, problem.weights, problem.wraps
        )
        free = problem.checker.are_free(final)
        assert free.all(), (
            f"{name} seed {seed}: the tucked move from the route's end to the goal base "
            f"{goal[:3]} collides at {final[~free][0][:3]}"
        )
        assert problem.checker.is_free(goal), f"{name} seed {seed}: goal collides"
