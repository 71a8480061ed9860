"""Certified-free base motions (hsplan.world.motion_certificates): the compiled clearances
against their numpy reference, certificates against every state they skip, and edge checks
with certificates against full checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hsplan.planning.engine import edges
from hsplan.problem import Problem, load_problem
from hsplan.robot.model import RobotModel
from hsplan.world.motion_certificates import MARGIN, clearances_reference

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.fixture(scope="module")
def flat(pr2: RobotModel) -> Problem:
    """A walled flat: doors, furniture, open floor."""
    return load_problem(SCENES / "l1_flat.yaml", robot=pr2)


def _base_moves(problem: Problem, n: int, seed: int, reach: float) -> tuple[np.ndarray, ...]:
    """n straight motions of the base (up to ``reach`` [m] and 1 rad), the arm held at the
    predefined posture or at a random one (per motion), each end collision-free."""
    rng = np.random.default_rng(seed)
    lower, upper = problem.lower, problem.upper
    a, b = [], []
    while len(a) < n:
        q = rng.uniform(lower, upper)
        if rng.random() < 0.5:
            q[3:] = problem.predefined
        r = q.copy()
        r[:2] += rng.uniform(-reach, reach, 2)
        r[2] += rng.uniform(-1.0, 1.0)
        if not (np.all(r[:2] >= lower[:2]) and np.all(r[:2] <= upper[:2])):
            continue
        if problem.checker.is_free(q) and problem.checker.is_free(r):
            a.append(q)
            b.append(r)
    return np.array(a), np.array(b)


def test_clearances_match_their_reference(flat: Problem) -> None:
    certifier = flat.checker.certifier
    assert certifier is not None
    rng = np.random.default_rng(0)
    qs = rng.uniform(flat.lower, flat.upper, (300, len(flat.lower)))
    clear, spread = certifier.clearances(qs)
    ref_clear, ref_spread = clearances_reference(certifier, qs)
    assert np.allclose(clear, ref_clear, atol=1e-9) and np.allclose(spread, ref_spread, atol=1e-9)
    assert (clear <= MARGIN).all() and (clear < 0).any() and (clear == MARGIN).any()


def test_certified_motions_are_free_at_every_state(flat: Problem) -> None:
    """Every state of a certified motion, at 1 mm, is collision-free; and certificates are
    given (most short base motions in open floor) and refused (motions into furniture)."""
    certifier = flat.checker.certifier
    assert certifier is not None
    a, b = _base_moves(flat, 200, seed=1, reach=0.15)
    certified = certifier.free_segments(a, b)
    assert 0.2 < certified.mean() < 0.95
    for u, v in zip(a[certified], b[certified], strict=True):
        steps = max(2, int(np.ceil(np.abs(v - u)[:3].max() / 0.001)))
        t = np.linspace(0.0, 1.0, steps + 1)[:, None]
        assert flat.checker.are_free(u + t * (v - u)).all()
    # A motion whose arm moves is never certified.
    moved = b.copy()
    moved[:, 3] += 1e-3
    assert not certifier.free_segments(a, moved).any()


@pytest.mark.parametrize("abort", [False, True])
def test_edge_checks_with_certificates_keep_their_verdicts(flat: Problem, abort: bool) -> None:
    """The same verdicts with certificates as without, on base motions through the flat
    (some through walls and furniture), with fewer states checked."""
    certifier = flat.checker.certifier
    assert certifier is not None
    a, b = _base_moves(flat, 120, seed=2, reach=1.5)
    args = (flat.checker.are_free, a, b, 0.01, flat.weights, flat.wraps)
    plain = edges.check_edges(*args, abort=abort)
    sure = edges.check_edges(*args, abort=abort, certify=certifier.free_segments)
    if abort:  # stops at the first colliding level: what is decided must agree
        decided = (plain.verdicts != edges.UNKNOWN) & (sure.verdicts != edges.UNKNOWN)
        assert np.array_equal(plain.verdicts[decided], sure.verdicts[decided])
    else:
        assert np.array_equal(plain.verdicts, sure.verdicts)
        assert (plain.verdicts == edges.INVALID).any() and (plain.verdicts == edges.VALID).any()
        assert sure.states_certified > 0
        assert sure.states_checked < plain.states_checked


def test_a_constrained_checker_gives_no_certificates(flat: Problem) -> None:
    from hsplan.robot.constraints import KeepLevelConstraint
    from hsplan.world.collision import CollisionChecker

    level = KeepLevelConstraint(flat.robot, np.array([0.0, 0.0, 1.0]), 0.1)
    checker = CollisionChecker(flat.robot, flat.checker.shapes, constraint=level)
    assert checker.certifier is None
