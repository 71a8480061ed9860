"""OMPL's planners as peers: what they see of the space, and what comes back."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.errors import ConfigError
from hsplan.planning import Budget, PlanStatus, plan
from hsplan.planning.planners import ompl_peers
from hsplan.planning.planners.ompl_peers import PEERS, ScaledSpace
from hsplan.planning.registry import make_planner, planner_names
from hsplan.robot.metric import edge_points, path_length
from tests.scene_checks import scene_problem

from .conftest import SCENES

runner = CliRunner()
WEIGHTS = np.array([1.0, 1.0, 0.4, 0.9, 0.2])
LOWER = np.array([-2.0, -1.0, -np.pi, -1.5, -np.pi])
UPPER = np.array([2.0, 1.0, np.pi, 0.5, np.pi])
WRAPS = np.array([False, False, True, False, True])


def test_every_peer_is_registered() -> None:
    names = set(planner_names())
    assert {p.name for p in PEERS} <= names
    assert {f"ompl:{n}" for n in ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar")} <= names
    assert {"ompl:AORRTC", "ompl:PRMstar", "ompl:FMT", "decoupled", "coupled"} <= names


def test_scaled_coordinates_round_trip_and_bound_the_circle() -> None:
    space = ScaledSpace(WEIGHTS, LOWER, UPPER, WRAPS)
    qs = np.random.default_rng(0).uniform(LOWER, UPPER, size=(1000, 5))
    assert np.allclose(space.unscaled(space.scaled(qs)), qs, rtol=0, atol=1e-12)
    assert np.allclose(space.lower, np.where(WRAPS, -np.pi, LOWER) * WEIGHTS)
    assert np.allclose(space.upper, np.where(WRAPS, np.pi, UPPER) * WEIGHTS)
    # OMPL's Euclidean distance in scaled coordinates is Eq. 3 without wrap-around.
    a, b = qs[:500], qs[500:]
    euclid = np.linalg.norm(space.scaled(a) - space.scaled(b), axis=1)
    no_wrap = np.zeros(5, dtype=bool)
    assert np.allclose(
        euclid, [path_length(np.stack([x, y]), WEIGHTS, no_wrap) for x, y in zip(a, b, strict=True)]
    )


def test_paths_across_pi_are_split_so_hsplan_reads_the_same_motion() -> None:
    """OMPL moves the heading from -3 to 3 through 0 (no wrap); hsplan would go the short way
    through pi, so the segment is split into pieces that hsplan interpolates identically."""
    space = ScaledSpace(WEIGHTS, LOWER, UPPER, WRAPS)
    a = np.array([0.0, 0.0, -3.0, 0.0, 2.9])
    b = np.array([1.0, 0.5, 3.0, -1.0, -3.0])
    path = space.path(space.scaled(np.stack([a, b])))
    assert np.allclose(path[0], a) and np.allclose(path[-1], b)
    assert len(path) > 2
    straight = np.linalg.norm((b - a) * WEIGHTS)
    assert path_length(path, WEIGHTS, WRAPS) == pytest.approx(straight)
    # Every point hsplan visits along the split path lies on OMPL's straight segment.
    for p, q in pairwise(path):
        points = edge_points(p, q, 0.01, WEIGHTS, WRAPS)
        t = (points[:, 0] - a[0]) / (b[0] - a[0])
        line = a + t[:, None] * (b - a)
        line[:, WRAPS] = (line[:, WRAPS] + np.pi) % (2 * np.pi) - np.pi
        assert np.allclose(points, line, atol=1e-9)


def test_rrtconnect_is_deterministic_per_seed() -> None:
    problem = scene_problem("p3_shelf")
    runs = [
        plan(problem, "ompl:RRTConnect", Budget(time=30, max_samples=20000), seed=s)
        for s in (5, 5, 6)
    ]
    assert all(r.raw_path is not None for r in runs)
    # The planner's own path repeats (simplification after it runs on the clock here).
    assert runs[0].raw_path.waypoints == runs[1].raw_path.waypoints  # type: ignore[union-attr]
    assert runs[0].raw_path.waypoints != runs[2].raw_path.waypoints  # type: ignore[union-attr]


def test_multi_goal_region_ends_at_one_of_its_goals() -> None:
    problem = scene_problem("p1_table")
    result = plan(
        problem,
        "ompl:RRTConnect",
        Budget(time=30, max_samples=20000),
        seed=2,
        overrides={"goals": "multi", "max_goals": 4},
    )
    assert result.status is PlanStatus.SUCCESS, result.message
    assert result.counters.goals >= 2
    assert result.counters.time_goals > 0


def test_a_peer_that_finds_nothing_times_out() -> None:
    result = plan(scene_problem("p6_narrow_passage"), "ompl:RRTConnect", Budget(max_samples=50))
    assert result.status is PlanStatus.TIMED_OUT and result.path is None
    assert result.stopped_by == "samples" and result.final_cost is None


def test_peer_parameters_reach_ompl_and_are_validated() -> None:
    planner = make_planner("ompl:RRTstar", {"range": 0.5, "goal_bias": 0.2})
    assert isinstance(planner, ompl_peers.OMPLPlanner)
    run = ompl_peers._OMPLRun(planner, scene_problem("p1_table"), Budget(max_samples=1), 0, None)
    assert run.ompl_planner.getRange() == 0.5
    assert run.ompl_planner.getGoalBias() == pytest.approx(0.2)
    default = ompl_peers._OMPLRun(
        make_planner("ompl:RRTstar"), scene_problem("p1_table"), Budget(max_samples=1), 0, None
    )
    assert default.ompl_planner.getGoalBias() == pytest.approx(0.05)  # OMPL's own default
    with pytest.raises(ConfigError, match="goal_bias"):
        make_planner("ompl:RRTstar", {"goal_bias": 2})
    with pytest.raises(
        ConfigError, match="valid choices: fine_motions, goals, max_goals, range, resolution"
    ):
        make_planner("ompl:RRTConnect", {"rewire_factor": 1.0})


@pytest.fixture
def broken_ompl(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """OMPL that fails to import, as a broken install would."""
    monkeypatch.setitem(sys.modules, "ompl", None)
    ompl_peers._ompl.cache_clear()
    yield
    monkeypatch.undo()
    ompl_peers._ompl.cache_clear()


@pytest.mark.usefixtures("broken_ompl")
def test_a_broken_ompl_makes_only_the_peers_unavailable() -> None:
    with pytest.raises(ConfigError, match="OMPL planners are unavailable"):
        make_planner("ompl:BITstar")
    listed = runner.invoke(app, ["planners", "--json"])
    assert listed.exit_code == 0, listed.stderr
    rows = {row["name"]: row for row in json.loads(listed.stdout)}
    assert "importing ompl failed" in rows["ompl:BITstar"]["unavailable"]
    assert rows["coupled"]["unavailable"] is None
    scene = str(SCENES / "p1_table.yaml")
    failed = runner.invoke(app, ["plan", scene, "--planner", "ompl:FMT", "--max-samples", "10"])
    assert failed.exit_code == 2 and "OMPL planners are unavailable" in failed.stderr
    assert "Traceback" not in failed.stderr + failed.stdout
    make_planner("coupled")


def test_prmstar_refuses_a_goal_region() -> None:
    """PRM*'s solution thread would add the region's goal states through the Python checker
    while the planning thread holds the interpreter: refused up front, not a hang."""
    with pytest.raises(ConfigError, match="PRMstar takes goals: single only"):
        make_planner("ompl:PRMstar", {"goals": "multi"})


def test_no_ompl_noise_reaches_the_terminal(tmp_path: Path) -> None:
    """OMPL's log lines and its bindings' "leaked instance" report at interpreter exit."""
    out = tmp_path / "r.json"
    command = [sys.executable, "-c", "from hsplan.cli import main; main()", "plan"]
    command += [str(SCENES / "p1_table.yaml")]
    command += ["--planner", "ompl:RRTstar", "--max-samples", "300", "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(out.read_text())["planner"] == "ompl:RRTstar"
    for noise in ("leaked", "nanobind", "Info:", "Warning:", "Debug:"):
        assert noise not in done.stderr + done.stdout, noise


def test_solution_ends_are_checked() -> None:
    start, goal, x = np.zeros(3), np.ones(3), np.full(3, 0.5)
    goals = goal[None]
    ends = ompl_peers.solution_ends
    assert ends(np.array([start, x, goal]), start, goals) == "forward"
    assert ends(np.array([goal, x, start]), start, goals) == "reversed"
    assert ends(np.array([goal, x, goal]), start, goals) is None  # AORRTC's, see below
    assert ends(np.array([start + 1e-9, goal]), start, goals) == "forward"  # round-off
    assert ends(np.array([start + 1e-3, goal]), start, goals) is None
    assert ends(np.array([start]), start, goals) is None


def test_aorrtc_never_hands_out_a_path_it_did_not_join_to_the_start() -> None:
    # OMPL 2.0's AORRTC ends this run with the solution goal -> x -> goal (its connect step
    # can take both halves from the goal tree, and a GoalState accepts any start/goal pair).
    # The adapter used to overwrite the path's first state with the start, so the segment
    # start -> x was never checked and the final re-check rejected it (INVALID_PATH). Such a
    # solution is now dropped, saying why.
    result = plan(
        scene_problem("p1_table", seed=2), "ompl:AORRTC", Budget(time=30, max_samples=500), seed=2
    )
    assert result.status is PlanStatus.TIMED_OUT, result.status
    assert "did not run from the start to a goal" in result.message
    assert result.path is None and result.cost_trace == []
    # A well-formed run of the same planner still returns its path, from the start.
    problem = scene_problem("p1_table")
    good = plan(problem, "ompl:AORRTC", Budget(time=30, max_samples=3000), seed=0)
    assert good.status is PlanStatus.SUCCESS, good.message
    assert good.raw_path is not None
    assert np.allclose(good.raw_path.waypoints[0], problem.start)


def test_peer_motions_are_checked_at_the_recheck_resolution() -> None:
    # AORRTC shortcuts its own solutions (OMPL's PathSimplifier); on problem 5 at this cap a
    # shortcut is free at the edge resolution and collides at a quarter of it. hsplan's
    # engine confirms its solution edges at that finer resolution; OMPL's planners cannot,
    # so AORRTC's motions are checked at it (fine_motions, its default; the other peers
    # keep the engine's edge resolution).
    from hsplan.planning.registry import resolve_params

    assert resolve_params("ompl:AORRTC", {}).fine_motions is True  # type: ignore[attr-defined]
    assert resolve_params("ompl:RRTConnect", {}).fine_motions is False  # type: ignore[attr-defined]
    problem = scene_problem("p5_bad_posture")
    budget = Budget(time=60, max_samples=3000)
    fine = plan(problem, "ompl:AORRTC", budget, seed=0, simplify=None)
    assert fine.status is PlanStatus.SUCCESS, fine.message
    coarse = plan(
        problem, "ompl:AORRTC", budget, seed=0, simplify=None, overrides={"fine_motions": False}
    )
    assert coarse.status is PlanStatus.INVALID_PATH, coarse.status
    assert fine.counters.edge_states > 2 * coarse.counters.edge_states
