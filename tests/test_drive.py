"""Drives of the base (hsplan.robot.drive): the differential motion's pieces, cost and lower
bound, forward and backward choice, wrap-around, drivability, and every planner, simplifier
and trajectory respecting it; holonomic results unchanged."""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.loading import load_robot_config
from hsplan.errors import ConfigError
from hsplan.planning import Budget, plan
from hsplan.problem import Problem, load_problem
from hsplan.robot.drive import Differential, Drive, drivable
from hsplan.robot.metric import distance, path_length, wrap_angle
from hsplan.robot.model import RobotModel
from hsplan.trajectory.timed import add_trajectory
from hsplan.trajectory.timing import lateral_speed

from .conftest import ROOT

W = np.array([1.0, 1.0, 0.6, 0.4, 0.3])
WRAPS = np.array([False, False, True, False, True])
runner = CliRunner()


def _random(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.uniform(-3.0, 3.0, (n, 5))
    q[:, WRAPS] = wrap_angle(q[:, WRAPS])
    return q


def test_the_cost_is_eq3_over_the_pieces_and_never_below_eq3() -> None:
    rng = np.random.default_rng(0)
    a, b = _random(rng, 2000), _random(rng, 2000)
    a[:50, :2] = b[:50, :2]  # turns in place
    a[50:100, 3:] = b[50:100, 3:]  # the arm still
    drive = Differential(W, WRAPS)
    pieces = drive.pieces(a, b)
    over_pieces = np.array([path_length(c, W, WRAPS) for c in pieces.corners])
    assert np.allclose(pieces.cost, over_pieces, rtol=0, atol=1e-12)
    assert (pieces.cost >= distance(a, b, W, WRAPS) - 1e-12).all()
    assert np.allclose(drive.cost(a[0], b[0]), pieces.cost[0])
    assert (np.diff(pieces.shares, axis=1) >= 0).all() and np.allclose(pieces.shares[:, -1], 1)
    # Every expanded motion is drivable and costs what its motion costs.
    for i in range(0, 2000, 97):
        path = drive.expand(np.stack([a[i], b[i]]))
        assert drivable(path, "differential") is None
        assert path_length(path, W, WRAPS) == pytest.approx(pieces.cost[i], abs=1e-12)
    # A holonomic drive's motion is Eq. 3's straight line.
    straight = Drive(W, WRAPS)
    assert np.allclose(straight.cost(a, b), distance(a, b, W, WRAPS))
    assert straight.expand(a[:3]) is not None and np.array_equal(straight.expand(a[:3]), a[:3])


def test_it_drives_backwards_when_that_turns_less() -> None:
    drive = Differential(W, WRAPS)
    a = np.array([0.0, 0.0, 0.0, 0.1, 0.0])
    behind = np.array([-1.0, 0.0, 0.0, 0.5, 0.0])
    pieces = drive.pieces(a, behind)
    assert np.allclose(pieces.corners[0, :, 2], 0.0), "no turn: straight back"
    assert pieces.cost[0] == pytest.approx(np.hypot(1.0, 0.4 * 0.4))
    ahead = np.array([1.0, 0.0, 0.0, 0.1, 0.0])
    assert drive.cost(a, ahead) == pytest.approx(1.0)
    # Sideways: a quarter turn either way, then a quarter turn back.
    side = np.array([0.0, 1.0, 0.0, 0.1, 0.0])
    assert drive.cost(a, side) == pytest.approx(1.0 + 0.6 * np.pi)
    corners = drive.expand(np.stack([a, side]))
    assert len(corners) == 4 and drivable(corners, "differential") is None


def test_headings_wrap_the_short_way_round() -> None:
    drive = Differential(W, WRAPS)
    a = np.array([0.0, 0.0, 3.1, 0.0, 3.0])
    b = np.array([0.0, 0.0, -3.1, 0.0, -3.0])
    turn = 2 * np.pi - 6.2
    assert drive.cost(a, b) == pytest.approx(np.hypot(0.6 * turn, 0.3 * (2 * np.pi - 6.0)))
    # Driving to a point just behind across the +-pi seam: backwards, no turn.
    start = np.array([0.0, 0.0, np.pi - 1e-3, 0.0, 0.0])
    goal = np.array([1.0, 0.0, np.pi - 1e-3, 0.0, 0.0])
    pieces = drive.pieces(start, goal)
    assert pieces.cost[0] == pytest.approx(1.0 + 2 * 0.6 * 1e-3, abs=1e-9)
    states = pieces.at(np.zeros(11, dtype=int), np.linspace(0, 1, 11), WRAPS)
    assert np.allclose(states[0], start) and np.allclose(states[-1], goal)
    assert (np.abs(states[:, 2]) <= np.pi).all()


def test_a_motion_is_the_exact_reverse_of_the_opposite_one_ties_included() -> None:
    """A roadmap edge is checked one way and driven either way: the same geometry."""
    drive = Differential(W, WRAPS)
    rng = np.random.default_rng(3)
    a, b = _random(rng, 500), _random(rng, 500)
    # Ties: both headings across the line of travel (forwards and backwards turn alike), and
    # turns of exactly pi in place.
    a[:20, :3] = [0.0, 0.0, np.pi / 2]
    b[:20, :3] = [1.0, 0.0, np.pi / 2]
    a[20:40, :3] = [0.5, 0.5, 0.0]
    b[20:40, :3] = [0.5, 0.5, -np.pi]
    there, back = drive.pieces(a, b), drive.pieces(b, a)
    assert np.array_equal(there.corners, back.corners[:, ::-1])
    assert np.allclose(there.shares, 1.0 - back.shares[:, ::-1], atol=1e-12)
    assert np.array_equal(there.cost, back.cost)


def test_drivable_flags_sideways_and_turning_drives() -> None:
    assert drivable(np.array([[0, 0, 0.0], [0, 1, 0.0]]), "differential") == 0
    assert drivable(np.array([[0, 0, 0.0], [0, 1, 0.0]]), "holonomic") is None
    assert drivable(np.array([[0, 0, 0.0], [1, 0, 0.0], [1, 0, 2.0]]), "differential") is None
    assert drivable(np.array([[0, 0, 0.0], [-1, 0, 0.0]]), "differential") is None  # backwards
    assert drivable(np.array([[0, 0, 0.0], [1, 0, 0.01]]), "differential") == 0  # turns
    assert drivable(np.array([[0, 0, 0.0], [1, 0.01, 0.0]]), "differential") == 0  # skews


@cache
def _tiago(drive: str = "differential") -> RobotModel:
    config, path = load_robot_config("tiago")
    base = config.base.model_copy(update={"drive": drive})
    return RobotModel(config.model_copy(update={"base": base}), path)


@cache
def _problem(scene: str, drive: str = "differential") -> Problem:
    return load_problem(ROOT / "scenes" / f"{scene}.yaml", robot=_tiago(drive))


@pytest.mark.parametrize("planner", ["coupled", "harmonious", "decoupled"])
def test_every_planner_hands_out_drivable_checked_paths_and_motions(planner: str) -> None:
    problem = _problem("t1_tiago_table")
    assert problem.robot.drive.kind == "differential"
    result = plan(problem, planner, Budget(max_samples=1500), seed=1)
    assert result.status.value == "SUCCESS", result.message
    assert result.raw_path is not None and result.path is not None
    raw, path = np.asarray(result.raw_path.waypoints), np.asarray(result.path.waypoints)
    assert drivable(raw, "differential") is None and drivable(path, "differential") is None
    assert result.raw_cost == pytest.approx(path_length(raw, problem.weights, problem.wraps))
    assert result.final_cost is not None and result.raw_cost is not None
    assert result.final_cost <= result.raw_cost + 1e-9
    timed = add_trajectory(problem, result)
    assert timed.trajectory is not None, timed.message
    positions = np.asarray(timed.trajectory.positions)
    velocities = np.asarray(timed.trajectory.velocities)
    assert lateral_speed(positions, velocities).max() < 1e-6


def test_a_sideways_path_fails_the_final_check() -> None:
    """plan()'s re-check refuses a path a differential base cannot drive (here the
    holonomic plan of the same problem, which slides sideways)."""
    from hsplan.planning import _path_problem

    holonomic = plan(_problem("t1_tiago_table", "holonomic"), "coupled", Budget(max_samples=800))
    assert holonomic.path is not None
    path = np.asarray(holonomic.raw_path.waypoints if holonomic.raw_path else [])
    assert drivable(path, "differential") is not None
    said = _path_problem(_problem("t1_tiago_table"), path, 0.0025)
    assert "neither a turn in place nor a straight drive" in said


def test_ompl_peers_refuse_a_differential_base() -> None:
    pytest.importorskip("ompl")
    with pytest.raises(ConfigError, match=r"plans holonomic bases only.*drives differential"):
        plan(_problem("t1_tiago_table"), "ompl:RRTConnect", Budget(max_samples=100))
    result = runner.invoke(
        app, ["plan", "t1_tiago_table", "--planner", "ompl:RRTConnect", "--max-samples", "50"]
    )
    assert result.exit_code == 2 and "holonomic bases only" in result.stderr
    assert "Traceback" not in result.stderr


#: Problem 1 and 4 plans (600 samples, seed 0, simplified and timed) as the code before drives
#: computed them (scripts/holonomic_reference.py, run on commit 998b655).
HOLONOMIC = json.loads((ROOT / "tests" / "data" / "holonomic_reference.json").read_text())


@pytest.mark.parametrize("key", sorted(HOLONOMIC["runs"]))
def test_holonomic_results_are_as_before_drives(key: str) -> None:
    """A holonomic robot plans as it did before drives existed: the same status, the same
    work (counts of samples, vertices, edges, checks, searches; a state a certificate proved
    free counts as checked) and the same paths; floats
    within tolerances, since their last bits depend on the CPU's SIMD kernels (a digest of
    them held only on the machine that pinned it)."""
    scene, planner = key.split("/")
    before = HOLONOMIC["runs"][key]
    problem = load_problem(ROOT / "scenes" / f"{scene}.yaml")
    assert problem.robot.drive.kind == "holonomic"
    result = plan(problem, planner, Budget(max_samples=HOLONOMIC["budget"]["max_samples"]), 0)
    if result.status.value == "SUCCESS":
        result = add_trajectory(problem, result)
    assert result.status.value == before["status"], key
    counts = {name: getattr(result.counters, name) for name in before["counts"]}
    # Edge checks skip the states a clearance proves free (hsplan.world.motion_certificates,
    # later than the reference): the same states are visited, some certified, not checked.
    counts["state_checks"] += result.counters.edge_states_certified
    assert counts == before["counts"], key
    for field, now in (("raw_waypoints", result.raw_path), ("waypoints", result.path)):
        if before[field] is None:
            assert now is None, (key, field)
            continue
        assert now is not None, (key, field)
        np.testing.assert_allclose(now.waypoints, before[field], rtol=0, atol=1e-9, err_msg=key)
    assert result.raw_cost == pytest.approx(before["raw_cost"], rel=1e-9), key
    assert result.final_cost == pytest.approx(before["final_cost"], rel=1e-9), key
    duration = result.trajectory.duration if result.trajectory else None
    assert duration == pytest.approx(before["duration"], rel=1e-6), key


def test_the_drive_is_validated_and_shares_the_reachability_map() -> None:
    """And a holonomic config digests as before drives existed (results still replay): the
    PR2's robot_sha256 as recorded before."""
    from pydantic import ValidationError

    from hsplan.config.robot import BaseSpec
    from hsplan.regions.reachability import ReachabilityParams, robot_fingerprint

    with pytest.raises(ValidationError, match="holonomic"):
        BaseSpec.model_validate({"drive": "skid"})
    config, path = load_robot_config("pr2_right_arm")
    assert RobotModel(config, path).digest().startswith("666545e7bdbdbb88")
    assert _tiago("differential").digest() != _tiago("holonomic").digest()
    params = ReachabilityParams()
    assert robot_fingerprint(_tiago("differential"), params) == robot_fingerprint(
        _tiago("holonomic"), params
    )


def test_a_turn_of_pi_is_driven_the_way_it_was_checked() -> None:
    """wrap_angle reads a turn of exactly pi as -pi both ways round: the path keeps the
    turn's middle, so that each direction sweeps the checked half-circle."""
    drive = Differential(W, WRAPS)
    a = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    b = np.array([0.0, 0.0, -np.pi, 0.0, 0.0])
    for p, q in ((a, b), (b, a)):
        pieces = drive.pieces(p, q)
        checked = pieces.at(np.zeros(1, dtype=int), np.array([0.5]), WRAPS)[0]
        path = drive.expand(np.stack([p, q]))
        assert len(path) == 3 and np.allclose(path[1], checked)
    there = drive.pieces(a, b).at(np.zeros(1, dtype=int), np.array([0.5]), WRAPS)[0]
    back = drive.pieces(b, a).at(np.zeros(1, dtype=int), np.array([0.5]), WRAPS)[0]
    assert np.allclose(there, back)
