"""The robot model: pinocchio conversions, forward kinematics, metric, interpolation, IK."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from hsplan.robot.ik import pose_error, solve_ik
from hsplan.robot.metric import (
    difference,
    distance,
    edge_points,
    interpolate,
    path_length,
    wrap_angle,
)
from hsplan.robot.model import RobotModel


def _random_configs(robot: RobotModel, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = np.column_stack(
        [rng.uniform(-2.5, 2.5, n), rng.uniform(-2, 2, n), rng.uniform(-np.pi, np.pi, n)]
    )
    return np.column_stack(
        [base, rng.uniform(robot.arm_lower, robot.arm_upper, (n, len(robot.arm_joints)))]
    )


def test_layout(pr2: RobotModel) -> None:
    assert pr2.dof == 10
    assert pr2.joint_names[:3] == ["base_x", "base_y", "base_theta"]
    assert pr2.joint_names[3] == "r_shoulder_pan_joint"
    # theta, forearm roll and wrist roll wrap; bounded revolute joints do not.
    assert pr2.wraps.tolist() == [False, False, True, False, False, False, False, True, False, True]
    continuous = [j for j in pr2.arm_joints if j.kind == "continuous"]
    assert [j.name for j in continuous] == ["r_forearm_roll_joint", "r_wrist_roll_joint"]
    assert all(j.lower == -np.pi and j.upper == np.pi for j in continuous)


def test_pin_round_trip(pr2: RobotModel) -> None:
    for q in _random_configs(pr2, 200):
        q_pin = pr2.to_pin(q)
        assert q_pin.shape == (pr2.pin_model.nq,)
        assert np.allclose(pr2.from_pin(q_pin), q, atol=1e-12)
        # Normalised: pinocchio accepts it as a configuration.
        assert np.allclose(pin.normalize(pr2.pin_model, q_pin), q_pin)


def test_numpy_fk_matches_pinocchio(pr2: RobotModel) -> None:
    qs = _random_configs(pr2, 100, seed=1)
    batch = pr2.joint_placements(qs)
    data = pr2.pin_model.createData()
    for q, placements in zip(qs, batch, strict=True):
        pin.framesForwardKinematics(pr2.pin_model, data, pr2.to_pin(q))
        for j in range(pr2.pin_model.njoints):
            assert np.allclose(placements[j], data.oMi[j].homogeneous, atol=1e-12)
        ee = data.oMf[pr2.ee_frame_id].homogeneous
        assert np.allclose(pr2.ee_pose(q), ee, atol=1e-12)


def test_metric_weights_follow_the_model(pr2: RobotModel) -> None:
    w = pr2.weights
    assert w[0] == w[1] == 1.0
    # Distances to the end effector shrink along the chain (Sec. IV-D), wrist joints last.
    assert np.all(np.diff(w[3:]) <= 1e-9)
    assert 0.8 < w[3] < 1.2 and 0.1 < w[-1] < 0.3
    # The authors' PR2 weights have the same shape: [1, 1, .421, .921, .921, .921, .521, .521, .2, .2].
    assert np.allclose(w[4:], [0.921, 0.921, 0.521, 0.521, 0.2, 0.2], atol=0.03)


def test_wrap_and_difference() -> None:
    wraps = np.array([False, True])
    assert np.allclose(
        wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi / 2])), [-np.pi, -np.pi, -np.pi / 2]
    )
    a, b = np.array([0.0, 3.0]), np.array([1.0, -3.0])
    # The wrapping entry goes the short way: from 3 to -3 is +0.283, not -6.
    assert np.allclose(difference(a, b, wraps), [1.0, 2 * np.pi - 6.0])


def test_distance_is_eq3() -> None:
    weights = np.array([1.0, 2.0, 0.5])
    wraps = np.array([False, False, True])
    a, b = np.array([0.0, 0.0, 3.1]), np.array([3.0, 1.0, -3.1])
    expected = np.sqrt(3.0**2 + 2.0**2 + (0.5 * (2 * np.pi - 6.2)) ** 2)
    assert distance(a, b, weights, wraps) == pytest.approx(expected)
    assert distance(a, b, weights, wraps) == pytest.approx(distance(b, a, weights, wraps))


def test_interpolation_wraps_the_short_way() -> None:
    wraps = np.array([False, True])
    a, b = np.array([0.0, 3.0]), np.array([1.0, -3.0])
    points = interpolate(a, b, np.linspace(0, 1, 5), wraps)
    assert np.allclose(points[0], a) and np.allclose(points[-1], b)
    assert np.all(points[:, 1] >= -np.pi) and np.all(points[:, 1] < np.pi)
    # Crossing +-pi: every value stays near the seam, none passes through 0.
    assert np.all(np.abs(points[:, 1]) > 2.9)


def test_edge_points_resolution(pr2: RobotModel) -> None:
    qs = _random_configs(pr2, 20, seed=2)
    for a, b in itertools.pairwise(qs):
        points = edge_points(a, b, 0.05, pr2.weights, pr2.wraps)
        steps = distance(points[:-1], points[1:], pr2.weights, pr2.wraps)
        assert steps.max() <= 0.05 + 1e-9
        assert np.allclose(points[0], a) and np.allclose(points[-1], b)
        total = path_length(points, pr2.weights, pr2.wraps)
        assert total == pytest.approx(float(distance(a, b, pr2.weights, pr2.wraps)))


def test_ik_reaches_reachable_poses(pr2: RobotModel) -> None:
    rng = np.random.default_rng(4)
    for q in _random_configs(pr2, 25, seed=3):
        target = pr2.ee_pose(q)
        result = solve_ik(pr2, q[:3], target, rng)
        assert result.success, f"IK failed for a pose reached by {q}"
        pos, rot = pose_error(pr2.ee_pose(result.configuration), target)
        assert pos <= 1e-3 and rot <= 1e-2
        assert np.allclose(result.configuration[:3], q[:3]), "IK moved the base"
        arm = result.configuration[3:]
        bounded = np.array([j.kind != "continuous" for j in pr2.arm_joints])
        assert np.all((arm >= pr2.arm_lower - 1e-12) | ~bounded)
        assert np.all((arm <= pr2.arm_upper + 1e-12) | ~bounded)


def test_ik_reports_unreachable(pr2: RobotModel) -> None:
    target = np.eye(4)
    target[:3, 3] = [5.0, 0.0, 1.0]  # 5 m away from a base at the origin
    result = solve_ik(pr2, np.zeros(3), target, np.random.default_rng(0), attempts=2)
    assert not result.success
    assert result.position_error > 3.0
