"""Compiled forward kinematics of a robot's planned chain, for batches of configurations.

The chain is compiled once from the reduced pinocchio model (:class:`Chain.of`): per joint
its parent, its placement in the parent's frame, its kind (the planar base, a revolute or
continuous joint, a prismatic one) with its unit axis, and the configuration column that
drives it; locked joints are already folded into the placements by the model's reduction.
:func:`joint_placements` evaluates it for a batch (N, dof) in one compiled call, giving
every joint's world placement (N, J, 4, 4); :func:`sphere_centres` places the covering
spheres of the bodies (each in its parent joint's frame) from those placements, in the
(S, 3, N) layout the collision filter reads.

Each joint's world placement is ``parent @ placement @ motion(q)``, with the base's motion
a rotation about z by ``theta`` and a translation ``(x, y, 0)``, a revolute joint's by
Rodrigues' formula ``I + sin(q) K + (1 - cos(q)) K^2`` (``K`` the axis' cross-product
matrix), a prismatic one's a translation ``q * axis``, exactly as pinocchio's joint models.
The products are written out in plain loops, so their rounding does not depend on which SIMD
kernels a CPU's BLAS picks. :meth:`hsplan.robot.model.RobotModel.joint_placements_reference`
is the numpy reference and pinocchio the ground truth; the tests compare all three.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    import pinocchio as pin

#: Joint kinds of a compiled chain.
WORLD, PLANAR, REVOLUTE, PRISMATIC = 0, 1, 2, 3


@dataclass(frozen=True)
class Chain:
    """A robot's planned chain as flat arrays (joint 0 is the world, joint 1 the base)."""

    parents: np.ndarray  #: (J,) parent joint of each joint (-1 for the world)
    placements: np.ndarray  #: (J, 4, 4) each joint's placement in its parent's frame
    kinds: np.ndarray  #: (J,) WORLD, PLANAR, REVOLUTE or PRISMATIC
    axes: np.ndarray  #: (J, 3) unit axis of a revolute or prismatic joint (joint frame)
    columns: np.ndarray  #: (J,) the configuration column of an arm joint (-1 otherwise)

    @classmethod
    def of(
        cls,
        model: pin.Model,
        arm: list[tuple[int, str, np.ndarray]],
    ) -> Chain:
        """The chain of the reduced ``model`` whose arm joints are ``arm``: per planned arm
        joint (in configuration order) its joint index, kind ("revolute", "continuous" or
        "prismatic") and unit axis. Every other joint but the world and the base is fixed."""
        n = model.njoints
        parents = np.array([int(model.parents[j]) for j in range(n)], dtype=np.int64)
        parents[0] = -1
        placements = np.array([model.jointPlacements[j].homogeneous for j in range(n)])
        kinds = np.zeros(n, dtype=np.int64)
        axes = np.zeros((n, 3))
        columns = np.full(n, -1, dtype=np.int64)
        kinds[1] = PLANAR
        for i, (joint, kind, axis) in enumerate(arm):
            kinds[joint] = PRISMATIC if kind == "prismatic" else REVOLUTE
            axes[joint] = axis
            columns[joint] = 3 + i
        if n - 2 != len(arm):
            raise ValueError(f"the reduced model has {n - 2} joints below the base, not {len(arm)}")
        return cls(parents, placements, kinds, axes, columns)

    def joint_placements(self, qs: np.ndarray) -> np.ndarray:
        """World placements (N, J, 4, 4) of every joint for configurations ``qs`` (N, dof)."""
        qs = np.ascontiguousarray(np.atleast_2d(qs), dtype=np.float64)
        return placements_kernel(
            qs, self.parents, self.placements, self.kinds, self.axes, self.columns
        )


def sphere_centres(placements: np.ndarray, local: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """World centres (S, 3, N) [m] of spheres at ``local`` (S, 3) in the frames of
    ``joints`` (S,), for joint placements (N, J, 4, 4)."""
    return _centres(np.ascontiguousarray(placements), np.ascontiguousarray(local), joints)


@njit(cache=True)
def _motion(kind: int, axis: np.ndarray, value: float, out: np.ndarray) -> None:  # pragma: no cover
    """The joint's motion (4, 4) at ``value`` into ``out`` (revolute or prismatic)."""
    for r in range(4):
        for c in range(4):
            out[r, c] = 1.0 if r == c else 0.0
    if kind == PRISMATIC:
        for r in range(3):
            out[r, 3] = value * axis[r]
        return
    s, v = np.sin(value), 1.0 - np.cos(value)
    x, y, z = axis[0], axis[1], axis[2]
    # I + s K + v K^2 with K = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    out[0, 0] += v * (-(y * y) - z * z)
    out[0, 1] += s * -z + v * (x * y)
    out[0, 2] += s * y + v * (x * z)
    out[1, 0] += s * z + v * (x * y)
    out[1, 1] += v * (-(x * x) - z * z)
    out[1, 2] += s * -x + v * (y * z)
    out[2, 0] += s * -y + v * (x * z)
    out[2, 1] += s * x + v * (y * z)
    out[2, 2] += v * (-(x * x) - y * y)


@njit(cache=True)
def _product(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out = a @ b`` for rigid transforms (4, 4): the last row stays (0, 0, 0, 1)."""
    for r in range(3):
        for c in range(4):
            total = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]
            out[r, c] = total + a[r, 3] if c == 3 else total
    out[3, 0] = out[3, 1] = out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(cache=True)
def placements_kernel(qs, parents, placements, kinds, axes, columns):  # pragma: no cover
    n, joints = qs.shape[0], parents.shape[0]
    out = np.empty((n, joints, 4, 4))
    motion = np.empty((4, 4))
    local = np.empty((4, 4))
    for k in range(n):
        for r in range(4):
            for c in range(4):
                out[k, 0, r, c] = 1.0 if r == c else 0.0
        for j in range(1, joints):
            if kinds[j] == PLANAR:
                c_t, s_t = np.cos(qs[k, 2]), np.sin(qs[k, 2])
                for r in range(4):
                    for c in range(4):
                        motion[r, c] = 1.0 if r == c else 0.0
                motion[0, 0], motion[0, 1], motion[1, 0], motion[1, 1] = c_t, -s_t, s_t, c_t
                motion[0, 3], motion[1, 3] = qs[k, 0], qs[k, 1]
                _product(placements[j], motion, local)
            elif kinds[j] == WORLD:
                local[:] = placements[j]
            else:
                _motion(kinds[j], axes[j], qs[k, columns[j]], motion)
                _product(placements[j], motion, local)
            _product(out[k, parents[j]], local, out[k, j])
    return out


@njit(cache=True)
def _centres(placements, local, joints):  # pragma: no cover
    n, s = placements.shape[0], local.shape[0]
    out = np.empty((s, 3, n))
    for i in range(s):
        j = joints[i]
        x, y, z = local[i, 0], local[i, 1], local[i, 2]
        for k in range(n):
            frame = placements[k, j]
            for r in range(3):
                out[i, r, k] = frame[r, 0] * x + frame[r, 1] * y + frame[r, 2] * z + frame[r, 3]
    return out
