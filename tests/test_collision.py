"""The collision checker: the fast path (sphere filter + exact checks of suspects) must give
exactly the exact answer (pinocchio + coal over every pair), in every kind of scene."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hsplan.config.scene import (
    BoxObstacle,
    CylinderObstacle,
    MeshObstacle,
    Obstacle,
    SphereObstacle,
)
from hsplan.errors import RobotModelError
from hsplan.problem import Problem, load_problem
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.shapes import build_shape

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.fixture(scope="module")
def p3(pr2: RobotModel) -> Problem:
    return load_problem(SCENES / "p3_shelf.yaml", robot=pr2)


def _configs(lower: np.ndarray, upper: np.ndarray, n: int, seed: int) -> np.ndarray:
    """n configurations uniform in [lower, upper] (n, dof)."""
    return np.random.default_rng(seed).uniform(lower, upper, (n, len(lower)))


def _near(
    robot: RobotModel, center: tuple[float, float], spread: float, n: int, seed: int
) -> np.ndarray:
    """n configurations with the base within ``spread`` [m] of ``center``, arm uniform."""
    lower = np.concatenate([[center[0] - spread, center[1] - spread, -np.pi], robot.arm_lower])
    upper = np.concatenate([[center[0] + spread, center[1] + spread, np.pi], robot.arm_upper])
    return _configs(lower, upper, n, seed)


def _assert_agree(checker: CollisionChecker, qs: np.ndarray, *, single: int = 0) -> np.ndarray:
    """Exact answers of qs; asserts that ``are_free`` (and ``is_free`` on the first
    ``single`` configurations) give the same answers. Names the first wrong configuration."""
    exact = np.array([checker.exact_is_free(q) for q in qs], dtype=bool)
    fast = checker.are_free(qs)
    for name, answers, subset in (
        ("are_free", fast, qs),
        ("is_free", np.array([checker.is_free(q) for q in qs[:single]], dtype=bool), qs[:single]),
    ):
        truth = exact[: len(subset)]
        # The one error that matters most: calling a colliding configuration free.
        wrong_free = np.flatnonzero(answers & ~truth)
        if len(wrong_free):
            q = subset[wrong_free[0]]
            raise AssertionError(
                f"{name} calls {len(wrong_free)} colliding configurations free, e.g. "
                f"q = {q.tolist()} (collides: {checker.report(q).pairs})"
            )
        wrong_hit = np.flatnonzero(~answers & truth)
        assert not len(wrong_hit), (
            f"{name} calls {len(wrong_hit)} free configurations colliding, e.g. "
            f"q = {subset[wrong_hit[0]].tolist()}"
        )
    return exact


# --- fast == exact -----------------------------------------------------------------------------


def test_fast_equals_exact_in_the_shelf_scene(p3: Problem) -> None:
    checker = p3.checker
    # Half uniform in the room, half with the base within reach of the shelf, so that both
    # self and obstacle contacts are frequent.
    qs = np.concatenate(
        [
            _configs(p3.lower, p3.upper, 5000, seed=1),
            _near(p3.robot, (2.0, 1.0), 0.8, 5000, seed=2),
        ]
    )
    exact = _assert_agree(checker, qs, single=1000)
    # Both answers occur often enough for the comparison to mean something.
    assert 0.2 < exact.mean() < 0.9
    # Batches of any size (small ones take the one-state path, large ones several chunks),
    # an empty one and a single row, agree too.
    assert checker.are_free(qs[:0]).shape == (0,)
    assert checker.are_free(qs[0]).tolist() == exact[:1].tolist()
    for size in (1, 2, 11, 12, 13, 700):
        for lo in (0, 3001):
            assert checker.are_free(qs[lo : lo + size]).tolist() == exact[lo : lo + size].tolist()


def test_obstacle_contacts_are_found(p3: Problem) -> None:
    qs = _near(p3.robot, (2.0, 1.0), 0.6, 2000, seed=3)
    checker = p3.checker
    hits = 0
    for q in qs[~checker.are_free(qs)][:200]:
        pairs = checker.report(q).pairs
        hits += any(b.startswith(("shelf", "books", "bottle")) for _, b in pairs)
    assert hits > 20  # the shelf scene exercises robot-obstacle pairs, not just self pairs


def test_fast_path_counts_its_work(p3: Problem) -> None:
    checker = p3.checker
    qs = _configs(p3.lower, p3.upper, 500, seed=4)
    checker.stats.reset()
    checker.are_free(qs)
    for q in qs[:100]:
        checker.is_free(q)
    assert checker.stats.states == 600
    assert checker.stats.time > 0.0
    # The filter clears most pairs: far fewer exact checks than pairs per state.
    assert 0 < checker.stats.exact_pairs < 0.05 * checker.pair_count * 600


def test_warm_up_checks_nothing(p3: Problem) -> None:
    """The checker's warm-up (before every planner's clock) loads its kernels only: no
    counts, no remembered arm, the same answers after it."""
    checker = p3.checker
    qs = _configs(p3.lower, p3.upper, 64, seed=5)
    before = checker.are_free(qs)
    checker.stats.reset()
    arms = list(checker._known_arms)
    checker.warm_up()
    assert checker.stats.states == 0 and checker.stats.exact_pairs == 0
    assert checker._known_arms == arms
    assert np.array_equal(checker.are_free(qs), before)


# --- report --------------------------------------------------------------------------------------


def test_report_names_colliding_pairs(p3: Problem) -> None:
    checker = p3.checker
    free_report = checker.report(p3.start)
    assert free_report.free and free_report.pairs == ()
    # The base standing in the shelf: the base link hits boards, the side walls and the back.
    q = p3.start.copy()
    q[:3] = (2.0, 1.6, 0.0)
    report = checker.report(q)
    assert not report.free and not checker.is_free(q) and not checker.exact_is_free(q)
    names = {name for pair in report.pairs for name in pair}
    assert ("base_link", "shelf_board2") in report.pairs
    assert "shelf_back" in names
    links = {checker.names[k].rpartition("_")[0] for k in range(checker.n_robot)}
    obstacles = {s.name for s in checker.shapes}
    assert names <= links | obstacles
    # A self collision far from every obstacle: only robot links, no obstacle.
    qs = _configs(p3.lower, p3.upper, 400, seed=5)
    qs[:, :2] = (-2.0, -1.5)
    colliding = [q for q in qs if not checker.exact_is_free(q)]
    assert colliding
    for q in colliding[:20]:
        pairs = checker.report(q).pairs
        assert pairs and all(a in links and b in links for a, b in pairs)


# --- constant self pairs ---------------------------------------------------------------------


def test_constant_self_pairs_are_checked_once(pr2: RobotModel) -> None:
    # The left arm is locked: its self pairs with the body never change, so the checker
    # checks them once at construction. A locked left arm in the base is an error there.
    config = pr2.config
    left = dict(
        zip(
            [j.replace("r_", "l_", 1) for j in config.arm_joints],
            [-0.342, 0.764, 2.242, -0.893, -0.731, -0.006, 3.021],
            strict=True,
        )
    )
    bad = config.model_copy(update={"locked_joints": {**config.locked_joints, **left}})
    robot = RobotModel(bad, pr2.config_path)
    with pytest.raises(RobotModelError, match="rigidly attached") as info:
        CollisionChecker(robot, [])
    assert "base_link" in str(info.value) and "l_gripper" in str(info.value)
    assert "disable_collisions" in str(info.value)


def test_constant_pairs_stay_in_the_exact_check(pr2: RobotModel) -> None:
    checker = CollisionChecker(pr2, [])
    parents = [g.parentJoint for g in checker.geom_model.geometryObjects]
    constant = [
        p for p in checker.geom_model.collisionPairs if parents[p.first] == parents[p.second]
    ]
    assert constant, "the PR2 has rigidly attached body pairs (torso, head, left arm)"
    # Every constant pair is part of the exact check (and free at any configuration).
    assert checker.pair_count == len(checker.geom_model.collisionPairs)
    gd = checker.geom_model.createData()
    for q in _configs(
        np.concatenate([[-1, -1, -np.pi], pr2.arm_lower]),
        np.concatenate([[1, 1, np.pi], pr2.arm_upper]),
        5,
        seed=6,
    ):
        pin.updateGeometryPlacements(
            pr2.pin_model, pr2.pin_model.createData(), checker.geom_model, gd, pr2.to_pin(q)
        )
        for pair in constant:
            index = checker.geom_model.findCollisionPair(pair)
            assert not pin.computeCollision(checker.geom_model, gd, index)


# --- contacts at zero distance -----------------------------------------------------------------


def _world_vertices(checker: CollisionChecker, q: np.ndarray, body: str) -> np.ndarray:
    """World vertices (V, 3) of a robot body's collision mesh at configuration q."""
    robot = checker.robot
    k = checker.names.index(body)
    geometry = checker.geom_model.geometryObjects[k]
    data = robot.pin_model.createData()
    gd = checker.geom_model.createData()
    pin.updateGeometryPlacements(robot.pin_model, data, checker.geom_model, gd, robot.to_pin(q))
    pose = gd.oMg[k].homogeneous
    local = np.asarray(geometry.geometry.vertices())
    return local @ pose[:3, :3].T + pose[:3, 3]


