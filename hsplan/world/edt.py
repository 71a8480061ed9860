"""The exact Euclidean distance transform of a 2-D grid, compiled.

The floor filter (:mod:`hsplan.world.floor`) needs, for every cell, the distance to the
nearest solid cell. ``scipy.ndimage.distance_transform_edt`` computes it, but importing
``scipy.ndimage`` costs about 0.2-0.4 s of every command that builds a problem, several times
what the transform itself takes; this module computes the same numbers with the algorithm of
Felzenszwalb and Huttenlocher ("Distance Transforms of Sampled Functions", 2012): a 1-D
lower envelope of parabolas along each column, then along each row of the result. Squared
distances between cell centres are integers, so both give exactly the same values (the tests
compare them on random grids).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def distance_to_solid(solid: np.ndarray) -> np.ndarray:
    """Distance in cells (nx, ny) from each cell's centre to the nearest solid cell's centre
    (0 on solid cells, inf everywhere if no cell is solid): ``distance_transform_edt(~solid)``.
    """
    solid = np.ascontiguousarray(solid, dtype=np.bool_)
    if solid.ndim != 2:
        raise ValueError("distance_to_solid takes a 2-D grid")
    if not solid.any():
        return np.full(solid.shape, np.inf)
    return _transform(solid)


@njit(cache=True)
def _envelope(f: np.ndarray, out: np.ndarray, v: np.ndarray, z: np.ndarray) -> None:
    """One line's squared distance transform: out[p] = min_q (p - q)^2 + f[q], skipping the
    q with infinite f (a line without a finite f gives inf everywhere)."""
    n = len(f)
    k = -1
    for q in range(n):
        if not np.isfinite(f[q]):
            continue
        fq = f[q] + q * q
        while k >= 0:
            s = (fq - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            if s <= z[k]:
                k -= 1
            else:
                break
        k += 1
        v[k] = q
        z[k] = (
            -np.inf
            if k == 0
            else (fq - (f[v[k - 1]] + v[k - 1] * v[k - 1])) / (2.0 * (q - v[k - 1]))
        )
    if k < 0:
        for p in range(n):
            out[p] = np.inf
        return
    j = 0
    for p in range(n):
        while j < k and z[j + 1] < p:
            j += 1
        d = p - v[j]
        out[p] = d * d + f[v[j]]


@njit(cache=True)
def _transform(solid: np.ndarray) -> np.ndarray:
    nx, ny = solid.shape
    columns = np.empty((nx, ny))
    size = max(nx, ny)
    v = np.empty(size, dtype=np.int64)
    z = np.empty(size)
    line = np.empty(size)
    out = np.empty(size)
    for y in range(ny):  # along x, for every y
        for x in range(nx):
            line[x] = 0.0 if solid[x, y] else np.inf
        _envelope(line[:nx], out[:nx], v, z)
        for x in range(nx):
            columns[x, y] = out[x]
    result = np.empty((nx, ny))
    for x in range(nx):  # then along y
        _envelope(columns[x], out[:ny], v, z)
        for y in range(ny):
            result[x, y] = np.sqrt(out[y])
    return result
