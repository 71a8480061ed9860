"""Inverse kinematics of the arm for a fixed base: damped least squares on pinocchio.

The base pose stays fixed; the planned arm joints move. Joint limits are enforced by
clamping bounded joints after every step (continuous joints wrap), and random restarts
drawn from the caller's generator escape local minima.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hsplan.robot.metric import wrap_angle
from hsplan.robot.model import RobotModel


@dataclass(frozen=True)
class IkResult:
    """Outcome of :func:`solve_ik`."""

    success: bool
    configuration: np.ndarray  #: full configuration (base, arm) of the best attempt
    position_error: float  #: [m], world frame
    orientation_error: float  #: [rad], angle of the residual rotation
    iterations: int  #: total over all attempts
    attempts: int


def pose_error(actual: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Position error [m] and rotation angle [rad] between two 4x4 poses."""
    position = float(np.linalg.norm(actual[:3, 3] - target[:3, 3]))
    residual = actual[:3, :3].T @ target[:3, :3]
    cos = np.clip(0.5 * (np.trace(residual) - 1.0), -1.0, 1.0)
    return position, float(np.arccos(cos))


def solve_ik(
    robot: RobotModel,
    base: np.ndarray,
    target: np.ndarray,
    rng: np.random.Generator,
    *,
    seed_arm: np.ndarray | None = None,
    attempts: int = 4,
    max_iterations: int = 150,
    damping: float = 1e-2,
    position_tolerance: float = 1e-4,
    orientation_tolerance: float = 1e-3,
) -> IkResult:
    """Arm joints placing the end effector at ``target`` (4x4, world) from base (x, y, theta).

    The first attempt starts from ``seed_arm`` (if given), the others from uniform random arm
    configurations. Implements the damped least-squares step
    dq = J^T (J J^T + damping^2 I)^-1 e with e = log6(T(q)^-1 T_target) in the local frame.
    """
    model, data = robot.pin_model, robot.pin_data
    frame = robot.ee_frame_id
    lower, upper = robot.arm_lower, robot.arm_upper
    bounded = np.array([j.kind != "continuous" for j in robot.arm_joints])
    v_index = [model.joints[j.pin_id].idx_v for j in robot.arm_joints]
    goal = pin.SE3(target[:3, :3], target[:3, 3])
    best: IkResult | None = None
    iterations = 0
    for attempt in range(attempts):
        if attempt == 0 and seed_arm is not None:
            arm = np.array(seed_arm, dtype=float)
        else:
            arm = rng.uniform(lower, upper)
        q = np.concatenate([base, arm])
        for _ in range(max_iterations):
            iterations += 1
            q_pin = robot.to_pin(q)
            pin.framesForwardKinematics(model, data, q_pin)
            current = data.oMf[frame]
            err = pin.log6(current.actInv(goal)).vector
            if (
                np.linalg.norm(err[:3]) < position_tolerance
                and np.linalg.norm(err[3:]) < orientation_tolerance
            ):
                break
            jac = pin.computeFrameJacobian(model, data, q_pin, frame, pin.ReferenceFrame.LOCAL)[
                :, v_index
            ]
            step = jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(6), err)
            arm = q[3:] + step
            arm = np.where(bounded, np.clip(arm, lower, upper), wrap_angle(arm))
            q = np.concatenate([base, arm])
        pos, rot = pose_error(robot.ee_pose(q), target)
        success = pos <= 10 * position_tolerance and rot <= 10 * orientation_tolerance
        result = IkResult(success, q, pos, rot, iterations, attempt + 1)
        if best is None or pos + rot < best.position_error + best.orientation_error:
            best = result
        if success:
            return result
    assert best is not None
    return IkResult(
        False, best.configuration, best.position_error, best.orientation_error, iterations, attempts
    )
