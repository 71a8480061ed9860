"""Path simplification (hsplan.planning.simplify) on a toy space with a known obstacle, and on
a planned problem: shorter, same ends, every edge free at the check resolution, repeatable."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hsplan.planning.simplify import (
    PathSpace,
    SimplifyOptions,
    _partial_shortcuts,
    base_and_arm,
    simplify_path,
)
from hsplan.robot.metric import edge_points, path_length

DOF = 5  # base x, y, theta and a two-joint arm
WEIGHTS = np.array([1.0, 1.0, 0.5, 0.4, 0.3])
WRAPS = np.array([False, False, True, False, False])
RESOLUTION = 0.01


def _free(states: np.ndarray) -> np.ndarray:
    """A disc obstacle of radius 0.5 at the origin for the base, and a forbidden arm band
    (the arm's first joint above 1.2 while the base is right of x = 1)."""
    states = np.atleast_2d(states)
    outside = np.hypot(states[:, 0], states[:, 1]) > 0.5
    arm = ~((states[:, 3] > 1.2) & (states[:, 0] > 1.0))
    return outside & arm


SPACE = PathSpace(_free, WEIGHTS, WRAPS, RESOLUTION, base_and_arm(DOF))


def _detour(rng: np.random.Generator, points: int = 12) -> np.ndarray:
    """A zig-zag path from (-2, 0) to (2, 0) around the disc, valid at RESOLUTION."""
    while True:
        xs = np.linspace(-2.0, 2.0, points)
        ys = 0.9 + 0.5 * rng.random(points)
        ys[0] = ys[-1] = 0.0
        path = np.zeros((points, DOF))
        path[:, 0], path[:, 1] = xs, ys
        path[:, 2] = np.where(rng.random(points) < 0.5, 3.0, -3.0)  # near +-pi: wraps
        path[:, 3] = rng.uniform(-1.0, 1.0, points)
        path[:, 4] = rng.uniform(-1.0, 1.0, points)
        path[0, 2:], path[-1, 2:] = 0.0, [np.pi - 0.1, 0.5, -0.5]
        if _valid(path):
            return path


def _valid(path: np.ndarray) -> bool:
    return all(
        _free(edge_points(a, b, RESOLUTION, WEIGHTS, WRAPS)).all()
        for a, b in itertools.pairwise(path)
    )


@pytest.mark.parametrize("seed", range(8))
def test_simplified_is_shorter_valid_and_keeps_the_ends(seed: int) -> None:
    rng = np.random.default_rng(seed)
    path = _detour(rng)
    options = SimplifyOptions(time=None, rounds=40, smooth=seed % 2 == 1)
    out = simplify_path(path, SPACE, options, np.random.default_rng(seed))
    raw = path_length(path, WEIGHTS, WRAPS)
    assert out.cost == pytest.approx(path_length(out.path, WEIGHTS, WRAPS))
    assert out.cost < raw, f"seed {seed}: no shorter ({out.cost} vs {raw})"
    assert np.array_equal(out.path[0], path[0]) and np.array_equal(out.path[-1], path[-1])
    assert _valid(out.path), f"seed {seed}: a simplified edge collides"
    assert np.all(np.abs(out.path[:, WRAPS]) <= np.pi), "wrapping entries left [-pi, pi]"


def test_simplification_repeats_under_a_seed_and_round_budget() -> None:
    path = _detour(np.random.default_rng(3))
    options = SimplifyOptions(time=None, rounds=25)
    first = simplify_path(path, SPACE, options, np.random.default_rng(7))
    again = simplify_path(path, SPACE, options, np.random.default_rng(7))
    assert np.array_equal(first.path, again.path)
    other = simplify_path(path, SPACE, options, np.random.default_rng(8))
    assert not np.array_equal(first.path, other.path)


def test_a_free_straight_line_is_what_remains() -> None:
    """With no obstacle in the way, the path becomes its two ends."""
    path = np.zeros((6, DOF))
    path[:, 0] = np.linspace(1.0, 3.0, 6)
    path[:, 1] = [1.0, 1.5, 1.0, 1.6, 1.1, 1.0]
    path[:, 3] = [0.0, 0.5, -0.5, 0.5, -0.5, 0.0]
    out = simplify_path(
        path, SPACE, SimplifyOptions(time=None, rounds=30), np.random.default_rng(0)
    )
    assert len(out.path) == 2
    assert out.cost == pytest.approx(2.0)


def test_partial_shortcuts_move_one_group_only() -> None:
    """A partial shortcut keeps the other group's values along the path (OMPL's
    partialShortcutPath), and moves its own group on a straight line."""
    path = _detour(np.random.default_rng(5))
    rng = np.random.default_rng(1)
    seen = 0
    for _ in range(30):
        for change in _partial_shortcuts(path, SPACE, rng):
            seen += 1
            pts = change.points
            base_moved = not np.allclose(pts[:, :3], _along(path, pts, SPACE)[:, :3])
            arm_moved = not np.allclose(pts[:, 3:], _along(path, pts, SPACE)[:, 3:])
            assert not (base_moved and arm_moved), "a partial shortcut moved both groups"
            assert _valid(pts)
            assert change.gain > 0
    assert seen > 0, "no partial shortcut was found in 30 rounds"


def _along(path: np.ndarray, points: np.ndarray, space: PathSpace) -> np.ndarray:
    """The original path's points at the arc lengths of ``points``' ends, interpolated in
    between as the shortcut was (by arc length of the original path)."""
    cum = np.concatenate([[0.0], np.cumsum(space.lengths(path))])
    # Each new point's unmoved group equals the original path at some arc length: find it
    # as the nearest point on the path in that group (exact for the unmoved group).
    fine = space.point(path, cum, np.linspace(0, cum[-1], 20001))
    out = np.empty_like(points)
    for i, p in enumerate(points):
        base = np.argmin(np.linalg.norm(fine[:, :3] - p[:3], axis=1))
        arm = np.argmin(np.linalg.norm(fine[:, 3:] - p[3:], axis=1))
        out[i, :3] = fine[base, :3]
        out[i, 3:] = fine[arm, 3:]
    return np.where(np.abs(out - points) < 2e-3, points, out)
