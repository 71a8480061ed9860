"""Triangle meshes for the viewer: reading coal geometry, decimation, normals, merged boxes.

Decimation is vertex clustering (Rossignac and Borrel, 1993): vertices in the same cube of
edge ``cell`` merge into their mean, and triangles that collapse are dropped. It keeps every
feature larger than the cell, costs one pass of numpy, and makes the TIAGo's 106,000 visual
triangles a file that can be mailed.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np

#: Default cluster edge [m]: finer than anything the replay is meant to show.
DECIMATION_CELL = 0.004


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (n, 3) [m] and triangles (m, 3) of vertex indices."""

    vertices: np.ndarray
    triangles: np.ndarray

    def __len__(self) -> int:
        return len(self.triangles)


def is_mesh(geometry: object) -> bool:
    """Whether ``geometry`` is a coal BVH model with triangles (a loaded mesh file)."""
    return isinstance(geometry, coal.BVHModelBase) and geometry.num_tris > 0


def mesh_of(geometry: coal.BVHModelBase) -> TriangleMesh:
    """The triangles of a coal BVH model."""
    vertices = np.asarray(geometry.vertices(), dtype=np.float64).reshape(-1, 3)
    triangles = np.empty((geometry.num_tris, 3), dtype=np.int64)
    for i in range(geometry.num_tris):
        t = geometry.tri_indices(i)
        triangles[i] = (t[0], t[1], t[2])
    return TriangleMesh(vertices, triangles)


def decimate(mesh: TriangleMesh, cell: float = DECIMATION_CELL) -> TriangleMesh:
    """The mesh with vertices clustered on a grid of edge ``cell`` [m] (see the module)."""
    if cell <= 0 or not len(mesh):
        return mesh
    keys = np.floor(mesh.vertices / cell).astype(np.int64)
    _, cluster, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, cluster, mesh.vertices)
    vertices = sums / counts[:, None]
    triangles = cluster[mesh.triangles]
    a, b, c = triangles.T
    triangles = triangles[(a != b) & (b != c) & (a != c)]
    # The same triangle left twice (two that collapsed onto each other) is drawn once.
    _, first = np.unique(np.sort(triangles, axis=1), axis=0, return_index=True)
    triangles = triangles[np.sort(first)]
    used, compact = np.unique(triangles, return_inverse=True)
    return TriangleMesh(vertices[used], compact.reshape(-1, 3))


def vertex_normals(mesh: TriangleMesh) -> np.ndarray:
    """Unit area-weighted vertex normals (n, 3) (zero-area neighbourhoods get +z)."""
    v = mesh.vertices
    a, b, c = (v[mesh.triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, mesh.triangles[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), normals.shape)
    return np.where(length > 1e-12, normals / np.maximum(length, 1e-12), up)


# Each face of a unit cube [0, 1]^3 as 4 corners (counter-clockwise seen from outside), and
# the face's outward normal. The bottom face is left out: boxes stand on the floor.
_FACES = (
    ((0, 0, 1), ((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))),
    ((1, 0, 0), ((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1))),
    ((-1, 0, 0), ((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0))),
    ((0, 1, 0), ((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0))),
    ((0, -1, 0), ((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1))),
)


def merged_boxes(
    low: np.ndarray, high: np.ndarray, colors: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Axis-aligned boxes [low, high] (k, 3) as one mesh without bottoms: positions and
    normals (20 k, 3), RGB colours per vertex (20 k, 3) and triangles (10 k, 3)."""
    corners = np.array([c for _, quad in _FACES for c in quad], dtype=float)  # (20, 3)
    normals = np.repeat(np.array([n for n, _ in _FACES], dtype=float), 4, axis=0)
    span = (high - low)[:, None, :]
    positions = low[:, None, :] + corners[None] * span  # (k, 20, 3)
    quads = 4 * np.arange(len(_FACES))[:, None, None] + np.array([[0, 1, 2], [0, 2, 3]])
    local = quads.reshape(-1, 3)  # (10, 3)
    triangles = local[None] + 20 * np.arange(len(low))[:, None, None]
    k = len(low)
    return (
        positions.reshape(-1, 3),
        np.tile(normals, (k, 1)),
        np.repeat(colors, 20, axis=0),
        triangles.reshape(-1, 3),
    )


def voxel_mesh(voxels: np.ndarray) -> TriangleMesh:
    """The outer faces of equal-size voxels (V, 2, 3) of (lower, upper) corners [m] as
    triangles: a face shared by two voxels is left out, so a scanned wall is drawn by its
    surface."""
    voxels = np.asarray(voxels, dtype=np.float64).reshape(-1, 2, 3)
    if not len(voxels):
        return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    edge = float(voxels[0, 1, 0] - voxels[0, 0, 0])
    keys = np.round(voxels[:, 0] / edge).astype(np.int64)
    shift = keys.min(axis=0)
    span = keys.max(axis=0) - shift + 3

    def code(k: np.ndarray) -> np.ndarray:
        k = k - shift + 1
        return (k[:, 0] * span[1] + k[:, 1]) * span[2] + k[:, 2]

    present = np.sort(code(keys))
    vertices, triangles = [], []
    count = 0
    # Per axis and side: the voxels whose neighbour there is empty, and that face's corners.
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        for side in (0, 1):
            step = np.zeros(3, dtype=np.int64)
            step[axis] = 1 if side else -1
            neighbour = code(keys + step)
            where = np.searchsorted(present, neighbour).clip(0, len(present) - 1)
            open_face = present[where] != neighbour
            lower, upper = voxels[open_face, 0], voxels[open_face, 1]
            corners = np.repeat(lower[:, None, :], 4, axis=1)
            corners[:, :, axis] = (upper if side else lower)[:, None, axis]
            corners[:, 1, u] = upper[:, u]
            corners[:, 2, u] = upper[:, u]
            corners[:, 2, v] = upper[:, v]
            corners[:, 3, v] = upper[:, v]
            base = count + 4 * np.arange(len(lower))[:, None]
            triangles.append(
                np.concatenate([base + np.array([0, 1, 2]), base + np.array([0, 2, 3])])
            )
            vertices.append(corners.reshape(-1, 3))
            count += 4 * len(lower)
    return TriangleMesh(np.concatenate(vertices), np.concatenate(triangles).astype(np.int64))
