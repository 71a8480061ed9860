"""The configuration-space metric of Eq. 3 and interpolation that respects wrap-around.

Configurations are float arrays (..., dof). ``weights`` are the w_d of Eq. 3 (Sec. IV-D);
``wraps`` marks the entries (base heading, continuous joints) that live on the circle
[-pi, pi). All functions are pure and broadcast over leading axes.
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Angles [rad] mapped into [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def difference(a: np.ndarray, b: np.ndarray, wraps: np.ndarray) -> np.ndarray:
    """Shortest signed difference b - a per entry; wrapping entries go the short way round."""
    delta = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    # Only the wrapping columns (the heading, continuous joints) pay for the float modulo.
    columns = np.flatnonzero(wraps)
    if len(columns) and delta.ndim:
        delta[..., columns] = wrap_angle(delta[..., columns])
    elif len(columns):
        delta = wrap_angle(delta)
    return delta


def distance(a: np.ndarray, b: np.ndarray, weights: np.ndarray, wraps: np.ndarray) -> np.ndarray:
    """Eq. 3: sqrt(sum_d (w_d |q_d - q'_d|)^2), with wrapping entries measured on the circle."""
    delta = difference(a, b, wraps) * weights
    return np.sqrt(np.einsum("...i,...i->...", delta, delta))


def interpolate(
    a: np.ndarray, b: np.ndarray, t: np.ndarray | float, wraps: np.ndarray
) -> np.ndarray:
    """Points a + t (b - a) along the shortest path; ``t`` (k,) gives (k, dof).

    Wrapping entries of the result are mapped back into [-pi, pi).
    """
    a = np.asarray(a, dtype=float)
    t = np.asarray(t, dtype=float)
    delta = difference(a, b, wraps)
    points = a + np.multiply.outer(t, delta)
    return np.where(wraps, wrap_angle(points), points)


def along(points: np.ndarray, knots: np.ndarray, at: np.ndarray, wraps: np.ndarray) -> np.ndarray:
    """Points (n, dof) of the polyline ``points`` (k, dof) at parameters ``at`` (n,), where
    ``knots`` (k,), non-decreasing, are the parameters of its vertices (arc length, time):
    linear between the vertices, wrapping entries the short way round, clamped to the ends."""
    seg = np.clip(np.searchsorted(knots, at, side="right") - 1, 0, len(points) - 2)
    span = np.maximum(knots[seg + 1] - knots[seg], 1e-300)
    t = np.clip((at - knots[seg]) / span, 0.0, 1.0)
    delta = difference(points[seg], points[seg + 1], wraps)
    out = points[seg] + t[:, None] * delta
    return np.where(wraps, wrap_angle(out), out)


def edge_points(
    a: np.ndarray, b: np.ndarray, resolution: float, weights: np.ndarray, wraps: np.ndarray
) -> np.ndarray:
    """States along the edge a -> b, no two consecutive ones farther apart than ``resolution``.

    Both end points are included; ``resolution`` is in the metric's units.
    """
    length = float(distance(a, b, weights, wraps))
    steps = max(1, int(np.ceil(length / resolution)))
    return interpolate(a, b, np.linspace(0.0, 1.0, steps + 1), wraps)


def path_length(path: np.ndarray, weights: np.ndarray, wraps: np.ndarray) -> float:
    """Sum of Eq. 3 distances between consecutive waypoints (N, dof)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(distance(path[:-1], path[1:], weights, wraps).sum())
