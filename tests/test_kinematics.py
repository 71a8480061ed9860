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
