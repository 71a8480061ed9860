"""The decoupled baseline: the base alone with the arm at q_pre, then the arm alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hsplan.errors import ConfigError
from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.engine.parts import SubspaceSampler
from hsplan.problem import Problem
from hsplan.robot.ik import pose_error
from tests.scene_checks import scene_problem


def _pieces(problem: Problem, path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tuck, base and arm parts of a decoupled path: before the arm first holds q_pre,
    while it holds q_pre, after it last does."""
    at_pre = np.all(path[:, 3:] == problem.predefined, axis=1)
    first, last = int(np.argmax(at_pre)), len(at_pre) - 1 - int(np.argmax(at_pre[::-1]))
    assert at_pre[first : last + 1].all(), "the arm leaves q_pre in the middle of the base stage"
    return path[: first + 1], path[first : last + 1], path[last:]


@pytest.mark.parametrize("name", ["p1_table", "p5_bad_posture"])
def test_stages_hold_their_fixed_entries_exactly(name: str) -> None:
    problem = scene_problem(name)
    result = plan(problem, "decoupled", Budget(max_samples=2000), seed=2, simplify=None)
    assert result.status is PlanStatus.SUCCESS, result.message
    assert result.path is not None and result.stages is not None
    path = np.asarray(result.path.waypoints)
    assert np.array_equal(path[0], problem.start)
    pos, rot = pose_error(problem.robot.ee_pose(path[-1]), problem.goal_pose)
    assert pos <= 1e-3 and rot <= 1e-2
    assert np.allclose(path[-1], problem.goal)
    tuck, base, arm = _pieces(problem, path)
    assert np.array_equal(tuck[:, :3], np.repeat(problem.start[None, :3], len(tuck), axis=0))
    assert np.array_equal(arm[:, :3], np.repeat(problem.goal[None, :3], len(arm), axis=0))
    assert np.array_equal(base[0, :3], problem.start[:3])
    assert np.array_equal(base[-1, :3], problem.goal[:3])
    names = [stage.name for stage in result.stages]
    tucks = ["tuck"] if name == "p5_bad_posture" else []
    assert names == [*tucks, "base", "arm"]
    assert len(tuck) == 1 or tucks, "a tuck stage ran though the start arm is q_pre"
    total = sum(stage.cost or 0.0 for stage in result.stages)
    assert result.final_cost == pytest.approx(total)


@pytest.mark.parametrize(
    ("name", "shares"), [("p1_table", [300, 1700]), ("p5_bad_posture", [850, 300, 850])]
)
def test_the_budget_split_is_honoured(name: str, shares: list[int]) -> None:
    """1.5 : 8.5 of 2,000 samples, the tuck stage taking half of the arm's share."""
    result = plan(scene_problem(name), "decoupled", Budget(max_samples=2000), seed=0)
    assert result.stages is not None
    assert [stage.samples for stage in result.stages] == shares
    assert result.counters.samples == 2000


def test_a_stage_stopping_early_leaves_its_rest_to_the_next() -> None:
    result = plan(scene_problem("p1_table"), "decoupled", Budget(max_samples=2000, first=True))
    assert result.status is PlanStatus.SUCCESS and result.stages is not None
    assert all(stage.stopped_by == "first" for stage in result.stages)
    assert result.counters.samples == sum(stage.samples for stage in result.stages) < 2000


def test_problem_6_fails_naming_the_stage() -> None:
    result = plan(scene_problem("p6_narrow_passage"), "decoupled", Budget(max_samples=500))
    assert result.status is PlanStatus.TIMED_OUT and result.path is None
    assert result.message.startswith("stage 'tuck' failed")
    assert "q_pre 'side'" in result.message and "wall_south" in result.message


def test_retries_pick_another_goal_base_when_the_arm_stage_fails() -> None:
    """A goal whose arm collides cannot be reached: the first arm stage gives up at half its
    share and a second goal base, drawn from the inverse reachability map, is planned to."""
    problem = scene_problem("p1_table")
    rng = np.random.default_rng(0)
    while True:
        arm = rng.uniform(problem.lower[3:], problem.upper[3:])
        blocked = np.concatenate([problem.goal[:3], arm])
        if not problem.checker.is_free(blocked):
            break
    broken = dataclasses.replace(problem, goal=blocked)
    result = plan(broken, "decoupled", Budget(max_samples=4000), seed=1)
    assert result.status is PlanStatus.SUCCESS, result.message
    assert result.stages is not None and result.path is not None
    steps = [(stage.name, stage.attempt, stage.solved) for stage in result.stages]
    assert steps == [("base", 0, True), ("arm", 0, False), ("base", 1, True), ("arm", 1, True)]
    assert result.stages[1].samples == round(0.85 * 4000 / 2)  # gave up at half the share
    end = np.asarray(result.path.waypoints[-1])
    assert not np.allclose(end[:3], problem.goal[:3])
    pos, rot = pose_error(problem.robot.ee_pose(end), problem.goal_pose)
    assert pos <= 1e-3 and rot <= 1e-2

    none = plan(broken, "decoupled", Budget(max_samples=1000), seed=1, overrides={"retries": 0})
    assert none.status is PlanStatus.TIMED_OUT
    assert none.message.startswith("stage 'arm' (the arm from q_pre 'tucked'")


def test_decoupled_is_deterministic_and_validates_its_parameters() -> None:
    problem = scene_problem("p3_shelf")
    a = plan(problem, "decoupled", Budget(max_samples=1200), seed=4)
    b = plan(problem, "decoupled", Budget(max_samples=1200), seed=4)
    assert a.path is not None and b.path is not None
    assert a.path.waypoints == b.path.waypoints
    with pytest.raises(ConfigError, match="budget_ratio"):
        plan(problem, "decoupled", Budget(max_samples=10), overrides={"budget_ratio": [0, 1]})


def test_subspace_sampler_varies_only_its_entries() -> None:
    lower = np.array([0.0, -1.0, -np.pi, -2.0, -np.pi])
    upper = np.array([2.0, 1.0, np.pi, 0.5, np.pi])
    wraps = np.array([False, False, True, False, True])
    fixed = np.array([1.0, 0.5, 3.0, -1.0, 0.25])
    free = np.array([False, True, True, False, True])
    qs, tags = SubspaceSampler(lower, upper, wraps, free, fixed).sample(
        np.random.default_rng(0), 5000
    )
    assert np.array_equal(qs[:, ~free], np.repeat(fixed[None, ~free], 5000, axis=0))
    assert (qs[:, free] >= lower[free]).all() and (qs[:, free] < upper[free]).all()
    assert qs[:, 1].std() > 0.5 and not tags.any()
