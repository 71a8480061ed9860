"""Target regions: the end-effector poses a goal accepts, and how to draw them.

A scene's goal is one pose, or a region around it:

- a box of positions around the pose's position (``tolerance.position``, half-widths along the
  world's axes) and any orientation within an angle of the pose's (``tolerance.rotation``);
- any turn about a world axis (``free_axis``): the pose carried round the axis, which passes
  through ``free_axis.point`` (default: the pose's position). A cylinder grasped from any
  side: the vertical axis through the cylinder's;
- alternative poses (other grasps), each with the same tolerances and free axis.

A pose is in the region when it is within the tolerances of one alternative turned about the
axis by some angle. :meth:`TargetRegion.representatives` are the poses inverse reachability is
computed for (each alternative, and :data:`AXIS_TURNS` turns about a free axis);
:meth:`TargetRegion.draw` draws a pose near one of them, with the planar motion that carries
base poses reaching that representative to base poses reaching the drawn pose (exact for a
vertical free axis and for horizontal offsets; a tilt or a height offset is left to IK).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsplan.config.scene import Goal, Tolerance

#: Turns about a free axis that inverse reachability and region identification look at.
AXIS_TURNS = 8
#: Angles [rad] :meth:`TargetRegion.error` tries about a free axis before refining the best.
_ERROR_GRID = 720


def axis_rotation(axis: np.ndarray, angle: float | np.ndarray) -> np.ndarray:
    """The rotation(s) by ``angle`` [rad] about the unit ``axis`` (Rodrigues): (3, 3), or
    (n, 3, 3) for n angles."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    a = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(a) * k + (1.0 - np.cos(a)) * (k @ k)


