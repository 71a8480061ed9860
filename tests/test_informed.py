"""Informed sampling (hsplan.planning.engine.informed): the informed set of the wrapped Eq. 3 metric,
the sampler keeping only states inside it, and the engine with it on."""

from __future__ import annotations

import numpy as np

from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.engine.informed import InformedSampler
from hsplan.planning.engine.parts import UniformSampler
from hsplan.robot.metric import distance
from tests.scene_checks import scene_problem

WRAPS = np.array([False, False, True, True])
WEIGHTS = np.array([1.0, 1.0, 0.5, 0.2])
LOWER = np.array([-2.0, -2.0, -np.pi, -np.pi])
UPPER = -LOWER


def _sampler() -> InformedSampler:
    base = UniformSampler(LOWER, UPPER, WRAPS)
    return InformedSampler(base, np.array([-1.0, 0.0, 3.0, 0.0]), WEIGHTS, WRAPS)


def test_before_a_solution_everything_is_informed() -> None:
    sampler = _sampler()
    rng = np.random.default_rng(0)
    qs, tags = sampler.sample(rng, 100)
    assert qs.shape == (100, 4) and (tags == 0).all()
    assert sampler.inside(qs).all() and sampler.acceptance is None


def test_the_informed_set_is_the_wrapped_ellipsoid_union() -> None:
    sampler = _sampler()
    goals = np.array([[1.0, 0.0, -3.0, 0.0], [0.0, 1.5, 0.0, 3.0]])
    sampler.update(2.5, goals)
    rng = np.random.default_rng(1)
    qs = rng.uniform(LOWER, UPPER, (5000, 4))
    expected = (
        distance(qs, sampler.start, WEIGHTS, WRAPS)
        + np.min([distance(qs, g, WEIGHTS, WRAPS) for g in goals], axis=0)
        < 2.5
    )
    np.testing.assert_array_equal(sampler.inside(qs), expected)
    assert 0 < expected.mean() < 0.5
    # Wrap-around: start and first goal are 0.28 rad apart in the heading the short way (3 and
    # -3), so a state at heading pi is inside, one at heading 0 (the long way) is not.
    through_pi = np.array([[0.0, 0.0, np.pi, 0.0]])
    through_zero = np.array([[0.0, 0.0, 0.0, 0.0]])
    assert sampler.inside(through_pi)[0] and not sampler.inside(through_zero)[0]


def test_samples_after_a_solution_lie_in_the_set_and_repeat_per_seed() -> None:
    draws = []
    for _ in range(2):
        sampler = _sampler()
        sampler.update(2.3, np.array([[1.0, 0.0, -3.0, 0.0]]))
        qs, _ = sampler.sample(np.random.default_rng(2), 64)
        assert len(qs) == 64 and sampler.inside(qs).all()
        assert 0 < sampler.acceptance < 1  # type: ignore[operator]
        draws.append(qs)
    np.testing.assert_array_equal(draws[0], draws[1])


def test_a_tiny_set_costs_bounded_draws() -> None:
    sampler = _sampler()
    goal = sampler.start + np.array([1e-3, 0.0, 0.0, 0.0])
    sampler.update(float(distance(sampler.start, goal, WEIGHTS, WRAPS)) * 1.0001, goal[None])
    qs, _ = sampler.sample(np.random.default_rng(3), 32)
    assert len(qs) < 32 and sampler.drawn == sampler.max_rounds * 32


def test_planners_with_informed_sampling_solve_and_repeat() -> None:
    problem = scene_problem("p1_table")
    for planner in ("coupled", "harmonious"):
        runs = [
            plan(problem, planner, Budget(max_samples=4000), 1, overrides={"informed": True})
            for _ in range(2)
        ]
        assert runs[0].status is PlanStatus.SUCCESS, runs[0].message
        assert runs[0].raw_path == runs[1].raw_path  # deterministic per seed
        off = plan(problem, planner, Budget(max_samples=4000), 1)
        # The same run up to its first solution; different samples after it.
        first, informed_first = off.cost_trace[0], runs[0].cost_trace[0]
        assert (first.cost, first.samples) == (informed_first.cost, informed_first.samples)
        assert off.counters.samples == runs[0].counters.samples
