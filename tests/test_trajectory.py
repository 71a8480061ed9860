"""Trajectories (hsplan.trajectory): blended geometry, TOPP-RA timing under the applied limits,
every sample checked; and the `plan` options that control simplification and timing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.robot import RobotConfig
from hsplan.errors import RobotModelError
from hsplan.planning import Budget, PlanResult, SimplifyOptions, plan
from hsplan.planning.result import Trajectory
from hsplan.problem import Problem, load_problem
from hsplan.robot.limits import applied_limits
from hsplan.robot.metric import difference
from hsplan.robot.model import RobotModel
from hsplan.trajectory.blend import BlendedPath, corners
from hsplan.trajectory.timed import add_trajectory
from hsplan.trajectory.timing import SampleCollision, TimingSpace, time_path

from .conftest import SCENES

runner = CliRunner()
KEYS = {
    "joint_names",
    "time",
    "positions",
    "velocities",
    "accelerations",
    "velocity_limits",
    "acceleration_limits",
    "duration",
}


@pytest.fixture(scope="module")
def p1(pr2: RobotModel) -> Problem:
    return load_problem(SCENES / "p1_table.yaml", robot=pr2)


@pytest.fixture(scope="module")
def timed(p1: Problem) -> PlanResult:
    result = plan(
        p1,
        "harmonious",
        Budget(max_samples=3000),
        seed=2,
        simplify=SimplifyOptions(time=None, rounds=30),
    )
    return add_trajectory(p1, result)


def _derivatives(t: Trajectory, wraps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations by finite differences of the positions (on the circle
    for wrapping entries)."""
    time = np.asarray(t.time)
    p = np.asarray(t.positions)
    dt = np.diff(time)[:, None]
    v = difference(p[:-1], p[1:], wraps) / dt
    a = np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))
    return v, a


def test_trajectory_keys_ends_and_timing(timed: PlanResult, p1: Problem) -> None:
    t = timed.trajectory
    assert t is not None, timed.message
    assert set(json.loads(t.model_dump_json())) == KEYS
    assert t.joint_names == timed.path.joint_names  # type: ignore[union-attr]
    time = np.asarray(t.time)
    assert time[0] == 0.0 and np.all(np.diff(time) > 0)
    assert time[-1] == pytest.approx(t.duration)
    assert np.allclose(np.diff(time)[:-1], 0.01)  # 100 Hz, the last step shorter
    p, v = np.asarray(t.positions), np.asarray(t.velocities)
    path = np.asarray(timed.path.waypoints)  # type: ignore[union-attr]
    assert np.array_equal(p[0], p1.start) and np.array_equal(p[-1], path[-1])
    assert np.all(v[0] == 0) and np.all(v[-1] == 0), "not at rest at the ends"
    shapes = {np.shape(getattr(t, k)) for k in ("positions", "velocities", "accelerations")}
    assert shapes == {(len(time), p1.robot.dof)}


def test_finite_differences_stay_within_the_applied_limits(timed: PlanResult, p1: Problem) -> None:
    t = timed.trajectory
    assert t is not None
    v, a = _derivatives(t, p1.wraps)
    vmax, amax = np.asarray(t.velocity_limits), np.asarray(t.acceleration_limits)
    assert np.all(np.abs(v) <= vmax * 1.01), (np.abs(v) / vmax).max(axis=0)
    assert np.all(np.abs(a) <= amax * 1.01), (np.abs(a) / amax).max(axis=0)
    # The reported derivatives are the trajectory's own (not only within the limits).
    assert np.all(np.abs(np.asarray(t.velocities)) <= vmax * (1 + 1e-6))
    assert np.all(np.abs(np.asarray(t.accelerations)) <= amax * (1 + 1e-6))
    # And TOPP-RA used them: some entry runs at its limit somewhere (time-optimal).
    assert (np.abs(np.asarray(t.velocities)) / vmax).max() > 0.9


def test_arm_velocity_limits_are_at_most_the_urdfs(pr2: RobotModel) -> None:
    velocity, acceleration = applied_limits(pr2)
    urdf = np.asarray(pr2.pin_model.velocityLimit)
    own = np.array([urdf[pr2.pin_model.joints[j.pin_id].idx_v] for j in pr2.arm_joints])
    assert np.all(velocity[3:] <= own + 1e-12)
    limits = pr2.config.limits
    assert velocity[0] == pytest.approx(limits.base_linear_velocity / np.sqrt(2))
    assert np.hypot(velocity[0], velocity[1]) == pytest.approx(limits.base_linear_velocity)
    assert velocity[2] == limits.base_angular_velocity
    assert np.all(acceleration > 0)


def test_every_sample_is_collision_free_and_in_bounds(timed: PlanResult, p1: Problem) -> None:
    t = timed.trajectory
    assert t is not None
    p = np.asarray(t.positions)
    assert p1.checker.are_free(p).all()
    assert all(p1.in_bounds(q) for q in p)