@pytest.mark.parametrize(
    "body", ["base_link_0", "r_forearm_link_0", "r_gripper_l_finger_tip_link_0"]
)
def test_touching_contacts_agree(pr2: RobotModel, body: str) -> None:
    """Obstacles placed exactly against a body's extreme vertices, and a hair in or out.

    Each obstacle lies beyond the plane that supports the body's mesh at its extreme vertex
    along one direction, at ``offset`` from it: overlapping the vertex for offset < 0,
    touching it for offset = 0, clear of the body for offset > 0. Coal's own tolerances
    decide the contacts within a micrometre; whatever it decides, the fast path must agree.
    """
    q = np.concatenate([[0.3, -0.2, 0.7], pr2.posture("stretched")])
    vertices = _world_vertices(CollisionChecker(pr2, []), q, body)
    link = body.rpartition("_")[0]
    for offset in (-1e-4, -1e-7, -1e-12, 0.0, 1e-12, 1e-7, 1e-4):
        obstacles: list[Obstacle] = []
        for kind, direction in (
            ("box", (1, 0, 0)),
            ("sphere", (0, -1, 0)),
            ("cylinder", (0, 0, 1)),
        ):
            u = np.array(direction, dtype=float)
            top = vertices[np.argmax(vertices @ u)]
            center = tuple((top + (0.02 + offset) * u).tolist())
            if kind == "box":
                obstacles.append(
                    BoxObstacle(name=kind, type="box", size=(0.04, 0.04, 0.04), position=center)
                )
            elif kind == "sphere":
                obstacles.append(
                    SphereObstacle(name=kind, type="sphere", radius=0.02, position=center)
                )
            else:
                obstacles.append(
                    CylinderObstacle(
                        name=kind, type="cylinder", radius=0.02, length=0.04, position=center
                    )
                )
        checker = CollisionChecker(pr2, [build_shape(o) for o in obstacles])
        exact = checker.exact_is_free(q)
        assert checker.is_free(q) == exact, (offset, q.tolist())
        assert bool(checker.are_free(q[None])[0]) == exact, (offset, q.tolist())
        touching = {b for a, b in checker.report(q).pairs if a == link}
        if offset < -1e-6:  # clearly overlapping: contacts the checker must see
            assert touching == {"box", "sphere", "cylinder"}, offset
        if offset > 1e-6:
            assert not touching, offset