def _angles(rotations: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] of each of (..., 3, 3)."""
    trace = np.trace(rotations, axis1=-2, axis2=-1)
    return np.arccos(np.clip(0.5 * (trace - 1.0), -1.0, 1.0))


@dataclass(frozen=True)
class TargetRegion:
    """The end-effector poses a goal accepts (see the module docstring)."""

    poses: np.ndarray  #: (a, 4, 4) the pose and its alternatives, world frame
    box: np.ndarray  #: (3,) half-widths of the positions accepted around each [m]
    rotation: float  #: orientations accepted within this angle of each [rad]
    axis: np.ndarray | None = None  #: (3,) unit world axis of free turns
    point: np.ndarray | None = None  #: (3,) a point of the axis (None: each pose's position)

    @classmethod
    def exact(cls, pose: np.ndarray) -> TargetRegion:
        """The region of one pose."""
        return cls(np.asarray(pose, dtype=float)[None], np.zeros(3), 0.0)

    @property
    def is_exact(self) -> bool:
        """Whether the region is one pose."""
        return (
            len(self.poses) == 1 and not self.box.any() and self.rotation == 0 and self.axis is None
        )

    @property
    def nominal(self) -> np.ndarray:
        """The scene's own pose (the first): what regions are reported around."""
        return self.poses[0]

    @property
    def turns(self) -> int:
        """Representatives per alternative."""
        return AXIS_TURNS if self.axis is not None else 1

    def _pivot(self, pose: np.ndarray) -> np.ndarray:
        return self.point if self.point is not None else pose[:3, 3]

    def turned(self, pose: np.ndarray, angle: float) -> np.ndarray:
        """``pose`` carried round the free axis by ``angle`` [rad]."""
        if self.axis is None or angle == 0:
            return pose.copy()
        turn = axis_rotation(self.axis, angle)
        pivot = self._pivot(pose)
        out = pose.copy()
        out[:3, :3] = turn @ pose[:3, :3]
        out[:3, 3] = pivot + turn @ (pose[:3, 3] - pivot)
        return out

    def representatives(self) -> list[np.ndarray]:
        """The poses inverse reachability looks at: every alternative, and with a free axis
        each carried round it by k / AXIS_TURNS of a turn."""
        return [
            self.turned(pose, 2 * np.pi * k / self.turns)
            for pose in self.poses
            for k in range(self.turns)
        ]

    def draw(
        self, rng: np.random.Generator, representative: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A pose of the region near representative ``representative``, the planar motion
        (dx, dy, dtheta) that carries base poses reaching the representative to base poses
        reaching it (turn by dtheta about the pivot, then shift by dx, dy), and that pivot
        (x, y)."""
        alternative = self.poses[representative // self.turns]
        angle = 2 * np.pi * (representative % self.turns) / self.turns
        turn = 0.0
        if self.axis is not None:  # anywhere within the representative's share of the turn
            turn = float(rng.uniform(-np.pi, np.pi) / self.turns)
        pose = self.turned(alternative, angle + turn)
        pivot = self._pivot(alternative)[:2].copy()
        offset = rng.uniform(-self.box, self.box) if self.box.any() else np.zeros(3)
        pose[:3, 3] += offset
        if self.rotation > 0:
            direction = rng.normal(size=3)
            direction /= max(float(np.linalg.norm(direction)), 1e-12)
            # Uniform over the ball of rotation vectors of length <= rotation.
            small = self.rotation * float(rng.random()) ** (1.0 / 3.0)
            pose[:3, :3] = axis_rotation(direction, small) @ pose[:3, :3]
        vertical = self.axis is not None and abs(self.axis[2]) > 1 - 1e-9
        dtheta = turn * float(np.sign(self.axis[2])) if vertical and self.axis is not None else 0.0
        return pose, np.array([offset[0], offset[1], dtheta]), pivot

    def error(self, pose: np.ndarray) -> tuple[float, float, int]:
        """How far ``pose`` lies outside the region: position [m] and rotation [rad] beyond the
        tolerances, for the alternative (and turn) that fits it best, and that alternative's
        index. (0, 0, i): inside."""
        best = (np.inf, np.inf, 0)
        for i, target in enumerate(self.poses):
            position, rotation = self._fit(pose, target)
            if max(position / 1e-3, rotation / 1e-2) < max(best[0] / 1e-3, best[1] / 1e-2):
                best = (position, rotation, i)
        return best

    def _outside(self, pose: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and rotation beyond the tolerances of ``pose`` against (n, 4, 4) targets."""
        outside = np.maximum(np.abs(pose[:3, 3] - targets[:, :3, 3]) - self.box, 0.0)
        relative = pose[:3, :3] @ np.transpose(targets[:, :3, :3], (0, 2, 1))
        return np.linalg.norm(outside, axis=1), np.maximum(_angles(relative) - self.rotation, 0.0)

    def _fit(self, pose: np.ndarray, target: np.ndarray) -> tuple[float, float]:
        if self.axis is None:
            position, rotation = self._outside(pose, target[None])
            return float(position[0]), float(rotation[0])
        # The best turn: a grid over the full turn, then finer grids about the best angle.
        angles = np.linspace(-np.pi, np.pi, _ERROR_GRID, endpoint=False)
        step = angles[1] - angles[0]
        for _ in range(4):
            turns = axis_rotation(self.axis, angles)
            pivot = self._pivot(target)
            targets = np.repeat(target[None], len(angles), axis=0)
            targets[:, :3, :3] = turns @ target[:3, :3]
            targets[:, :3, 3] = pivot + (turns @ (target[:3, 3] - pivot))
            position, rotation = self._outside(pose, targets)
            k = int(np.argmin(np.maximum(position / 1e-3, rotation / 1e-2)))
            angles = angles[k] + np.linspace(-step, step, 41)
            step = angles[1] - angles[0]
        return float(position[k]), float(rotation[k])


def target_region(goal: Goal) -> TargetRegion:
    """The poses a scene's goal accepts."""
    poses = np.stack([goal.pose(), *(a.pose() for a in goal.alternatives)])
    tolerance = goal.tolerance or Tolerance()
    axis = point = None
    if goal.free_axis is not None:
        axis = np.asarray(goal.free_axis.direction, dtype=float)
        axis = axis / np.linalg.norm(axis)
        if goal.free_axis.point is not None:
            point = np.asarray(goal.free_axis.point, dtype=float)
    return TargetRegion(
        poses, np.asarray(tolerance.position, dtype=float), tolerance.rotation, axis, point
    )
