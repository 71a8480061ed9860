"""The collision filter's compiled kernels against their numpy references: self pairs
(hsplan.world.self_spheres), robot-obstacle pairs (hsplan.world.obstacle_spheres) and the
order of the exact checks (hsplan.world.suspect_order)."""

from __future__ import annotations

import numpy as np
import pytest

from hsplan.config.loading import load_robot_config
from hsplan.problem import load_problem
from hsplan.robot.metric import difference, wrap_angle
from hsplan.robot.model import RobotModel
from hsplan.world import obstacle_spheres, self_spheres, suspect_order
from hsplan.world.bodies import transform_points
from hsplan.world.collision import CollisionChecker

from .conftest import SCENES


@pytest.mark.parametrize("name", ["pr2_right_arm", "tiago"])
def test_the_kernel_names_the_reference_suspects(name: str) -> None:
    """Same (state, pair) suspects and clearances on 2,000 random states (in range and
    beyond), also for states with nothing touching and an empty batch."""
    config, path = load_robot_config(name)
    robot = RobotModel(config, path)
    checker = CollisionChecker(robot, [])
    rng = np.random.default_rng(0)
    qs = np.zeros((2000, robot.dof))
    qs[:, 3:] = rng.uniform(robot.arm_lower - 0.3, robot.arm_upper + 0.3, (2000, robot.dof - 3))
    qs[:, :3] = rng.uniform(-5.0, 5.0, (2000, 3))
    centres = checker._coarse.world(robot.joint_placements(qs))
    layout = (
        checker._self_a,
        checker._self_b,
        checker._self_reach,
        checker._self_starts,
        checker._self_pairs,
    )
    for batch in (centres, centres[:, :, :1], centres[:, :, :0]):
        got = self_spheres.suspects(batch, *layout)
        want = self_spheres.suspects_reference(batch, *layout)
        order_got = np.lexsort((got[0], got[1]))
        order_want = np.lexsort((want[0], want[1]))
        np.testing.assert_array_equal(got[0][order_got], want[0][order_want])
        np.testing.assert_array_equal(got[1][order_got], want[1][order_want])
        np.testing.assert_allclose(got[2][order_got], want[2][order_want], rtol=0, atol=1e-12)
    assert len(self_spheres.suspects(centres, *layout)[0]) > 0  # the test saw suspects


def test_difference_wraps_only_the_wrapping_entries() -> None:
    """The same numbers as wrapping every entry and choosing, for any broadcast shape."""
    rng = np.random.default_rng(1)
    wraps = np.array([False, False, True, False, True, False, False])
    for a_shape, b_shape in (
        ((7,), (7,)),
        ((4, 7), (4, 7)),
        ((7,), (3, 5, 7)),
        ((2, 1, 7), (6, 7)),
    ):
        a, b = rng.uniform(-9, 9, a_shape), rng.uniform(-9, 9, b_shape)
        expected = np.where(wraps, wrap_angle(b - a), b - a)
        np.testing.assert_array_equal(difference(a, b, wraps), expected)
    np.testing.assert_array_equal(difference(np.zeros(7), np.ones(7), np.zeros(7, bool)), 1.0)
    assert difference(1.0, 8.0, np.array(True)) == pytest.approx(7.0 - 2 * np.pi)


@pytest.mark.parametrize("scene", ["p3_shelf", "l2_house", "m1_office"])
def test_obstacle_suspects_are_the_references_to_the_bit(scene: str) -> None:
    """Boxes (rotated too), cylinders, spheres and map cells: the same suspects in the same
    order with the same clearances, on 1,000 states uniform in the scene's bounds."""
    problem = load_problem(SCENES / f"{scene}.yaml")
    checker = problem.checker
    qs = np.random.default_rng(2).uniform(problem.lower, problem.upper, (1000, len(problem.lower)))
    placements = checker.robot.joint_placements(qs)
    centres = checker._coarse.world(placements)
    anchor = placements[:, 1, :2]
    cand, obstacle = checker._reach_grid.pairs(transform_points(anchor, checker._reach_center))
    assert len(cand) > 0
    arguments = (
        centres,
        checker._coarse.radius,
        checker._coarse.segment_starts,
        cand,
        obstacle,
        checker._field_arrays,
        checker._obstacle_pair_stored,
    )
    got = obstacle_spheres.suspects(*arguments)
    want = obstacle_spheres.suspects_reference(*arguments)
    assert len(got[0]) > 0
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_order_of_exact_checks_is_lexsorts() -> None:
    """By state, then clearance, ties (and -inf, the tabled pairs) in their given order."""
    rng = np.random.default_rng(3)
    for m, states in ((0, 5), (1, 1), (50, 3), (5000, 512)):
        state = rng.integers(0, states, m)
        clearance = rng.choice([-np.inf, -0.5, -0.25, 0.0, *rng.uniform(-1, 0, 4)], m)
        np.testing.assert_array_equal(
            suspect_order.by_state(state, clearance, states),
            suspect_order.by_state_reference(state, clearance, states),
        )


@pytest.mark.parametrize("seed", range(6))
def test_the_distance_transform_is_scipys(seed: int) -> None:
    """hsplan.world.edt gives scipy.ndimage.distance_transform_edt's values (to rounding) on
    random grids of several shapes and densities, lines and single cells included."""
    from scipy import ndimage

    from hsplan.world.edt import distance_to_solid

    rng = np.random.default_rng(seed)
    shapes = [(1, 1), (1, 17), (23, 1), (40, 31), (64, 64), (7, 90)]
    for shape in shapes:
        for density in (0.002, 0.05, 0.5, 0.98):
            solid = rng.random(shape) < density
            if not solid.any():
                solid[rng.integers(shape[0]), rng.integers(shape[1])] = True
            got = distance_to_solid(solid)
            np.testing.assert_allclose(got, ndimage.distance_transform_edt(~solid), rtol=1e-12)
            assert (got[solid] == 0).all()
    assert np.isinf(distance_to_solid(np.zeros((3, 4), dtype=bool))).all()
