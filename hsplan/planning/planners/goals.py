"""Goal sources of the engine: the multi-goal source of Sec. IV-D, and how a planner picks one.

``goals: single`` plans to the one goal configuration resolved when the scene was loaded (the
paper's "Ours + Single"). ``goals: multi`` ("Ours + Multi") starts from it and, with
probability ``rho_goal`` per sample, draws another one from the target's inverse reachability
map and IK, exactly as goal resolution draws the first (:func:`hsplan.problem.goal_attempt`),
up to ``max_goals``; the search goes to the nearest of all goals.
"""

from __future__ import annotations

import numpy as np

from hsplan.planning.base import LazyPRMParams
from hsplan.planning.engine.parts import GoalSource, SingleGoal
from hsplan.problem import Problem, goal_attempt
from hsplan.regions.grid import BaseGrid
from hsplan.regions.inverse import InverseReachability, region_inverse_reachability
from hsplan.regions.reachability import ReachabilityMap, load_or_build


class MultiGoal:
    """The first goal up front; more drawn during planning at ``rho_goal`` (Sec. IV-D).

    ``inverse`` may be None until the target's inverse reachability is known (the harmonious
    planner sets it when it identifies its regions); no goal is drawn before."""

    def __init__(
        self,
        problem: Problem,
        inverse: InverseReachability | None,
        reach: ReachabilityMap,
        *,
        rho_goal: float = 0.01,
        max_goals: int = 50,
    ) -> None:
        self.problem = problem
        self.inverse = inverse
        self.reach = reach
        self.rho_goal = rho_goal
        self.max_goals = max_goals
        self.found = 0
        self.attempts = 0

    def initial(self, rng: np.random.Generator) -> list[np.ndarray]:
        self.found = 1
        return [self.problem.goal]

    def draw(self, rng: np.random.Generator) -> np.ndarray | None:
        if self.found >= self.max_goals or self.inverse is None:
            return None
        self.attempts += 1
        problem = self.problem
        q = goal_attempt(
            problem.robot,
            problem.checker,
            problem.target,
            self.reach,
            self.inverse,
            rng,
            problem.predefined,
        )
        if q is not None:
            self.found += 1
        return q

    @property
    def probability(self) -> float:
        if self.inverse is None:
            return 0.0
        return self.rho_goal if self.found < self.max_goals else 0.0


def goal_source(
    problem: Problem,
    params: LazyPRMParams,
    rng: np.random.Generator,
    inverse: InverseReachability | None = None,
    reach: ReachabilityMap | None = None,
) -> GoalSource:
    """The goal source ``params.goals`` asks for. ``multi`` needs the robot's reachability map
    and the target's inverse reachability: given, or computed here (call it on the planner's
    clock)."""
    if params.goals == "single":
        return SingleGoal(problem.goal)
    return multi_goal(problem, rng, inverse, reach, params.rho_goal, params.max_goals)


def multi_goal(
    problem: Problem,
    rng: np.random.Generator,
    inverse: InverseReachability | None = None,
    reach: ReachabilityMap | None = None,
    rho_goal: float = 0.01,
    max_goals: int = 50,
) -> MultiGoal:
    """The multi-goal source of ``problem``, computing the reachability map and the target's
    inverse reachability unless given."""
    if reach is None:
        reach, _, _ = load_or_build(problem.robot)
    if inverse is None:
        ws = problem.scene.workspace
        grid = BaseGrid.cover(ws.x, ws.y, 0.1, np.pi / 6)
        inverse = region_inverse_reachability(
            reach, grid, problem.target.representatives(), rng=rng
        )
    return MultiGoal(problem, inverse, reach, rho_goal=rho_goal, max_goals=max_goals)


def goal_set(
    problem: Problem, count: int, rng: np.random.Generator, attempts: int = 20
) -> list[np.ndarray]:
    """``problem.goal`` and up to ``count - 1`` more goal configurations, drawn as the
    multi-goal source draws them, with at most ``attempts`` draws per goal wanted."""
    source = multi_goal(problem, rng, max_goals=count)
    goals = source.initial(rng)
    for _ in range(attempts * (count - 1)):
        if len(goals) >= count:
            break
        q = source.draw(rng)
        if q is not None:
            goals.append(q)
    return goals