def test_blended_geometry_is_c1_with_the_stated_derivatives() -> None:
    rng = np.random.default_rng(0)
    points = np.cumsum(rng.normal(size=(6, 4)), axis=0)
    c = corners(points, deviation=0.2)
    path = BlendedPath(c, 0, len(points) - 1)
    s = np.linspace(0, path.length, 4001)
    q, dq, ddq = path(s), path(s, 1), path(s, 2)
    h = s[1] - s[0]
    assert np.allclose(np.gradient(q, h, axis=0)[1:-1], dq[1:-1], atol=5e-3)
    assert np.allclose(np.linalg.norm(dq, axis=1)[np.abs(ddq).sum(axis=1) == 0], 1.0)
    # Within ``deviation`` of the corners, and through the ends.
    assert np.allclose(q[0], points[0]) and np.allclose(q[-1], points[-1])
    for j in range(1, len(points) - 1):
        assert np.linalg.norm(q - points[j], axis=1).min() <= 0.2 + 1e-4  # sampled


def _on_edges(qs: np.ndarray) -> np.ndarray:
    """Free only on the edges (0, 0) -> (1, 0) -> (1, 1) of the corner tests."""
    qs = np.atleast_2d(qs)
    return (np.abs(qs[:, 1]) < 1e-9) | (np.abs(qs[:, 0] - 1.0) < 1e-9)


def _corner_space() -> TimingSpace:
    """A 4-dof space where everything off those edges collides."""
    return TimingSpace(
        are_free=_on_edges,
        weights=np.ones(4),
        wraps=np.zeros(4, dtype=bool),
        resolution=0.0025,
        velocity=np.full(4, 0.5),
        acceleration=np.full(4, 1.0),
    )


def test_a_colliding_blend_becomes_a_stop() -> None:
    """Where everything off the straight edges collides, the motion stops at the corner."""
    points = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]])

    space = _corner_space()
    out = time_path(points, space, rate=200.0)
    assert out.stops == 1 and out.blends == 0
    corner = np.argmin(np.linalg.norm(out.positions - points[1], axis=1))
    assert np.linalg.norm(out.positions[corner] - points[1]) < 1e-3
    assert np.abs(out.velocities[corner]).max() < 0.05  # at (almost) rest at the corner
    assert _on_edges(out.positions).all()


def test_a_repeated_waypoint_keeps_its_corner() -> None:
    """A, B, B, C: the corner at B stays (one copy of B goes), no edge A -> C appears."""
    points = np.array(
        [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]]
    )

    space = _corner_space()
    out = time_path(points, space, rate=200.0)
    assert out.stops == 1 and _on_edges(out.positions).all()


def test_a_sample_inside_a_sliver_between_check_states_is_refused() -> None:
    """Timing takes the path's edges as checked, but checks every sample it reports: one
    that collides (on a real path: a contact thinner than the edge check's spacing) is
    refused, and said, instead of handed out."""
    points = np.array([[0.0, 0.0], [1.0, 0.0]])
    space = TimingSpace(
        are_free=lambda qs: ~((np.atleast_2d(qs)[:, 0] > 0.4) & (np.atleast_2d(qs)[:, 0] < 0.6)),
        weights=np.ones(2),
        wraps=np.zeros(2, dtype=bool),
        resolution=0.0025,
        velocity=np.full(2, 0.5),
        acceleration=np.full(2, 1.0),
    )
    with pytest.raises(SampleCollision, match="grazes an obstacle"):
        time_path(points, space, rate=100.0)


def test_a_velocity_above_the_urdfs_is_refused(pr2: RobotModel) -> None:
    data = pr2.config.model_dump()
    data["limits"]["arm_velocity"] = {"r_shoulder_pan_joint": 9.0}
    with pytest.raises(RobotModelError, match=r"limits\.arm_velocity\.r_shoulder_pan_joint"):
        RobotModel(RobotConfig.model_validate(data), pr2.config_path)


@pytest.mark.parametrize(
    "limits, field",
    [
        ({"base_linear_velocity": -1.0}, "base_linear_velocity"),
        ({"base_linear_acceleration": 1e-300}, "base_linear_acceleration"),
        ({"arm_acceleration": float("nan")}, "arm_acceleration"),
        ({"arm_velocity_scale": 1.5}, "arm_velocity_scale"),
        ({"arm_accelerations": {"no_such_joint": 1.0}}, "no_such_joint"),
    ],
)
def test_bad_limits_name_the_field(
    tmp_path: Path, pr2: RobotModel, limits: dict, field: str
) -> None:  # type: ignore[type-arg]
    import yaml

    source = Path(pr2.config_path)  # type: ignore[arg-type]
    data = yaml.safe_load(source.read_text())
    data["limits"] = limits
    data["urdf"] = {"package": "example-robot-data", "path": data["urdf"]["path"]}
    data["srdf"] = {"package": "example-robot-data", "path": data["srdf"]["path"]}
    robot = tmp_path / "robot.yaml"
    robot.write_text(yaml.safe_dump(data).replace("nan", ".nan"))
    scene = tmp_path / "scene.yaml"
    scene.write_text(
        (SCENES / "p1_table.yaml").read_text().replace("robot: pr2_right_arm", f"robot: {robot}")
    )
    result = runner.invoke(app, ["validate", str(scene)])
    assert result.exit_code == 2, result.output
    assert field in result.stderr and "Traceback" not in result.output


