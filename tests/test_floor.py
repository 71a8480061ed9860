"""The solid-floor edge pre-filter: what it calls a certain collision is one."""

from __future__ import annotations

import numpy as np
import pytest

from hsplan.planning.engine import edges
from hsplan.robot.metric import edge_points
from tests.scene_checks import scene_problem


@pytest.mark.parametrize("name", ["l1_flat", "l2_house", "p3_shelf"])
def test_certain_collisions_are_collisions(name: str) -> None:
    problem = scene_problem(name)
    floor = problem.checker.solid_floor
    rng = np.random.default_rng(5)
    qs = rng.uniform(problem.lower, problem.upper, (6000, problem.robot.dof))
    certain = floor.certainly_colliding(qs[:, :3])
    assert not (certain & problem.checker.are_free(qs)).any(), f"{name}: a free state flagged"
    for q in qs[certain][:60]:  # and by the exact check, pair by pair
        assert not problem.checker.report(q).free, f"{name}: exact check finds {q} free"
    if name != "p3_shelf":
        assert certain.mean() > 0.2, f"{name}: the walls make only {certain.mean():.0%} certain"


def test_floor_sees_walls_and_not_open_floor() -> None:
    problem = scene_problem("l1_flat")
    floor = problem.checker.solid_floor
    assert floor.solid_cells > 1000 and len(floor.points) >= 4
    tucked = problem.robot.posture("tucked")
    inside_wall = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 1.2]])  # on the wall at x = 0
    assert floor.certainly_colliding(inside_wall).all()
    assert not floor.certainly_colliding(problem.start[None, :3]).any()
    assert problem.checker.is_free(np.concatenate([problem.start[:3], tucked]))


def test_blocked_edges_are_invalid_edges() -> None:
    problem = scene_problem("l2_house")
    floor = problem.checker.solid_floor
    rng = np.random.default_rng(8)
    a = rng.uniform(problem.lower, problem.upper, (300, problem.robot.dof))
    b = np.clip(a + rng.normal(0.0, 0.7, a.shape), problem.lower, problem.upper)
    b[:, 2] = rng.uniform(-np.pi, np.pi, len(b))
    free = problem.checker.are_free(a) & problem.checker.are_free(b)
    a, b = a[free], b[free]
    steps = edges.interior_counts(a, b, 0.01, problem.weights, problem.wraps)
    blocked = floor.blocked_edges(a, b, steps, 5)
    assert blocked.any(), "random edges in the house must cross walls"
    check = edges.check_edges(
        problem.checker.are_free, a[blocked], b[blocked], 0.01, problem.weights, problem.wraps
    )
    assert (check.verdicts == edges.INVALID).all(), "a blocked edge passed the full check"


def test_edges_starting_off_the_raster_are_filtered() -> None:
    """Found in review: an edge starting off the floor raster (which covers only the solid
    obstacles, padded) was never filtered. Here it runs through problem 2's crate."""
    problem = scene_problem("p2_table_obstacles")
    floor = problem.checker.solid_floor
    a = np.concatenate([[-2.4, -1.55, 0.0], problem.predefined])
    b = np.concatenate([[0.8, -1.55, 0.0], problem.predefined])
    assert a[0] < floor.x0, "the edge must start off the raster"
    steps = edges.interior_counts(a[None], b[None], 0.01, problem.weights, problem.wraps)
    states = edge_points(a, b, 0.01, problem.weights, problem.wraps)[1:-1]
    direct = floor.certainly_colliding(states[4::5, :3])
    assert direct.any(), "the crate must be a certain collision somewhere on the edge"
    assert floor.blocked_edges(a[None], b[None], steps, 5)[0]


def test_the_compiled_raster_is_the_reference() -> None:
    """Cells inside turned boxes and cylinders: the compiled kernel and the numpy reference."""
    from hsplan.world.floor import _inside_cells, inside_cells_reference

    rng = np.random.default_rng(3)
    for _ in range(40):
        angle = rng.uniform(-np.pi, np.pi)
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        centre = rng.uniform(-1.0, 1.0, 2)
        half = rng.uniform(0.05, 0.8, 2)
        radius = float(rng.uniform(0.05, 0.8))
        box = bool(rng.integers(2))
        args = (0, 90, 3, 80, -1.2, -1.1, 0.025, rot, centre, box, half, radius)
        fast = _inside_cells(*args)
        np.testing.assert_array_equal(fast, inside_cells_reference(*args))
        assert fast.any() or not box
