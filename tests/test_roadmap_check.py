"""Checking a roadmap's edges ahead before it is saved (issue 37, ``--roadmap-check``): every
edge it marks free is free (and every edge it marks confirmed is free at the verification
resolution), every edge it drops collides at one of them, the shortest-path tree from the
roots comes first, one chunk at least, and a budget of 0 leaves the roadmap as it was."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.planning import Budget, plan
from hsplan.planning.engine.edges import VALID, check_edges
from hsplan.planning.engine.lazyprm import VERIFY_FACTOR
from hsplan.planning.registry import make_planner
from hsplan.planning.roadmaps import check_ahead, keep_file, load_roadmap
from hsplan.problem import Problem, load_problem

from .conftest import SCENES

runner = CliRunner()


@pytest.fixture(scope="module")
def run() -> tuple[Problem, Any, Any]:
    problem = load_problem(SCENES / "p3_shelf.yaml")
    planner = make_planner("coupled")
    result = plan(problem, planner, Budget(max_samples=300), seed=0, simplify=None)
    return problem, planner, result


def test_checked_ahead_edges_are_what_a_check_finds(run: tuple[Problem, Any, Any]) -> None:
    problem, planner, result = run
    memory = result._memory
    before = ~np.asarray(memory.valid)
    assert before.sum() > 300  # a lazy roadmap: most edges unchecked
    checked, ahead = check_ahead(memory, problem, planner, 1e9, [problem.start])
    assert ahead.unchecked == 0 and ahead.valid > 0 and ahead.invalid > 0
    assert len(checked.edges) == len(memory.edges) - ahead.invalid
    assert checked.valid.all()

    # Every edge it kept is free, every edge it confirmed is free at the verification
    # resolution, and every edge it dropped collides at one of the two, by the engine's check.
    def verdicts(ids: np.ndarray, resolution: float) -> np.ndarray:
        return check_edges(
            problem.checker.are_free,
            memory.states[memory.edges[ids, 0]],
            memory.states[memory.edges[ids, 1]],
            resolution,
            problem.weights,
            problem.wraps,
        ).verdicts

    index = {tuple(e): i for i, e in enumerate(checked.edges.tolist())}
    at = np.array([index.get(tuple(e), -1) for e in memory.edges.tolist()])
    dropped = np.flatnonzero(at < 0)
    newly_fine = np.flatnonzero((at >= 0) & ~np.asarray(memory.fine))
    newly_fine = newly_fine[checked.fine[at[newly_fine]]]
    coarse = verdicts(np.flatnonzero(at >= 0), planner.params.resolution)
    assert (coarse == VALID).all()
    resolution = planner.params.resolution
    dropped_coarse = verdicts(dropped, resolution)
    dropped_fine = verdicts(dropped, resolution / VERIFY_FACTOR)
    assert ((dropped_coarse != VALID) | (dropped_fine != VALID)).all()
    assert (verdicts(newly_fine, resolution / VERIFY_FACTOR) == VALID).all()
    confirmed = int(checked.fine.sum())
    assert confirmed >= len(memory.states) // 2  # the tree's edges, at least


def test_one_chunk_at_least_and_a_zero_budget(run: tuple[Problem, Any, Any]) -> None:
    problem, planner, result = run
    memory = result._memory
    same, ahead = check_ahead(memory, problem, planner, 0.0, [problem.start])
    assert same is memory and ahead.valid == ahead.invalid == 0
    # A budget that ends after the first chunk: the tree's edges nearest the start, checked
    # and confirmed, and nothing else.
    partly, ahead = check_ahead(memory, problem, planner, 1e-9, [problem.start])
    kept = {tuple(e): i for i, e in enumerate(partly.edges.tolist())}
    newly = [
        e
        for e in range(len(memory.edges))
        if tuple(memory.edges[e].tolist()) not in kept
        or partly.fine[kept[tuple(memory.edges[e].tolist())]] != memory.fine[e]
    ]
    assert 0 < len(newly) <= 256
    assert ahead.valid + ahead.invalid <= 2 * 256
    assert ahead.unchecked == (~partly.valid).sum()


def test_roadmap_check_option(run: tuple[Problem, Any, Any], tmp_path: Path) -> None:
    problem, planner, result = run
    file = tmp_path / "p3.npz"
    kept = keep_file(file, result, problem, planner, 1e9)
    assert isinstance(kept, tuple)
    ahead, saved = kept
    assert ahead.unchecked == 0 and saved.bytes == file.stat().st_size
    assert load_roadmap(file, problem, planner).memory.valid.all()
    # Over the size cap: not written, and said why.
    said = keep_file(tmp_path / "big.npz", result, problem, planner, 0, max_bytes=1000)
    assert isinstance(said, str) and "--roadmap-max-mb" in said
    assert not (tmp_path / "big.npz").exists()
    shown = runner.invoke(app, ["plan", "p3_shelf", "--roadmap-check", "1", "--max-samples", "10"])
    assert shown.exit_code == 2 and "--roadmap-check" in shown.stderr


def test_a_saved_roadmap_keeps_its_checked_edges_and_each_vertexs_shortest(
    run: tuple[Problem, Any, Any],
) -> None:
    from hsplan.planning.roadmaps import sparsify

    _problem, _planner, result = run
    memory = result._memory
    sparse = sparsify(memory, 3)
    kept = {tuple(e) for e in sparse.edges.tolist()}
    edges, costs, valid = memory.edges, memory.costs, np.asarray(memory.valid)
    assert all(tuple(e) in kept for e in edges[valid].tolist())
    assert len(sparse.edges) < len(edges)
    # An unchecked edge is kept exactly when it is among the 3 shortest unchecked edges of
    # one of its ends (ties by order).
    unchecked = np.flatnonzero(~valid)
    for v in range(len(memory.states)):
        mine = unchecked[(edges[unchecked] == v).any(axis=1)]
        shortest = mine[np.lexsort((mine, costs[mine]))][:3]
        assert all(tuple(edges[e].tolist()) in kept for e in shortest)
    for e in unchecked.tolist():
        if tuple(edges[e].tolist()) not in kept:
            continue
        ranks = []
        for v in edges[e].tolist():
            mine = unchecked[(edges[unchecked] == v).any(axis=1)]
            order = mine[np.lexsort((mine, costs[mine]))]
            ranks.append(int(np.flatnonzero(order == e)[0]))
        assert min(ranks) < 3
    np.testing.assert_array_equal(
        sparse.valid,
        [tuple(e) in {tuple(x) for x in edges[valid].tolist()} for e in sparse.edges.tolist()],
    )


def test_a_saved_roadmap_is_thinned_to_its_cap(run: tuple[Problem, Any, Any]) -> None:
    """Over the cap, a roadmap keeps every vertex of a checked edge and a seeded uniform draw
    of the others, with every edge between kept vertices as it was."""
    from hsplan.planning.roadmaps import thin

    _problem, _planner, result = run
    memory = result._memory
    assert thin(memory, len(memory.states), np.random.default_rng(0)) is memory
    cap = len(memory.states) // 2
    thinned = thin(memory, cap, np.random.default_rng(0))
    again = thin(memory, cap, np.random.default_rng(0))
    np.testing.assert_array_equal(thinned.states, again.states)
    valid = np.asarray(memory.valid)
    checked_vertices = np.unique(memory.edges[valid].ravel())
    assert len(thinned.states) == max(cap, len(checked_vertices))
    # Rows of the kept vertices, found again by their configurations.
    row = {tuple(q): i for i, q in enumerate(memory.states.tolist())}
    kept = np.array([row[tuple(q)] for q in thinned.states.tolist()])
    assert set(checked_vertices.tolist()) <= set(kept.tolist())
    inside = np.isin(memory.edges, kept).all(axis=1)
    expected = {
        (int(a), int(b)): (float(c), bool(v))
        for (a, b), c, v in zip(
            memory.edges[inside], memory.costs[inside], valid[inside], strict=True
        )
    }
    found = {
        (int(kept[a]), int(kept[b])): (float(c), bool(v))
        for (a, b), c, v in zip(thinned.edges, thinned.costs, thinned.valid, strict=True)
    }
    assert found == expected
