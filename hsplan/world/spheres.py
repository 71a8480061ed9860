"""Conservative sphere covers of collision geometry.

A cover is a set of spheres whose union contains the geometry: if no sphere of a cover
touches a shape, neither does the geometry. The collision checker uses covers to skip exact
mesh checks that cannot find a contact; they never decide that something collides.
"""

from __future__ import annotations

import hashlib

import coal
import numpy as np
from numba import njit

#: Covers of the meshes seen so far, in their own frame, by mesh content and radius bound.
_MESH_COVERS: dict[tuple[bytes, float], tuple[np.ndarray, np.ndarray]] = {}
_MESH_COVERS_SIZE = 512


def cover_triangles(triangles: np.ndarray, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering every triangle of a surface mesh.

    ``triangles`` has shape (m, 3, 3) [m]. Triangles larger than ``max_radius`` are split
    first; then groups of triangles are bisected along their longest extent until each
    group's bounding sphere (AABB centre, radius to the farthest vertex) has a radius of at
    most ``max_radius``. Each sphere contains all vertices of its triangles, hence (by
    convexity) the triangles. Returns centres (k, 3) and radii (k,). The bisection is
    compiled (:func:`_bisect`); :func:`cover_triangles_reference` is the same in numpy.
    """
    tris = _subdivide(np.asarray(triangles, dtype=float), max_radius)
    if not len(tris):
        return np.zeros((0, 3)), np.zeros(0)
    return _bisect(np.ascontiguousarray(tris), float(max_radius))


def cover_triangles_reference(
    triangles: np.ndarray, max_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering every triangle of a surface mesh.

    ``triangles`` has shape (m, 3, 3) [m]. Triangles larger than ``max_radius`` are split
    first; then groups of triangles are bisected along their longest extent until each
    group's bounding sphere (AABB centre, radius to the farthest vertex) has a radius of at
    most ``max_radius``. Each sphere contains all vertices of its triangles, hence (by
    convexity) the triangles. Returns centres (k, 3) and radii (k,). The tests' oracle of
    :func:`cover_triangles`.
    """
    tris = _subdivide(np.asarray(triangles, dtype=float), max_radius)
    centers: list[np.ndarray] = []
    radii: list[float] = []
    stack = [tris]
    while stack:
        group = stack.pop()
        points = group.reshape(-1, 3)
        lo, hi = points.min(axis=0), points.max(axis=0)
        center = 0.5 * (lo + hi)
        radius = float(np.linalg.norm(points - center, axis=1).max())
        if radius <= max_radius or len(group) == 1:
            centers.append(center)
            radii.append(radius)
            continue
        axis = int(np.argmax(hi - lo))
        keys = group.mean(axis=1)[:, axis]
        left = keys <= center[axis]
        if left.all() or not left.any():  # degenerate spread: fall back to a median split
            left = np.zeros(len(group), dtype=bool)
            left[np.argsort(keys, kind="stable")[: len(group) // 2]] = True
        stack.extend((group[left], group[~left]))
    return np.asarray(centers), np.asarray(radii)


@njit(cache=True)
def _bisect(tris: np.ndarray, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cover_triangles_reference`'s loop on index ranges of one permutation: a group
    is a range, split stably (each side keeps its order), the left side pushed first."""
    m = len(tris)
    perm = np.arange(m)
    spare = np.empty(m, dtype=np.int64)
    keys = np.empty(m)
    centers = np.empty((2 * m, 3))
    radii = np.empty(2 * m)
    stack = np.empty((2 * m + 2, 2), dtype=np.int64)
    stack[0, 0], stack[0, 1] = 0, m
    top = 1
    count = 0
    lo = np.empty(3)
    hi = np.empty(3)
    center = np.empty(3)
    while top:
        top -= 1
        begin, end = stack[top, 0], stack[top, 1]
        lo[:] = np.inf
        hi[:] = -np.inf
        for i in range(begin, end):
            for v in range(3):
                for a in range(3):
                    x = tris[perm[i], v, a]
                    lo[a] = min(lo[a], x)
                    hi[a] = max(hi[a], x)
        for a in range(3):
            center[a] = 0.5 * (lo[a] + hi[a])
        radius = 0.0
        for i in range(begin, end):
            for v in range(3):
                dx = tris[perm[i], v, 0] - center[0]
                dy = tris[perm[i], v, 1] - center[1]
                dz = tris[perm[i], v, 2] - center[2]
                radius = max(radius, np.sqrt(dx * dx + dy * dy + dz * dz))
        if radius <= max_radius or end - begin == 1:
            centers[count] = center
            radii[count] = radius
            count += 1
            continue
        axis = 0
        for a in range(1, 3):
            if hi[a] - lo[a] > hi[axis] - lo[axis]:
                axis = a
        n_left = 0
        for i in range(begin, end):
            t = perm[i]
            keys[i] = (tris[t, 0, axis] + tris[t, 1, axis] + tris[t, 2, axis]) / 3.0
            if keys[i] <= center[axis]:
                n_left += 1
        size = end - begin
        if n_left == 0 or n_left == size:  # degenerate spread: a median split
            order = np.argsort(keys[begin:end], kind="mergesort")
            left = np.zeros(size, dtype=np.bool_)
            left[order[: size // 2]] = True
            n_left = size // 2
        else:
            left = np.empty(size, dtype=np.bool_)
            for i in range(begin, end):
                left[i - begin] = keys[i] <= center[axis]
        a_at, b_at = begin, begin + n_left
        for i in range(begin, end):
            if left[i - begin]:
                spare[a_at] = perm[i]
                a_at += 1
            else:
                spare[b_at] = perm[i]
                b_at += 1
        perm[begin:end] = spare[begin:end]
        stack[top, 0], stack[top, 1] = begin, begin + n_left
        stack[top + 1, 0], stack[top + 1, 1] = begin + n_left, end
        top += 2
    return centers[:count].copy(), radii[:count].copy()


def _subdivide(tris: np.ndarray, max_edge: float) -> np.ndarray:
    """Split triangles (4-way, at edge midpoints) until no edge is longer than ``max_edge``."""
    out = []
    while len(tris):
        edges = np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2).max(axis=1)
        small = edges <= max_edge
        out.append(tris[small])
        big = tris[~small]
        if not len(big):
            break
        a, b, c = big[:, 0], big[:, 1], big[:, 2]
        ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
        tris = np.concatenate(
            [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        )
    return np.concatenate(out) if out else tris


def cover_box(half: np.ndarray, max_radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a solid box of half extents ``half``, centred at the origin."""
    side = 2.0 * max_radius / np.sqrt(3.0)
    counts = np.maximum(1, np.ceil(2.0 * half / side).astype(int))
    cell = 2.0 * half / counts
    axes = [(-half[i] + cell[i] * (np.arange(counts[i]) + 0.5)) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid, np.full(len(grid), 0.5 * float(np.linalg.norm(cell)))


def cover_segment(
    half_length: float, radius: float, max_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a solid cylinder (or capsule) along z, centred at the origin."""
    if radius >= max_radius:
        slab = max(1e-3, 0.5 * radius)
    else:
        slab = np.sqrt(max_radius**2 - radius**2)
    count = max(1, int(np.ceil(half_length / slab)))
    h = half_length / count
    z = -half_length + h * (2 * np.arange(count) + 1)
    centers = np.column_stack([np.zeros(count), np.zeros(count), z])
    return centers, np.full(count, float(np.hypot(radius, h)))


def cover_geometry(
    geometry: coal.CollisionGeometry, placement: np.ndarray, max_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Covering spheres of a coal geometry, expressed in the frame ``placement`` maps from.

    ``placement`` (4x4) is the pose of the geometry in its parent frame (the pinocchio
    GeometryObject placement). Meshes are covered triangle by triangle; boxes, spheres,
    cylinders and capsules as solids; anything else by its bounding sphere.
    """
    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.asarray(geometry.vertices(), dtype=float)
        tris = np.array(
            [[geometry.tri_indices(i)[k] for k in range(3)] for i in range(geometry.num_tris)]
        )
        # Robots repeat meshes (left and right arm, four fingers): cover each one once.
        key = (hashlib.sha1(vertices.tobytes() + tris.tobytes()).digest(), float(max_radius))
        if key not in _MESH_COVERS:
            if len(_MESH_COVERS) >= _MESH_COVERS_SIZE:
                _MESH_COVERS.pop(next(iter(_MESH_COVERS)))
            _MESH_COVERS[key] = cover_triangles(vertices[tris], max_radius)
        centers, radii = _MESH_COVERS[key]
    elif isinstance(geometry, coal.Box):
        centers, radii = cover_box(np.asarray(geometry.halfSide), max_radius)
    elif isinstance(geometry, coal.Sphere):
        centers, radii = np.zeros((1, 3)), np.array([float(geometry.radius)])
    elif isinstance(geometry, coal.Cylinder):
        centers, radii = cover_segment(
            float(geometry.halfLength), float(geometry.radius), max_radius
        )
    elif isinstance(geometry, coal.Capsule):
        centers, radii = cover_segment(
            float(geometry.halfLength), float(geometry.radius), max_radius
        )
        radii = np.maximum(radii, float(geometry.radius))
        centers = np.vstack([centers, [[0, 0, -geometry.halfLength], [0, 0, geometry.halfLength]]])
        radii = np.concatenate([radii, [geometry.radius, geometry.radius]])
    else:
        geometry.computeLocalAABB()
        centers = np.asarray(geometry.aabb_center).reshape(1, 3)
        radii = np.array([float(geometry.aabb_radius)])
    world = centers @ placement[:3, :3].T + placement[:3, 3]
    # Pad by a hair so that round-off in the transforms never un-covers a touching contact.
    return world, radii + 1e-6


def group_spheres(
    centers: np.ndarray, radii: np.ndarray, max_radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bisect spheres into groups whose bounding spheres have radius <= ``max_radius``.

    Returns the group of every input sphere (n,) and each group's bounding sphere: centres
    (k, 3) and radii (k,); a bounding sphere contains all spheres of its group.
    """
    group = np.zeros(len(radii), dtype=int)
    out_c: list[np.ndarray] = []
    out_r: list[float] = []
    stack = [np.arange(len(radii))]
    while stack:
        idx = stack.pop()
        c, r = centers[idx], radii[idx]
        lo, hi = (c - r[:, None]).min(axis=0), (c + r[:, None]).max(axis=0)
        center = 0.5 * (lo + hi)
        radius = float((np.linalg.norm(c - center, axis=1) + r).max())
        if radius <= max_radius or len(idx) == 1:
            group[idx] = len(out_r)
            out_c.append(center)
            out_r.append(radius)
            continue
        axis = int(np.argmax(hi - lo))
        order = idx[np.argsort(c[:, axis], kind="stable")]
        half = len(order) // 2
        stack.extend((order[:half], order[half:]))
    return group, np.asarray(out_c).reshape(-1, 3), np.asarray(out_r)


def merge_spheres(
    centers: np.ndarray, radii: np.ndarray, max_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """A coarser cover of the union of spheres: the bounding spheres of :func:`group_spheres`.

    Each output sphere contains all input spheres of its group, so the result still covers
    whatever the input covered.
    """
    _, merged_c, merged_r = group_spheres(centers, radii, max_radius)
    return merged_c, merged_r
