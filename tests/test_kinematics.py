"""The compiled chain (hsplan.robot.kinematics) against its numpy reference and pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hsplan.config.loading import load_robot_config
from hsplan.robot.kinematics import Chain
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker

#: Every bundled robot config: a planar base with revolute, continuous and prismatic joints.
ROBOTS = ["pr2_right_arm", "tiago"]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> RobotModel:
    config, path = load_robot_config(request.param)
    return RobotModel(config, path)


def _states(robot: RobotModel, n: int, seed: int) -> np.ndarray:
    """Random states: the base anywhere in a 20 m square and any heading (also beyond pi),
    the arm within its limits, continuous joints over several turns."""
    rng = np.random.default_rng(seed)
    qs = np.empty((n, robot.dof))
    qs[:, :2] = rng.uniform(-10.0, 10.0, (n, 2))
    qs[:, 2] = rng.uniform(-3 * np.pi, 3 * np.pi, n)
    for i, joint in enumerate(robot.arm_joints):
        turns = 3 * np.pi if joint.kind == "continuous" else None
        lower, upper = (-turns, turns) if turns else (joint.lower, joint.upper)
        qs[:, 3 + i] = rng.uniform(lower, upper, n)
    return qs


def test_every_joint_pose_is_pinocchios(robot: RobotModel) -> None:
    """Every joint's world placement on 1,000 random states, to 1e-9, against pinocchio's
    forward kinematics and the numpy reference."""
    qs = _states(robot, 1000, seed=0)
    compiled = robot.joint_placements(qs)
    assert compiled.shape == (len(qs), robot.pin_model.njoints, 4, 4)
    np.testing.assert_allclose(compiled, robot.joint_placements_reference(qs), rtol=0, atol=1e-9)
    data = robot.pin_model.createData()
    for k in range(len(qs)):
        pin.forwardKinematics(robot.pin_model, data, robot.to_pin(qs[k]))
        truth = np.array([m.homogeneous for m in data.oMi])
        np.testing.assert_allclose(compiled[k], truth, rtol=0, atol=1e-9, err_msg=f"state {k}")


def test_one_state_and_the_end_effector(robot: RobotModel) -> None:
    q = _states(robot, 1, seed=1)[0]
    data = robot.pin_model.createData()
    pin.framesForwardKinematics(robot.pin_model, data, robot.to_pin(q))
    truth = data.oMf[robot.ee_frame_id].homogeneous
    np.testing.assert_allclose(robot.ee_pose(q), truth, rtol=0, atol=1e-9)
    np.testing.assert_allclose(robot.joint_placements(q)[0], robot.joint_placements(q[None])[0])


def test_sphere_centres_match_their_reference(robot: RobotModel) -> None:
    """The compiled sphere placement against the numpy one, fine and coarse covers."""
    checker = CollisionChecker(robot, [])
    placements = robot.joint_placements(_states(robot, 300, seed=2))
    for spheres in (checker._fine, checker._coarse):
        np.testing.assert_allclose(
            spheres.world(placements), spheres.world_reference(placements), rtol=0, atol=1e-9
        )


def test_a_chain_must_match_its_model(robot: RobotModel) -> None:
    arm = [(j.pin_id, j.kind, j.axis) for j in robot.arm_joints]
    with pytest.raises(ValueError, match="joints below the base"):
        Chain.of(robot.pin_model, arm[:-1])


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return np.asarray(pin.AngleAxis(angle, axis / np.linalg.norm(axis)).matrix())


def test_log6_is_pinocchios_also_near_zero_and_pi() -> None:
    """The compiled SE3 logarithm against pinocchio's on random transforms, rotations of
    every angle, the tiny and those within 1e-7 of pi included."""
    from hsplan.robot.ik import _log6

    rng = np.random.default_rng(4)
    angles = [0.0, 1e-9, 1e-5, 1e-3, 0.5, 2.0, np.pi - 1e-2, np.pi - 1e-4, np.pi - 1e-7, np.pi]
    angles += rng.uniform(0, np.pi, 30).tolist()
    out = np.empty(6)
    for angle in angles:
        m = np.eye(4)
        m[:3, :3] = _rotation(rng.normal(size=3), angle)
        m[:3, 3] = rng.uniform(-2, 2, 3)
        _log6(m, out)
        truth = pin.log6(pin.SE3(m[:3, :3], m[:3, 3])).vector
        if angle > np.pi - 1e-6:  # at pi the axis' sign is either: compare the transforms
            back = pin.exp6(pin.Motion(out[:3], out[3:])).homogeneous
            np.testing.assert_allclose(back, m, rtol=0, atol=1e-6, err_msg=f"angle {angle}")
        else:
            np.testing.assert_allclose(out, truth, rtol=0, atol=1e-8, err_msg=f"angle {angle}")


def test_compiled_ik_solves_as_pinocchios(robot: RobotModel) -> None:
    """On 40 reachable targets: every success of the compiled IK reaches its target, its
    success is the pinocchio reference's on all but at most two, and its configuration the
    reference's (to 1e-6) on all but at most four (a redundant arm clamped at a limit may
    settle elsewhere on its self-motion after a round-off)."""
    from hsplan.robot.ik import pose_error, solve_ik, solve_ik_reference

    rng = np.random.default_rng(5)
    same_success = same_configuration = 0
    for _ in range(40):
        base = rng.uniform([-1.0, -1.0, -np.pi], [1.0, 1.0, np.pi])
        target = robot.ee_pose(
            np.concatenate([base, rng.uniform(robot.arm_lower, robot.arm_upper)])
        )
        seed = int(rng.integers(1 << 30))
        got = solve_ik(robot, base, target, np.random.default_rng(seed))
        want = solve_ik_reference(robot, base, target, np.random.default_rng(seed))
        if got.success:
            position, rotation = pose_error(robot.ee_pose(got.configuration), target)
            assert position <= 1e-3 and rotation <= 1e-2
            assert np.all(got.configuration[3:] >= robot.arm_lower - 1e-12)
            assert np.all(got.configuration[3:] <= robot.arm_upper + 1e-12)
        same_success += got.success == want.success
        same_configuration += bool(
            np.allclose(got.configuration, want.configuration, rtol=0, atol=1e-6)
        )
    assert same_success >= 38 and same_configuration >= 36, (same_success, same_configuration)