# --- every obstacle type, rotated --------------------------------------------------------------


def _write_stl(path: Path, triangles: np.ndarray) -> None:
    """A binary STL file of triangles (m, 3, 3) [m]."""
    with path.open("wb") as f:
        f.write(b"hsplan test mesh".ljust(80, b" "))
        f.write(struct.pack("<I", len(triangles)))
        for tri in np.asarray(triangles, dtype=np.float32):
            normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            normal /= max(float(np.linalg.norm(normal)), 1e-12)
            f.write(struct.pack("<12fH", *normal, *tri.ravel(), 0))


def _l_prism(width: float, height: float, thickness: float, depth: float) -> np.ndarray:
    """Triangles of a closed, non-convex L-shaped prism (an L in x-z extruded along y)."""
    outline = np.array(
        [
            [0.0, 0.0],
            [width, 0.0],
            [width, thickness],
            [thickness, thickness],
            [thickness, height],
            [0.0, height],
        ]
    )
    n = len(outline)
    front = [np.array([p[0], 0.0, p[1]]) for p in outline]
    back = [np.array([p[0], depth, p[1]]) for p in outline]
    tris = []
    # End caps: the L split into two rectangles, four triangles per cap.
    for a, b, c, d in ((0, 1, 2, 3), (0, 3, 4, 5)):
        for side in (front, back):
            tris += [[side[a], side[b], side[c]], [side[a], side[c], side[d]]]
    for i in range(n):
        j = (i + 1) % n
        tris += [[front[i], front[j], back[j]], [front[i], back[j], back[i]]]
    return np.array(tris)


