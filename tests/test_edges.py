"""Early-exit edge checks give the verdicts of full checks, with less work on invalid edges."""

from __future__ import annotations

import numpy as np
import pytest

from hsplan.planning.engine import edges
from hsplan.planning.engine.edges import INVALID, UNKNOWN, VALID, bisection_level, check_edges
from hsplan.robot.metric import edge_points
from tests.scene_checks import scene_problem

# A 3-D space (x, y, heading) with a wrapping heading of weight 0.5; obstacles are discs in
# (x, y) whose radius grows with |heading|, so that the heading matters.
WEIGHTS = np.array([1.0, 1.0, 0.5])
WRAPS = np.array([False, False, True])
DISCS = np.array([[0.3, 0.3, 0.08], [0.7, 0.6, 0.12], [0.5, 0.2, 0.05]])


class Counting:
    """A disc-world checker that counts the states it is asked about."""

    def __init__(self) -> None:
        self.states = 0

    def __call__(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        self.states += len(qs)
        radius = DISCS[:, 2] * (1.0 + 0.5 * np.abs(qs[:, 2:3]))
        gap = np.linalg.norm(qs[:, None, :2] - DISCS[None, :, :2], axis=2)
        return np.all(gap > radius, axis=1)


def _full_verdict(free, a: np.ndarray, b: np.ndarray, resolution: float) -> bool:  # type: ignore[no-untyped-def]
    return bool(free(edge_points(a, b, resolution, WEIGHTS, WRAPS)[1:-1]).all())


@pytest.mark.parametrize("steps", [1, 2, 3, 4, 5, 7, 8, 9, 31, 64, 100, 257])
def test_bisection_levels_visit_every_interior_state_once(steps: int) -> None:
    counts = np.array([steps])
    seen: list[int] = []
    for level in range(1, edges.levels(counts) + 1):
        owner, index = bisection_level(counts, level)
        assert (owner == 0).all()
        seen += index.tolist()
    assert sorted(seen) == list(range(1, steps)), f"{steps} steps: visited {sorted(seen)}"
    if steps > 2:  # the first state checked is the one nearest the middle
        first = bisection_level(counts, 1)[1]
        assert abs(first[0] - steps / 2) <= steps / 2 - 1e-9


def test_bisection_levels_of_many_edges_at_once() -> None:
    counts = np.array([1, 5, 17, 2, 64])
    owners, indices = [], []
    for level in range(1, edges.levels(counts) + 1):
        owner, index = bisection_level(counts, level)
        owners += owner.tolist()
        indices += index.tolist()
    for e, m in enumerate(counts):
        mine = sorted(i for o, i in zip(owners, indices, strict=True) if o == e)
        assert mine == list(range(1, m)), f"edge {e} ({m} steps): {mine}"


@pytest.mark.parametrize("abort", [False, True])
def test_verdicts_match_full_checks_on_random_edges(abort: bool) -> None:
    rng = np.random.default_rng(7)
    free = Counting()
    for trial in range(20):
        n = int(rng.integers(1, 25))
        a = rng.uniform([0, 0, -np.pi], [1, 1, np.pi], (n, 3))
        b = rng.uniform([0, 0, -np.pi], [1, 1, np.pi], (n, 3))
        b[: n // 3, 2] = np.where(a[: n // 3, 2] > 0, -3.1, 3.1)  # across the seam of theta
        resolution = float(rng.choice([0.003, 0.01, 0.05]))
        expected = np.array(
            [_full_verdict(free, p, q, resolution) for p, q in zip(a, b, strict=True)]
        )
        check = check_edges(free, a, b, resolution, WEIGHTS, WRAPS, abort=abort)
        decided = check.verdicts != UNKNOWN
        assert np.array_equal(check.verdicts[decided] == VALID, expected[decided]), (
            f"trial {trial}: early-exit verdicts differ from full checks"
        )
        if not abort:
            assert decided.all(), f"trial {trial}: undecided edges without abort"
        elif (check.verdicts == UNKNOWN).any():
            assert (check.verdicts == INVALID).any(), f"trial {trial}: aborted without a collision"


def test_invalid_edges_cost_less_and_valid_ones_cost_the_same() -> None:
    rng = np.random.default_rng(3)
    a = rng.uniform([0, 0, -np.pi], [1, 1, np.pi], (200, 3))
    b = rng.uniform([0, 0, -np.pi], [1, 1, np.pi], (200, 3))
    free = Counting()
    full = [len(edge_points(p, q, 0.005, WEIGHTS, WRAPS)) - 2 for p, q in zip(a, b, strict=True)]
    check = check_edges(free, a, b, 0.005, WEIGHTS, WRAPS)
    valid = check.verdicts == VALID
    assert 0 < valid.sum() < len(a), "the random edges must be mixed"
    total_full = sum(full)
    assert check.states_checked == free.states
    assert check.states_checked + check.states_saved == total_full, (
        "every interior state is either checked or skipped on an invalid edge"
    )
    assert check.states_checked < 0.75 * total_full, (
        f"early exit checked {check.states_checked} of {total_full} states"
    )


def test_pr2_edges_agree_with_full_checks() -> None:
    """On the real robot and checker: random edges in problem 6, wrap-around included."""
    problem = scene_problem("p6_narrow_passage")
    rng = np.random.default_rng(11)
    a = rng.uniform(problem.lower, problem.upper, (40, problem.robot.dof))
    b = a + rng.normal(0.0, 0.4, a.shape)
    b = np.clip(b, problem.lower, problem.upper)
    b[:10, 2] = np.where(a[:10, 2] > 0, -3.1, 3.1)
    free = problem.checker.are_free
    check = check_edges(free, a, b, 0.02, problem.weights, problem.wraps)
    for i, (p, q) in enumerate(zip(a, b, strict=True)):
        states = edge_points(p, q, 0.02, problem.weights, problem.wraps)[1:-1]
        assert (check.verdicts[i] == VALID) == bool(free(states).all()), f"edge {i} differs"
