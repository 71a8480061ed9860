"""Inverse kinematics of the arm for a fixed base: damped least squares.

The base pose stays fixed; the planned arm joints move. Joint limits are enforced by
clamping bounded joints after every step (continuous joints wrap), and random restarts
drawn from the caller's generator escape local minima.

:func:`solve_ik` runs each attempt's iterations in one compiled call on the robot's compiled
chain (:mod:`hsplan.robot.kinematics`): the end effector's pose, the error
``log6(T(q)^-1 T_target)`` and the Jacobian in the end effector's frame (pinocchio's
``LOCAL``), the 6x6 damped system solved by Cholesky. :func:`solve_ik_reference` is the same
method on pinocchio (``framesForwardKinematics``, ``log6``, ``computeFrameJacobian``), which
the tests compare it with.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit

from hsplan.robot.kinematics import PRISMATIC, REVOLUTE, placements_kernel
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
    dq = J^T (J J^T + damping^2 I)^-1 e with e = log6(T(q)^-1 T_target) in the local frame,
    compiled (module docstring).
    """
    chain = robot.chain
    bounded = np.array([j.kind != "continuous" for j in robot.arm_joints])
    target = np.ascontiguousarray(target, dtype=float)

    def descend(q: np.ndarray) -> tuple[np.ndarray, int]:
        used = _dls(
            q,
            target,
            chain.parents,
            chain.placements,
            chain.kinds,
            chain.axes,
            chain.columns,
            robot.ee_joint,
            robot.ee_placement,
            robot.arm_lower,
            robot.arm_upper,
            bounded,
            max_iterations,
            damping,
            position_tolerance,
            orientation_tolerance,
        )
        return q, used

    return _restarts(
        robot,
        base,
        target,
        rng,
        seed_arm,
        attempts,
        position_tolerance,
        orientation_tolerance,
        descend,
    )