def test_every_obstacle_type_rotated(pr2: RobotModel, tmp_path: Path) -> None:
    _write_stl(tmp_path / "ell.stl", _l_prism(0.5, 0.7, 0.08, 0.4))
    obstacles: list[Obstacle] = [
        BoxObstacle(
            name="crate",
            type="box",
            size=(0.4, 0.3, 0.5),
            position=(0.9, 0.2, 0.6),
            rpy=(0.3, -0.4, 0.9),
        ),
        CylinderObstacle(
            name="pipe",
            type="cylinder",
            radius=0.06,
            length=0.9,
            position=(0.6, -0.5, 0.9),
            rpy=(1.2, 0.3, -0.5),
        ),
        SphereObstacle(name="ball", type="sphere", radius=0.15, position=(0.2, 0.7, 1.0)),
        MeshObstacle(
            name="ell",
            type="mesh",
            file="ell.stl",
            position=(-0.5, 0.4, 0.5),
            rpy=(0.2, 0.5, 2.0),
            scale=(1.0, 1.2, 0.9),
        ),
    ]
    shapes = [build_shape(o, tmp_path) for o in obstacles]
    checker = CollisionChecker(pr2, shapes)
    qs = _near(pr2, (0.0, 0.0), 0.6, 3000, seed=7)
    exact = _assert_agree(checker, qs, single=500)
    assert 0.05 < exact.mean() < 0.95
    # Every obstacle is hit by some configuration: each type is really exercised.
    hit = set()
    for q in qs[~exact][:400]:
        hit |= {b for _, b in checker.report(q).pairs}
    assert {"crate", "pipe", "ball", "ell"} <= hit


def test_no_obstacles_and_far_obstacles(pr2: RobotModel) -> None:
    far = [build_shape(BoxObstacle(name="far", type="box", size=(1, 1, 1), position=(50, 0, 0)))]
    for shapes in ([], far):
        checker = CollisionChecker(pr2, shapes)
        qs = _near(pr2, (0.0, 0.0), 1.0, 1000, seed=8)
        _assert_agree(checker, qs, single=200)


def test_a_robot_with_a_prismatic_joint(pr2: RobotModel) -> None:
    """The torso lift planned too (a prismatic joint carrying the head and the left arm):
    other varying pairs, a reach sphere that must include the joint's travel."""
    config = pr2.config
    locked = {k: v for k, v in config.locked_joints.items() if k != "torso_lift_joint"}
    lifted = config.model_copy(
        update={
            "arm_joints": ["torso_lift_joint", *config.arm_joints],
            "locked_joints": locked,
            "postures": {k: [0.1, *v] for k, v in config.postures.items()},
        }
    )
    robot = RobotModel(lifted, pr2.config_path)
    assert robot.arm_joints[0].kind == "prismatic"
    shelf = BoxObstacle(name="shelf", type="box", size=(0.3, 1.0, 0.05), position=(0.7, 0.0, 1.3))
    checker = CollisionChecker(robot, [build_shape(shelf)])
    assert checker.reach_radius > CollisionChecker(pr2, []).reach_radius + 0.3
    exact = _assert_agree(checker, _near(robot, (0.0, 0.0), 0.5, 3000, seed=9), single=500)
    assert 0.2 < exact.mean() < 0.9


def test_report_keeps_obstacle_names_with_digits(pr2: RobotModel) -> None:
    post = BoxObstacle(
        name="table_leg_1", type="box", size=(0.3, 0.3, 1.0), position=(0.0, 0.0, 0.5)
    )
    checker = CollisionChecker(pr2, [build_shape(post)])
    q = np.concatenate([np.zeros(3), pr2.posture("tucked")])
    report = checker.report(q)
    assert not report.free
    assert ("base_link", "table_leg_1") in report.pairs, report.pairs


def test_remembered_arms_keep_the_exact_answer(pr2: RobotModel) -> None:
    """States whose arm is remembered skip the self pairs: same verdicts, for a self-free
    arm (tucked, near a shelf) and a self-colliding one."""
    problem = load_problem(SCENES / "p3_shelf.yaml", robot=pr2)
    checker = CollisionChecker(pr2, problem.checker.shapes)
    rng = np.random.default_rng(12)
    arms = rng.uniform(pr2.arm_lower, pr2.arm_upper, (400, len(pr2.arm_lower)))
    zero = np.zeros((len(arms), 3))
    colliding = arms[~np.array([checker.exact_is_free(q) for q in np.hstack([zero, arms])])]
    assert len(colliding), "some random arm must collide with the robot itself"
    for arm, self_free in ((pr2.posture("tucked"), True), (colliding[0], False)):
        qs = _near(pr2, (1.6, 1.0), 0.8, 150, seed=3)
        qs[:, 3:] = arm
        assert checker.remember_arm(arm) is self_free
        exact = _assert_agree(checker, qs, single=40)
        if not self_free:
            assert not exact.any()
    assert len(checker._known_arms) == 2 and checker.remember_arm(pr2.posture("tucked"))
