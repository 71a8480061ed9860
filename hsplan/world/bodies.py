"""Sphere covers of all robot bodies, laid out for batched numpy evaluation."""

from __future__ import annotations

import numpy as np

from hsplan.robot.kinematics import sphere_centres


class BodySpheres:
    """Spheres of every robot body in the bodies' parent-joint frames.

    Storage is sorted by parent joint (then body), so that each joint's spheres are one
    contiguous block and each body's spheres are contiguous too. ``order[k]`` is the body
    stored k-th; per-body results of :meth:`reduce` come in that order.
    """

    def __init__(self, covers: list[tuple[np.ndarray, np.ndarray]], parents: np.ndarray) -> None:
        self.order = np.argsort(parents, kind="stable")
        self.local = np.concatenate([covers[b][0] for b in self.order]).reshape(-1, 3)
        self.radius = np.concatenate([covers[b][1] for b in self.order])
        counts = np.array([len(covers[b][1]) for b in self.order])
        self.segment_starts = np.cumsum(counts) - counts  #: per stored body
        self.body = np.repeat(self.order, counts)  #: body of each sphere
        self.joint = parents[self.body]  #: parent joint of each sphere
        self.counts = np.zeros(len(covers), dtype=int)  #: per body id
        self.starts = np.zeros(len(covers), dtype=int)  #: per body id
        self.counts[self.order] = counts
        self.starts[self.order] = self.segment_starts
        # Per joint: its block of spheres and their homogeneous local coordinates (x, y, z, 1).
        joints, first = np.unique(self.joint, return_index=True)
        bounds = [*first.tolist(), len(self.radius)]
        self._blocks = [
            (
                int(j),
                bounds[i],
                bounds[i + 1],
                np.hstack(
                    [self.local[bounds[i] : bounds[i + 1]], np.ones((bounds[i + 1] - bounds[i], 1))]
                ),
            )
            for i, j in enumerate(joints)
        ]

    def __len__(self) -> int:
        return len(self.radius)

    def of_body(self, body: int) -> np.ndarray:
        """Storage indices of one body's spheres."""
        return np.arange(self.starts[body], self.starts[body] + self.counts[body])

    def world(self, placements: np.ndarray) -> np.ndarray:
        """World centres in (S, 3, N) layout for joint placements (N, J, 4, 4) [m].

        Configurations on the last axis make gathers of spheres contiguous copies. Compiled
        (:func:`hsplan.robot.kinematics.sphere_centres`); :meth:`world_reference` is its
        numpy reference.
        """
        return sphere_centres(placements, self.local, self.joint)

    def world_reference(self, placements: np.ndarray) -> np.ndarray:
        """:meth:`world` in numpy, by BLAS products.

        Configurations on the last axis make gathers of spheres contiguous copies, which
        numpy does far faster than gathers on an inner axis. Each joint's block is one small
        matrix product (spheres, 4) @ (4, 3 N): far faster than elementwise numpy, and small
        enough that OpenBLAS never spreads it over threads (which, on a busy machine, costs
        more than it saves).
        """
        n = len(placements)
        out = np.empty((len(self.radius), 3 * n))
        for joint, start, stop, local_h in self._blocks:
            frame = placements[:, joint, :3, :].transpose(2, 1, 0).reshape(4, 3 * n)
            np.matmul(local_h, frame, out=out[start:stop])
        return out.reshape(len(self.radius), 3, n)

    def reduce(self, hits: np.ndarray) -> np.ndarray:
        """Any-hit per stored body: (S, ...) -> (bodies, ...), rows in ``order``."""
        return np.logical_or.reduceat(hits, self.segment_starts, axis=0)


def transform_points(frames: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Apply homogeneous transforms (..., 4, 4) to points (..., 3), broadcasting."""
    # Column by column: numpy's batched tiny matmuls and einsum are slower here.
    return (
        frames[..., :3, 0] * local[..., 0, None]
        + frames[..., :3, 1] * local[..., 1, None]
        + frames[..., :3, 2] * local[..., 2, None]
        + frames[..., :3, 3]
    )
