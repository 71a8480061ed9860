"""Large geometry split into spatial chunks: point clouds as octrees, room-sized meshes.

The collision checker bounds each obstacle by a box for its pre-filter (:mod:`hsplan.world.
shapes`). A scan of a whole room as one obstacle would have the room as its box: every
robot body would go to the exact check against all of it at every state. Split into chunks
of about :data:`CHUNK` metres, each chunk is an obstacle of its own with a tight box, and
the pre-filter sends to coal only the chunks a body is near. The union of the chunks is the
geometry given, so the verdicts are unchanged, only cheaper.

- A point cloud becomes voxels of the obstacle's ``resolution`` on the world grid of
  multiples of it (octomap's grid: a voxel ``k`` spans ``[k res, (k + 1) res)``), each voxel
  holding a point solid. Every chunk of voxels is a coal octree (``coal.makeOctree`` of the
  voxel centres), exactly those voxels.
- A mesh of more than :data:`SPLIT_TRIANGLES` triangles is split by triangle centroid into
  chunks, each its own BVH; a smaller mesh stays whole, as before.
"""

from __future__ import annotations

import coal
import numpy as np

#: Chunk edge [m] of split geometry: about the size of a robot link, so that a body's
#: neighbourhood holds a few chunks.
CHUNK = 0.5
#: Meshes with more triangles than this are split into chunks.
SPLIT_TRIANGLES = 5_000


def voxel_keys(points: np.ndarray, resolution: float) -> np.ndarray:
    """Distinct integer voxel indices (V, 3) of the voxels holding ``points`` (N, 3)."""
    keys = np.floor(np.asarray(points, dtype=float) / resolution).astype(np.int64)
    return np.unique(keys, axis=0)


def _groups(cells: np.ndarray) -> list[np.ndarray]:
    """Row indices grouped by equal rows of the integer array ``cells`` (N, 3), groups in
    lexicographic order of the rows."""
    order = np.lexsort(cells.T[::-1])
    sorted_cells = cells[order]
    new = np.ones(len(order), dtype=bool)
    new[1:] = np.any(sorted_cells[1:] != sorted_cells[:-1], axis=1)
    return np.split(order, np.flatnonzero(new)[1:])


def octree_chunks(
    keys: np.ndarray, resolution: float
) -> list[tuple[coal.OcTree, np.ndarray, np.ndarray]]:
    """Voxels (V, 3) of indices as chunks: per chunk its octree and the world AABB (lower,
    upper) [m] of its voxels."""
    per_chunk = max(1, round(CHUNK / resolution))
    out = []
    for rows in _groups(np.floor_divide(keys, per_chunk)):
        chunk = keys[rows]
        centres = (chunk + 0.5) * resolution
        tree = coal.makeOctree(np.ascontiguousarray(centres), resolution)
        out.append((tree, chunk.min(axis=0) * resolution, (chunk.max(axis=0) + 1) * resolution))
    return out


def mesh_chunks(
    vertices: np.ndarray, triangles: np.ndarray
) -> list[tuple[coal.BVHModelOBBRSS, np.ndarray, np.ndarray]]:
    """A mesh (vertices (V, 3), triangles (T, 3) of indices) as chunks by triangle centroid:
    per chunk its BVH and the AABB (lower, upper) of its triangles, in the mesh's frame."""
    corners = vertices[triangles]  # (T, 3, 3)
    cells = np.floor(corners.mean(axis=1) / CHUNK).astype(np.int64)
    out = []
    for rows in _groups(cells):
        used, local = np.unique(triangles[rows], return_inverse=True)
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(rows), len(used))
        model.addVertices(np.ascontiguousarray(vertices[used]))
        model.addTriangles(np.ascontiguousarray(local.reshape(-1, 3)))
        model.endModel()
        points = corners[rows].reshape(-1, 3)
        out.append((model, points.min(axis=0), points.max(axis=0)))
    return out


def mesh_arrays(geometry: coal.BVHModelBase) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3) of a loaded mesh."""
    vertices = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    triangles = np.array(
        [[t[0], t[1], t[2]] for t in (geometry.tri_indices(i) for i in range(geometry.num_tris))],
        dtype=np.int64,
    ).reshape(-1, 3)
    return vertices, triangles
