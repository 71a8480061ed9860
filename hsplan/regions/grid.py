"""The 3D base grid R of Sec. IV-A: x and y cells [m], theta cells [rad]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsplan.limits import check_grid


@dataclass(frozen=True)
class BaseGrid:
    """Cells over x in [x0, x0 + nx dx), y likewise, theta in [-pi, pi) in nt cells."""

    x0: float
    y0: float
    resolution: float  #: cell edge in x and y [m]
    nx: int
    ny: int
    nt: int  #: heading cells over [-pi, pi)

    @classmethod
    def cover(
        cls,
        x: tuple[float, float],
        y: tuple[float, float],
        resolution: float,
        theta_resolution: float,
    ) -> BaseGrid:
        """The grid covering the workspace x, y [m] with cells of the given sizes."""
        nx = max(1, int(np.ceil((x[1] - x[0]) / resolution - 1e-9)))
        ny = max(1, int(np.ceil((y[1] - y[0]) / resolution - 1e-9)))
        nt = max(1, round(2 * np.pi / theta_resolution))
        check_grid(
            (nx, ny, nt),
            "base grid over the workspace",
            "use a coarser region_resolution / region_theta_resolution or a smaller workspace",
        )
        return cls(float(x[0]), float(y[0]), float(resolution), nx, ny, nt)

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.nx, self.ny, self.nt)

    @property
    def theta_resolution(self) -> float:
        return 2 * np.pi / self.nt

    @property
    def size(self) -> int:
        return self.nx * self.ny * self.nt

    def centers(self) -> np.ndarray:
        """Cell centres (nx, ny, nt, 3) as (x, y, theta)."""
        xs = self.x0 + self.resolution * (np.arange(self.nx) + 0.5)
        ys = self.y0 + self.resolution * (np.arange(self.ny) + 0.5)
        ts = -np.pi + self.theta_resolution * (np.arange(self.nt) + 0.5)
        return np.stack(np.meshgrid(xs, ys, ts, indexing="ij"), axis=-1)

    def cell_of(self, poses: np.ndarray) -> np.ndarray:
        """Integer cell indices (N, 3) of base poses (N, 3); clipped into the grid."""
        poses = np.atleast_2d(poses)
        i = np.floor((poses[:, 0] - self.x0) / self.resolution)
        j = np.floor((poses[:, 1] - self.y0) / self.resolution)
        k = np.floor((np.mod(poses[:, 2] + np.pi, 2 * np.pi)) / self.theta_resolution)
        idx = np.column_stack([i, j, k]).astype(int)
        return np.clip(idx, 0, np.array(self.shape) - 1)

    def sample_in(self, cells: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One uniform base pose (x, y, theta) inside each cell (N, 3) of indices."""
        cells = np.atleast_2d(cells)
        return self.poses_at(cells, rng.random((len(cells), 3)))

    def poses_at(self, cells: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Base poses (..., 3) at fractions ``u`` (..., 3) in [0, 1) of cells (N, 3) of
        indices along each axis (``u`` broadcasts against the cells: 0.5 is the centre)."""
        x = self.x0 + self.resolution * (cells[:, 0] + u[..., 0])
        y = self.y0 + self.resolution * (cells[:, 1] + u[..., 1])
        t = -np.pi + self.theta_resolution * (cells[:, 2] + u[..., 2])
        return np.stack([x, y, t], axis=-1)


def planar_poses(base: np.ndarray) -> np.ndarray:
    """4x4 world poses (N, 4, 4) of base poses (N, 3) = (x, y, theta)."""
    base = np.atleast_2d(base)
    out = np.zeros((len(base), 4, 4))
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2] = out[:, 3, 3] = 1.0
    out[:, 0, 3], out[:, 1, 3] = base[:, 0], base[:, 1]
    return out


def target_in_base(base: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The world pose ``target`` (4x4) seen from each base pose (N, 3): T_base^-1 T_target."""
    frames = planar_poses(base)
    rot_t = np.transpose(frames[:, :3, :3], (0, 2, 1))
    out = np.zeros((len(frames), 4, 4))
    out[:, :3, :3] = rot_t @ target[:3, :3]
    out[:, :3, 3] = np.einsum("nij,nj->ni", rot_t, target[:3, 3] - frames[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out