def _plan(tmp_path: Path, *args: str) -> tuple[int, dict, str]:  # type: ignore[type-arg]
    out = tmp_path / "r.json"
    result = runner.invoke(
        app, ["plan", "p1_table", "--max-samples", "2000", "--out", str(out), "-q", *args]
    )
    data = json.loads(out.read_text()) if out.exists() else {}
    return result.exit_code, data, result.stderr


def test_plan_simplifies_and_times_by_default(tmp_path: Path) -> None:
    code, data, _ = _plan(tmp_path)
    assert code == 0
    assert data["raw_cost"] >= data["final_cost"] and data["counters"]["time_simplify"] > 0
    assert data["trajectory"]["duration"] > 0 and data["counters"]["time_trajectory"] > 0
    # Deterministic with --max-samples and no --time: simplification runs on rounds alone.
    assert _plan(tmp_path, "--seed", "0")[1]["path"] == data["path"]


def test_plan_raw_and_no_trajectory(tmp_path: Path) -> None:
    code, data, _ = _plan(tmp_path, "--raw", "--no-trajectory")
    assert code == 0
    assert data["path"] == data["raw_path"] and data["final_cost"] == data["raw_cost"]
    assert data["trajectory"] is None and data["counters"]["time_simplify"] == 0


def test_plan_rate(tmp_path: Path) -> None:
    code, data, _ = _plan(tmp_path, "--rate", "20", "--raw")
    assert code == 0
    assert np.allclose(np.diff(data["trajectory"]["time"])[:-1], 0.05)


@pytest.mark.parametrize(
    "args, option",
    [
        (["--rate", "0"], "--rate"),
        (["--rate", "5000"], "--rate"),
        (["--rate", "nan"], "--rate"),
        (["--simplify-time", "0"], "--simplify-time"),
        (["--simplify-time", "-1"], "--simplify-time"),
    ],
)
def test_plan_refuses_bad_timing_options(tmp_path: Path, args: list[str], option: str) -> None:
    code, data, err = _plan(tmp_path, *args)
    assert code == 2 and option in err and not data


def test_result_schema_has_the_trajectory() -> None:
    result = runner.invoke(app, ["schema", "result"])
    schema = json.loads(result.stdout)
    assert set(schema["$defs"]["Trajectory"]["properties"]) == KEYS
    assert {"raw_path", "raw_cost", "trajectory"} <= set(schema["properties"])


def test_a_simplified_path_whose_samples_collide_gives_way_to_the_raw_one(
    timed: PlanResult, p1: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Where the simplified path's samples touch an obstacle, the result hands out the
    planner's own path, timed, and says why."""
    from hsplan.trajectory import timed as module

    assert timed.raw_path is not None and timed.raw_path != timed.path
    real = module.time_path
    simplified = timed.path.waypoints  # type: ignore[union-attr]

    def grazing(path: np.ndarray, *args: object, **kwargs: object) -> object:
        if np.array_equal(path, np.asarray(simplified)):
            raise SampleCollision("the trajectory's sample at 1.000 s collides")
        return real(path, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(module, "time_path", grazing)
    out = add_trajectory(p1, timed.model_copy(update={"trajectory": None}))
    assert out.path == timed.raw_path and out.final_cost == timed.raw_cost
    assert out.trajectory is not None
    assert np.array_equal(out.trajectory.positions[-1], timed.raw_path.waypoints[-1])
    assert "the simplified path was dropped" in out.message


def test_an_unsimplified_path_whose_samples_collide_has_no_trajectory(
    timed: PlanResult, p1: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With no simplified path (--raw), there is nothing to drop: no trajectory, and why."""
    from hsplan.trajectory import timed as module

    def grazing(*args: object, **kwargs: object) -> object:
        raise SampleCollision("the trajectory's sample at 1.000 s collides")

    monkeypatch.setattr(module, "time_path", grazing)
    raw = timed.model_copy(update={"path": timed.raw_path, "trajectory": None})
    out = add_trajectory(p1, raw)
    assert out.trajectory is None and out.path == timed.raw_path
    assert out.message.endswith("no trajectory: the trajectory's sample at 1.000 s collides")
    assert "dropped" not in out.message