def solve_ik_reference(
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
    configurations. :func:`solve_ik` on pinocchio, step for step (the tests' oracle).
    """
    model, data = robot.pin_model, robot.pin_data
    frame = robot.ee_frame_id
    lower, upper = robot.arm_lower, robot.arm_upper
    bounded = np.array([j.kind != "continuous" for j in robot.arm_joints])
    v_index = [model.joints[j.pin_id].idx_v for j in robot.arm_joints]
    goal = pin.SE3(target[:3, :3], target[:3, 3])
    base = np.asarray(base, dtype=float)

    def descend(q: np.ndarray) -> tuple[np.ndarray, int]:
        used = 0
        for _ in range(max_iterations):
            used += 1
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
        return q, used

    return _restarts(
        robot,
        base,
        target,
        rng,
        seed_arm,
        attempts,
        position_tolerance,
        orientation_tolerance,
        descend,
    )


def _restarts(
    robot: RobotModel,
    base: np.ndarray,
    target: np.ndarray,
    rng: np.random.Generator,
    seed_arm: np.ndarray | None,
    attempts: int,
    position_tolerance: float,
    orientation_tolerance: float,
    descend: Callable[[np.ndarray], tuple[np.ndarray, int]],
) -> IkResult:
    """The attempts of both solvers: ``descend`` (the iterations of one attempt, from a full
    configuration to the one reached and the iterations used) from ``seed_arm``, then from
    uniform random arms; the first success, else the attempt closest to the target."""
    base = np.asarray(base, dtype=float)
    best: IkResult | None = None
    iterations = 0
    for attempt in range(attempts):
        if attempt == 0 and seed_arm is not None:
            arm = np.array(seed_arm, dtype=float)
        else:
            arm = rng.uniform(robot.arm_lower, robot.arm_upper)
        q, used = descend(np.concatenate([base, arm]))
        iterations += used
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


@njit(cache=True)
def _log3(r, out):  # pragma: no cover
    """The rotation vector (3,) of the rotation matrix ``r`` (3, 3): axis times angle."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    cos = min(1.0, max(-1.0, 0.5 * (trace - 1.0)))
    theta = np.arccos(cos)
    vx, vy, vz = r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]
    if theta < 1e-4:  # sin(theta) / theta -> 1 - theta^2 / 6
        scale = 0.5 * (1.0 + theta * theta / 6.0)
        out[0], out[1], out[2] = scale * vx, scale * vy, scale * vz
    elif theta < np.pi - 1e-3:
        scale = theta / (2.0 * np.sin(theta))
        out[0], out[1], out[2] = scale * vx, scale * vy, scale * vz
    else:  # near pi: the axis from the diagonal of (R + I) / 2 = a a^T, its sign from R - R^T
        for i in range(3):
            out[i] = np.sqrt(max(0.0, (r[i, i] - cos) / (1.0 - cos)))
        big = 0
        for i in range(1, 3):
            if out[i] > out[big]:
                big = i
        skew = (vx, vy, vz)
        if skew[big] < 0.0:
            out[big] = -out[big]
        for i in range(3):
            if i != big:
                # a_i a_big = (R_i,big + R_big,i) / 2 / (1 - cos)
                out[i] = 0.5 * (r[i, big] + r[big, i]) / (1.0 - cos) / out[big]
        norm = np.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
        for i in range(3):
            out[i] *= theta / norm


@njit(cache=True)
def _log6(m, out):  # pragma: no cover
    """Pinocchio's ``log6(m).vector`` (linear, then angular) of the rigid transform m (4, 4)."""
    w = np.empty(3)
    _log3(m[:3, :3], w)
    theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    theta = np.sqrt(theta2)
    # V^-1 = I - [w]/2 + c [w]^2, c = (1 - theta sin / (2 (1 - cos))) / theta^2
    if theta < 1e-4:
        c = 1.0 / 12.0 + theta2 / 720.0
    else:
        c = (1.0 - theta * np.sin(theta) / (2.0 * (1.0 - np.cos(theta)))) / theta2
    p = m[:3, 3]
    wxp = np.array(
        [w[1] * p[2] - w[2] * p[1], w[2] * p[0] - w[0] * p[2], w[0] * p[1] - w[1] * p[0]]
    )
    wwxp = np.array(
        [
            w[1] * wxp[2] - w[2] * wxp[1],
            w[2] * wxp[0] - w[0] * wxp[2],
            w[0] * wxp[1] - w[1] * wxp[0],
        ]
    )
    for i in range(3):
        out[i] = p[i] - 0.5 * wxp[i] + c * wwxp[i]
        out[3 + i] = w[i]


@njit(cache=True)
def _dls(  # pragma: no cover
    q,
    target,
    parents,
    placements,
    kinds,
    axes,
    columns,
    ee_joint,
    ee_placement,
    lower,
    upper,
    bounded,
    max_iterations,
    damping,
    position_tolerance,
    orientation_tolerance,
):
    """Damped least-squares iterations on ``q`` (dof,) in place; returns how many ran."""
    dof = q.shape[0]
    arm = dof - 3
    joints = parents.shape[0]
    # The arm joints that move the end effector: its joint and that joint's ancestors.
    moves = np.zeros(joints, dtype=np.bool_)
    j = ee_joint
    while j > 0:
        moves[j] = True
        j = parents[j]
    batch = np.empty((1, dof))
    ee = np.empty((4, 4))
    inverse = np.empty((4, 4))
    error = np.empty((4, 4))
    err = np.empty(6)
    jac = np.zeros((6, arm))
    used = 0
    for _ in range(max_iterations):
        used += 1
        batch[0] = q
        frames = placements_kernel(batch, parents, placements, kinds, axes, columns)[0]
        world = frames[ee_joint]
        for r in range(4):
            for c in range(4):
                ee[r, c] = (
                    world[r, 0] * ee_placement[0, c]
                    + world[r, 1] * ee_placement[1, c]
                    + world[r, 2] * ee_placement[2, c]
                    + world[r, 3] * ee_placement[3, c]
                )
        # ee^-1 target, then its log
        for r in range(3):
            for c in range(3):
                inverse[r, c] = ee[c, r]
            inverse[r, 3] = -(ee[0, r] * ee[0, 3] + ee[1, r] * ee[1, 3] + ee[2, r] * ee[2, 3])
        inverse[3, 0] = inverse[3, 1] = inverse[3, 2] = 0.0
        inverse[3, 3] = 1.0
        for r in range(4):
            for c in range(4):
                error[r, c] = (
                    inverse[r, 0] * target[0, c]
                    + inverse[r, 1] * target[1, c]
                    + inverse[r, 2] * target[2, c]
                    + inverse[r, 3] * target[3, c]
                )
        _log6(error, err)
        lin = np.sqrt(err[0] * err[0] + err[1] * err[1] + err[2] * err[2])
        ang = np.sqrt(err[3] * err[3] + err[4] * err[4] + err[5] * err[5])
        if lin < position_tolerance and ang < orientation_tolerance:
            break
        # The Jacobian in the end effector's frame: per arm joint, the frame's linear and
        # angular velocity for a unit joint velocity, rotated into the frame.
        jac[:] = 0.0
        for j in range(joints):
            if not moves[j] or (kinds[j] != REVOLUTE and kinds[j] != PRISMATIC):
                continue
            col = columns[j] - 3
            z = np.empty(3)
            for r in range(3):
                z[r] = frames[j, r, 0] * axes[j, 0] + frames[j, r, 1] * axes[j, 1]
                z[r] += frames[j, r, 2] * axes[j, 2]
            if kinds[j] == PRISMATIC:
                linear = z
                angular = np.zeros(3)
            else:
                d = np.empty(3)
                for r in range(3):
                    d[r] = ee[r, 3] - frames[j, r, 3]
                linear = np.array(
                    [
                        z[1] * d[2] - z[2] * d[1],
                        z[2] * d[0] - z[0] * d[2],
                        z[0] * d[1] - z[1] * d[0],
                    ]
                )
                angular = z
            for r in range(3):
                jac[r, col] = ee[0, r] * linear[0] + ee[1, r] * linear[1] + ee[2, r] * linear[2]
                jac[3 + r, col] = (
                    ee[0, r] * angular[0] + ee[1, r] * angular[1] + ee[2, r] * angular[2]
                )
        # (J J^T + damping^2 I) y = err by Cholesky, then dq = J^T y
        a = np.empty((6, 6))
        for r in range(6):
            for c in range(6):
                total = 0.0
                for k in range(arm):
                    total += jac[r, k] * jac[c, k]
                a[r, c] = total
            a[r, r] += damping * damping
        low = np.zeros((6, 6))
        for r in range(6):
            for c in range(r + 1):
                total = a[r, c]
                for k in range(c):
                    total -= low[r, k] * low[c, k]
                low[r, c] = np.sqrt(total) if r == c else total / low[c, c]
        y = np.empty(6)
        for r in range(6):
            total = err[r]
            for k in range(r):
                total -= low[r, k] * y[k]
            y[r] = total / low[r, r]
        for r in range(5, -1, -1):
            total = y[r]
            for k in range(r + 1, 6):
                total -= low[k, r] * y[k]
            y[r] = total / low[r, r]
        for k in range(arm):
            step = 0.0
            for r in range(6):
                step += jac[r, k] * y[r]
            value = q[3 + k] + step
            if bounded[k]:
                value = min(upper[k], max(lower[k], value))
            else:
                value = (value + np.pi) % (2.0 * np.pi) - np.pi
            q[3 + k] = value
    return used
