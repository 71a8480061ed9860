"""The harmonious planner's parts (Alg. 2, Eqs. 1-2, Sec. IV-C, IV-D) and the planner itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from hsplan.errors import ConfigError
from hsplan.planning import Budget, plan
from hsplan.planning.engine.lazyprm import LazyPRMStar
from hsplan.planning.engine.parts import k_for
from hsplan.planning.planners.goals import MultiGoal
from hsplan.planning.planners.harmonious import HarmoniousPlanner
from hsplan.planning.planners.harmonious_parts import (
    TAG_BASE,
    TAG_MANIPULATION,
    HarmoniousSampler,
    RegionConnector,
    cell_volumes,
)
from hsplan.regions.grid import BaseGrid
from hsplan.regions.reachability import load_or_build
from hsplan.regions.regions import compute_regions, save_regions
from hsplan.robot.ik import pose_error
from hsplan.robot.metric import distance
from tests.scene_checks import scene_problem

# A small synthetic space: base (x, y, theta) and a 3-joint arm, one of them wrapping.
LOWER = np.array([0.0, 0.0, -np.pi, -1.0, -2.0, -np.pi])
UPPER = np.array([0.6, 0.5, np.pi, 1.0, 0.5, np.pi])
WEIGHTS = np.array([1.0, 1.0, 0.8, 0.9, 0.5, 0.2])
WRAPS = np.array([False, False, True, False, False, True])
Q_PRE = np.array([0.3, -1.0, 0.0])
GRID = BaseGrid.cover((0.0, 0.6), (0.0, 0.5), 0.1, np.pi / 2)  # 6 x 5 x 4 cells


def _manipulation() -> np.ndarray:
    cells = np.zeros(GRID.shape, dtype=bool)
    cells[4:, 1:4, :] = True
    cells[0, 0, 2] = True
    return cells


def _sampler(**kwargs: float) -> HarmoniousSampler:
    return HarmoniousSampler(GRID, _manipulation(), LOWER, UPPER, WEIGHTS, WRAPS, Q_PRE, **kwargs)


def test_cell_histogram_matches_the_pmf() -> None:
    sampler = _sampler()
    n = 200_000
    cells = sampler.draw_cells(np.random.default_rng(0), n)
    observed = np.bincount(cells, minlength=GRID.size)
    expected = sampler.pmf * n
    result = stats.chisquare(observed, expected)
    assert result.pvalue > 1e-3, f"chi-square p = {result.pvalue}"


def test_eq1_volumes_and_volume_scale() -> None:
    manipulation = _manipulation()
    arm = np.prod(WEIGHTS[3:] * np.array([2.0, 2.5, 2 * np.pi]))
    cell = 0.1 * 0.1 * 0.8 * (np.pi / 2)
    for scale in (0.2, 1.0, 5.0):
        volumes = cell_volumes(manipulation, GRID, LOWER, UPPER, WEIGHTS, WRAPS, scale)
        assert np.allclose(volumes[manipulation], cell * arm * scale)
        assert np.allclose(volumes[~manipulation], cell)
        m, b = manipulation.sum(), (~manipulation).sum()
        mass = _sampler(volume_scale=scale).manipulation_mass
        assert mass == pytest.approx(scale * arm * m / (scale * arm * m + b)), f"scale {scale}"


def test_samples_by_region() -> None:
    sampler = _sampler(rho_sample=1.0)
    qs, tags = sampler.sample(np.random.default_rng(1), 20_000)
    assert np.all((qs >= LOWER - 1e-12) & (qs <= UPPER + 1e-12))
    base = qs[tags == TAG_BASE]
    manip = qs[tags == TAG_MANIPULATION]
    assert len(base) > 100 and len(manip) > 100
    assert np.array_equal(base[:, 3:], np.tile(Q_PRE, (len(base), 1))), "R_b arms are not q_pre"
    for j in range(3, 6):  # R_m arms vary every joint over (nearly) its whole range
        values = manip[:, j]
        assert values.min() < LOWER[j] + 0.05 * (UPPER[j] - LOWER[j])
        assert values.max() > UPPER[j] - 0.05 * (UPPER[j] - LOWER[j])
    # Tags are the region of the base cell.
    cells = GRID.cell_of(qs[:, :3])
    inside = _manipulation()[cells[:, 0], cells[:, 1], cells[:, 2]]
    assert np.array_equal(tags == TAG_MANIPULATION, inside)


def test_uniform_share_is_one_minus_rho_sample() -> None:
    """With rho_sample 0.8, a fifth of the samples ignore the regions: some R_b-cell samples
    then have arms other than q_pre."""
    qs, tags = _sampler(rho_sample=0.8).sample(np.random.default_rng(2), 50_000)
    base = qs[tags == TAG_BASE]
    uniform_in_base = ~np.all(base[:, 3:] == Q_PRE, axis=1)
    cells_b = (~_manipulation()).sum() * GRID.resolution**2 * GRID.theta_resolution
    share_b = cells_b / (0.6 * 0.5 * 2 * np.pi)
    expected = 0.2 * share_b * 50_000
    assert uniform_in_base.sum() == pytest.approx(expected, rel=0.1)


def test_region_specific_knn_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    k_rrg = 2.0
    connector = RegionConnector(WEIGHTS, WRAPS, k_rrg)
    states = np.empty((0, 6))
    tags = np.empty(0, dtype=int)
    for _ in range(8):
        batch = rng.uniform(LOWER, UPPER, (40, 6))
        batch_tags = rng.integers(0, 2, 40)
        first = len(states)
        neighbours = connector.add(batch, batch_tags, first)
        states, tags = np.vstack([states, batch]), np.concatenate([tags, batch_tags])
        k = k_for(len(states), k_rrg)
        for i, (q, tag, found) in enumerate(zip(batch, batch_tags, neighbours, strict=True)):
            d = distance(states, q, WEIGHTS, WRAPS)
            order = np.lexsort((np.arange(len(states)), d))
            if tag == TAG_MANIPULATION:
                own = [v for v in order if tags[v] == TAG_MANIPULATION][: k + 1]
                other = [v for v in order if tags[v] == TAG_BASE][:k]
                expected = sorted(own + other)
            else:
                expected = sorted(order[: k + 1].tolist())
            assert sorted(found.tolist()) == expected, f"vertex {first + i} (tag {tag})"


def test_multi_goal_rate_cap_and_validity() -> None:
    problem = scene_problem("p1_table")
    reach, _, _ = load_or_build(problem.robot)
    regions = compute_regions(problem.region_inputs(), reach)
    assert regions.inverse is not None
    source = MultiGoal(problem, regions.inverse, reach, rho_goal=0.05, max_goals=6)
    engine = LazyPRMStar(
        problem.checker,
        problem.start,
        problem.weights,
        problem.wraps,
        HarmoniousSampler(
            regions.grid,
            regions.manipulation,
            problem.lower,
            problem.upper,
            problem.weights,
            problem.wraps,
            problem.predefined,
        ),
        RegionConnector(problem.weights, problem.wraps, 4.6),
        source,
    )
    engine.run(Budget(max_samples=3000), np.random.default_rng(4))
    assert 1 < len(engine.goal_ids) <= 6, f"{len(engine.goal_ids)} goals"
    # Drawn at about rho_goal per sample until the cap (success rate below one).
    assert source.attempts >= len(engine.goal_ids) - 1
    for v in engine.goal_ids:
        q = engine.states[v]
        position, rotation = pose_error(problem.robot.ee_pose(q), problem.goal_pose)
        assert position <= 1e-3 and rotation <= 1e-2, f"goal {v} misses the target"
        assert problem.checker.report(q).free, f"goal {v} collides"
    # Fewer goals than the cap: attempts follow rho_goal.
    source = MultiGoal(problem, regions.inverse, reach, rho_goal=0.01, max_goals=50)
    engine.goal_source = source
    rng = np.random.default_rng(5)
    slots = sum(int((rng.random(32) < source.probability).sum()) for _ in range(300))
    assert slots == pytest.approx(0.01 * 32 * 300, rel=0.35)


def test_harmonious_repeats_and_counts_region_time() -> None:
    problem = scene_problem("p1_table")
    runs = [
        plan(problem, "harmonious", Budget(max_samples=1500), seed=3, overrides={"rho_goal": 0.02})
        for _ in range(2)
    ]
    first, second = runs
    assert first.status.value == "SUCCESS", first.message
    assert first.path is not None and second.path is not None
    assert first.path.waypoints == second.path.waypoints, "same seed and cap, another path"
    c = first.counters
    assert first.regions is not None and first.regions.source == "computed"
    assert 0 < c.time_regions <= c.time_total
    assert first.initial_solution_time is not None and first.cost_trace
    # Regions are identified after the prelude's batch: a first path found later comes after
    # them, one found in the prelude (as the coupled planner's own) before.
    prelude = HarmoniousPlanner.Params().prelude
    if first.cost_trace[0].samples > prelude:
        assert first.initial_solution_time >= c.time_regions
    assert first.regions.vertices_manipulation + first.regions.vertices_base == c.vertices
    assert first.regions.vertices_manipulation > 0 and first.regions.vertices_base > 0


@pytest.mark.parametrize("overrides", [{"goals": "single"}, {"knn": "original"}])
def test_variants_plan(overrides: dict[str, object]) -> None:
    result = plan(
        scene_problem("p1_table"),
        "harmonious",
        Budget(max_samples=1500),
        seed=1,
        overrides=overrides,
    )
    assert result.status.value == "SUCCESS", f"{overrides}: {result.message}"
    if overrides.get("goals") == "single":
        assert result.counters.goals == 1


def test_a_regions_file_skips_identification(tmp_path: Path) -> None:
    problem = scene_problem("p1_table")
    reach, _, _ = load_or_build(problem.robot)
    path = save_regions(
        compute_regions(problem.region_inputs(), reach), tmp_path / "p1-regions.npz"
    )
    result = plan(
        problem, "harmonious", Budget(max_samples=800), seed=2, overrides={"regions": str(path)}
    )
    assert result.status.value == "SUCCESS", result.message
    assert result.regions is not None and result.regions.source == str(path)
    other = save_regions(
        compute_regions(scene_problem("p6_narrow_passage").region_inputs(), reach),
        tmp_path / "p6.npz",
    )
    with pytest.raises(ConfigError, match="p6_narrow_passage"):
        plan(problem, "harmonious", Budget(max_samples=100), overrides={"regions": str(other)})


def test_the_prelude_is_the_coupled_planners_first_batch_then_regions_retag() -> None:
    """The prelude draws coupled's own samples: a first path found in it is coupled's path.
    A longer run identifies the regions after the prelude and tags every vertex, prelude
    ones included, by the region of its cell, as the paper's order (prelude=0) does."""
    problem = scene_problem("p3_shelf")
    first = Budget(max_samples=2000, first=True)
    ours = plan(problem, "harmonious", first, seed=0, simplify=None)
    coupled = plan(problem, "coupled", first, seed=0, simplify=None)
    assert ours.status.value == coupled.status.value == "SUCCESS"
    assert ours.counters.samples == 32, "this seed is solved by the first batch"
    assert ours.path is not None and coupled.path is not None
    assert ours.path.waypoints == coupled.path.waypoints
    assert ours.regions is not None and ours.regions.source.startswith("not needed")
    assert ours.counters.time_regions == 0.0

    for prelude in (32, 0):
        result = plan(
            problem, "harmonious", Budget(max_samples=600), seed=4, overrides={"prelude": prelude}
        )
        assert result.status.value == "SUCCESS", result.message
        assert result.regions is not None and result.regions.source == "computed"
        assert result.counters.time_regions > 0
        r = result.regions
        assert r.vertices_manipulation + r.vertices_base == result.counters.vertices
        assert r.vertices_manipulation > 0 and r.vertices_base > 0


def test_retagging_keeps_the_goals_and_reaches_the_connector() -> None:
    problem = scene_problem("p1_table")
    connector = RegionConnector(problem.weights, problem.wraps, 1.5)
    engine = LazyPRMStar(
        problem.checker,
        problem.start,
        problem.weights,
        problem.wraps,
        HarmoniousSampler(
            GRID, _manipulation(), LOWER, UPPER, WEIGHTS, WRAPS, Q_PRE, rho_sample=1.0
        ),
        connector,
        MultiGoal(problem, None, load_or_build(problem.robot)[0]),
    )
    assert engine.goal_source.probability == 0.0, "no inverse reachability yet: no draws"
    engine._add_vertices(problem.start[None], np.full(1, TAG_BASE))
    engine._add_goal(problem.goal)
    held = engine.retag(np.array([TAG_MANIPULATION, TAG_BASE]))
    assert held.tolist() == [TAG_MANIPULATION, engine.goal_tag]
    connector.retag(held)
    assert connector._manipulation[:2].tolist() == [True, True]
