"""The mobile manipulator: kinematic model, metric, inverse kinematics."""

from hsplan.robot.model import ArmJoint, RobotModel

__all__ = ["ArmJoint", "RobotModel"]
