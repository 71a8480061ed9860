"""An example planner plugin: LazyPRM* drawing a share of its samples near the goal.

The planner is the coupled planner with another sampler (the engine's parts are
:mod:`hsplan.planning.engine.parts`) and two more parameters, which ``--set`` and bench files
reach like any planner's. The package registers it in its ``pyproject.toml``::

    [project.entry-points."hsplan.planners"]
    goal-bias = "hsplan_goal_bias:GoalBiasPlanner"
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from hsplan.planning.planners.coupled import CoupledParams, CoupledPlanner
from hsplan.problem import Problem
from hsplan.robot.metric import wrap_angle


class GoalBiasParams(CoupledParams):
    """The coupled planner's parameters, and where the goal-biased samples go."""

    goal_bias: float = Field(default=0.2, ge=0, le=1, description="Share of samples near the goal.")
    sigma: float = Field(
        default=0.3, gt=0, le=10, description="Spread of those samples per entry [m, rad]."
    )


class GoalBiasSampler:
    """Uniform samples over the bounds, and a share drawn from a normal around the goal."""

    def __init__(self, problem: Problem, share: float, sigma: float) -> None:
        self.lower, self.upper, self.wraps = problem.lower, problem.upper, problem.wraps
        self.goal = problem.goal
        self.share, self.sigma = share, sigma

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        near = int(rng.binomial(n, self.share))
        states = rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))
        states[:near] = self.goal + rng.normal(0.0, self.sigma, size=(near, len(self.goal)))
        states = np.where(self.wraps, wrap_angle(states), np.clip(states, self.lower, self.upper))
        return states, np.zeros(n, dtype=int)


class GoalBiasPlanner(CoupledPlanner):
    name = "goal-bias"
    summary = "LazyPRM* with a share of samples near the goal configuration (example plugin)"
    Params = GoalBiasParams

    def sampler(self, problem: Problem) -> GoalBiasSampler:
        params = self.params
        assert isinstance(params, GoalBiasParams)
        return GoalBiasSampler(problem, params.goal_bias, params.sigma)
