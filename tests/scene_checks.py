"""Checks every bundled scene must pass, and the cached loaders, shared by the test modules."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from hsplan.config.loading import load_robot_config
from hsplan.config.scene import BoxObstacle, CylinderObstacle, Obstacle, SphereObstacle
from hsplan.problem import Problem, load_problem
from hsplan.robot.ik import pose_error
from hsplan.robot.model import RobotModel

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@cache
def pr2() -> RobotModel:
    """The bundled PR2 robot model, built once per test session."""
    config, path = load_robot_config("pr2_right_arm")
    return RobotModel(config, path)


@cache
def scene_problem(name: str, seed: int = 0) -> Problem:
    """The bundled scene ``name`` resolved with goal seed ``seed``, built once."""
    return load_problem(SCENES / f"{name}.yaml", seed=seed, robot=pr2())


def assert_start_and_goal_valid(problem: Problem, name: str, seed: int) -> None:
    """The scene is named and described, its start is free and its goal configuration,
    resolved by inverse reachability + IK, reaches the target and is free (fast and exact)."""
    assert problem.name == name, f"{name}: scene name is '{problem.name}'"
    assert problem.scene.description.strip(), f"{name}: no description"
    assert problem.checker.is_free(problem.start), f"{name}: start collides"
    assert problem.checker.report(problem.start).free, f"{name}: start collides (exact)"
    goal = problem.goal
    assert problem.goal_resolution.method == "reachability", f"{name}: goal not resolved by IK"
    assert problem.in_bounds(goal), f"{name} seed {seed}: goal {goal} out of bounds"
    position, rotation = pose_error(problem.robot.ee_pose(goal), problem.goal_pose)
    assert position <= 1e-3, f"{name} seed {seed}: goal misses the target by {position} m"
    assert rotation <= 1e-2, f"{name} seed {seed}: goal misses the target by {rotation} rad"
    assert problem.checker.is_free(goal), f"{name} seed {seed}: goal collides"
    assert problem.checker.report(goal).free, f"{name} seed {seed}: goal collides (exact)"


def hit_obstacles(
    problem: Problem, qs: np.ndarray, names: set[str], *, first: bool = False
) -> set[str]:
    """Obstacles among ``names`` that the colliding states of ``qs`` touch (with ``first``,
    only those of the first colliding state that touches any)."""
    free = problem.checker.are_free(qs)
    hits: set[str] = set()
    for q in qs[~free]:
        for pair in problem.checker.report(q).pairs:
            hits |= set(pair) & names
        if first and hits:
            break
    return hits


def footprint(obstacle: Obstacle) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned bounds (lower, upper) of a box, cylinder or sphere obstacle."""
    centre = np.array(obstacle.position, dtype=float)
    if isinstance(obstacle, SphereObstacle):
        half = np.full(3, obstacle.radius)
    elif isinstance(obstacle, BoxObstacle):
        half = np.abs(obstacle.rotation()) @ (0.5 * np.asarray(obstacle.size))
    elif isinstance(obstacle, CylinderObstacle):
        axis = obstacle.rotation()[:, 2]
        half = np.abs(axis) * 0.5 * obstacle.length + obstacle.radius * np.sqrt(
            np.clip(1.0 - axis**2, 0.0, 1.0)
        )
    else:
        raise AssertionError(f"obstacle '{obstacle}' is not a box, cylinder or sphere")
    return centre - half, centre + half
