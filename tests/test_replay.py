"""3D replays: `hsplan replay`, `plan --html`, `regions --html` (pages read back, no browser)."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from hsplan.cli import app
from hsplan.config.base import content_digest
from hsplan.config.data import bundled_scenes
from hsplan.config.loading import load_robot_config, load_scene
from hsplan.errors import HsplanError
from hsplan.planning.result import PlanResult, Trajectory
from hsplan.robot.ik import pose_error
from hsplan.robot.metric import along, difference, wrap_angle
from hsplan.robot.model import RobotModel
from hsplan.trajectory.carried import carried_of
from hsplan.viewer.meshes import TriangleMesh, decimate, merged_boxes
from hsplan.viewer.replay import (
    BASE_SPEED,
    JOINT_SPEED,
    MAX_DURATION,
    MAX_FRAMES,
    TURN_SPEED,
    carried_poses,
    load_result,
    replay_page,
    replay_states,
    trajectory_states,
    view_of,
)
from hsplan.viewer.three import read_commands

from .conftest import SCENES, record_pose

runner = CliRunner()


def _animation(page: str) -> dict[str, Any]:
    (command,) = [c for c in read_commands(page) if c["type"] == "set_animation"]
    (animation,) = command["animations"]
    return dict(animation["clip"])


def _tracks(page: str) -> dict[str, dict[str, Any]]:
    return {t["name"]: t for t in _animation(page)["tracks"]}


def test_one_frame_per_interpolated_state_from_start_to_goal(
    p3_replay: tuple[Path, Path], pr2: RobotModel, tmp_path: Path
) -> None:
    """Without a trajectory (older results, timing off) the replay times the path itself."""
    data = json.loads(p3_replay[0].read_text())
    out = tmp_path / "untimed.json"
    out.write_text(json.dumps({**data, "trajectory": None}))
    path = np.asarray(data["path"]["waypoints"])
    # The duration, independently: each segment as long as its slowest coordinate needs.
    speeds = np.array(
        [BASE_SPEED, BASE_SPEED, TURN_SPEED]
        + [
            min(
                JOINT_SPEED,
                float(pr2.pin_model.velocityLimit[pr2.pin_model.joints[j.pin_id].idx_v]),
            )
            for j in pr2.arm_joints
        ]
    )
    deltas = np.abs(difference(path[:-1], path[1:], pr2.wraps))
    duration = float(np.max(deltas / speeds, axis=1).sum())
    for fps in (10, 30):
        page = tmp_path / f"{fps}.html"
        result = runner.invoke(app, ["replay", str(out), "--html", str(page), "--fps", str(fps)])
        assert result.exit_code == 0, result.output
        text = page.read_text()
        clip = _animation(text)
        assert clip["fps"] == fps
        assert f"waypoints, {duration:.1f} s at {fps} fps." in text
        frames = math.ceil(duration * fps - 1e-9) + 1
        tracks = _tracks(text)
        # Two tracks (position, quaternion) per reduced-model joint that carries meshes.
        assert len(tracks) == 2 * (len(pr2.arm_joints) + 1)
        for track in tracks.values():
            assert np.array_equal(track["times"], np.arange(frames, dtype=np.float32))
        # First frame at the start, last at the goal: the joints' world placements, positions
        # and orientations (three.js quaternions are x, y, z, w).
        placements = pr2.joint_placements(path[[0, -1]])
        for j in range(1, pr2.pin_model.njoints):
            position = tracks[f"joint{j}.position"]["values"].reshape(-1, 3)
            quaternion = tracks[f"joint{j}.quaternion"]["values"].reshape(-1, 4)
            assert len(position) == len(quaternion) == frames
            for frame, placement in ((0, placements[0, j]), (-1, placements[1, j])):
                assert np.allclose(position[frame], placement[:3, 3], atol=1e-5)
                rotation = Rotation.from_quat(quaternion[frame]).as_matrix()
                assert np.allclose(rotation, placement[:3, :3], atol=1e-5)
        # The gripper of the last frame, as the page places it, is at the scene's target.
        ee = pr2.ee_joint
        pose = np.eye(4)
        pose[:3, :3] = Rotation.from_quat(
            tracks[f"joint{ee}.quaternion"]["values"][-4:]
        ).as_matrix()
        pose[:3, 3] = tracks[f"joint{ee}.position"]["values"][-3:]
        position_error, angle_error = pose_error(pose @ pr2.ee_placement, _goal_pose("p3_shelf"))
        assert position_error < 1e-3 and angle_error < 1e-2
        motion = replay_states(path, pr2, fps)
        states = motion.states
        assert motion.scale == 1.0 and len(states) == frames
        assert motion.duration == pytest.approx(duration)
        assert np.array_equal(states[0], path[0]) and np.array_equal(states[-1], path[-1])
        # The interpolation stays on the path: every state lies on one of its segments.
        steps = np.abs(difference(states[:-1], states[1:], pr2.wraps))
        assert np.all(np.max(steps / speeds, axis=1) <= 1.0 / fps + 1e-9)


def _goal_pose(scene: str) -> np.ndarray:
    return load_scene(SCENES / f"{scene}.yaml").goal.pose()


def _timed(path: np.ndarray, robot: RobotModel, speed: float = 0.3) -> dict[str, Any]:
    """A trajectory through ``path`` at a made-up constant ``speed`` [m/s, rad/s] of the
    slowest coordinate, sampled at the waypoints and 30 % into every segment: unevenly."""
    deltas = difference(path[:-1], path[1:], robot.wraps)
    times = np.max(np.abs(deltas), axis=1) / speed
    rows, clock = [path[0]], [0.0]
    for q, delta, length, t in zip(path[:-1], deltas, times, np.cumsum(times), strict=True):
        rows += [np.where(robot.wraps, wrap_angle(q + 0.3 * delta), q + 0.3 * delta), q + delta]
        clock += [t - 0.7 * length, t]
    positions = np.asarray(rows)
    positions[:, robot.wraps] = wrap_angle(positions[:, robot.wraps])
    zeros = np.zeros_like(positions).tolist()
    return {
        "joint_names": robot.joint_names,
        "time": clock,
        "positions": positions.tolist(),
        "velocities": zeros,
        "accelerations": zeros,
        "velocity_limits": [speed] * robot.dof,
        "acceleration_limits": [1.0] * robot.dof,
        "duration": clock[-1],
    }


def _along(trajectory: dict[str, Any], times: np.ndarray, wraps: np.ndarray) -> np.ndarray:
    """The trajectory's positions at ``times`` [s], interpolated coordinate by coordinate
    (wrapping ones unwrapped first)."""
    positions = np.asarray(trajectory["positions"])
    positions[:, wraps] = np.unwrap(positions[:, wraps], axis=0)
    states = np.column_stack([np.interp(times, trajectory["time"], c) for c in positions.T])
    states[:, wraps] = wrap_angle(states[:, wraps])
    return states


def test_a_timed_trajectory_plays_in_real_time(
    p3_replay: tuple[Path, Path], pr2: RobotModel, tmp_path: Path
) -> None:
    """A result with a trajectory: the animation lasts as long as it, and each frame shows
    the trajectory at that frame's time (1 / fps apart, the last one at its end)."""
    data = json.loads(p3_replay[0].read_text())
    trajectory = _timed(np.asarray(data["path"]["waypoints"]), pr2)
    duration = trajectory["duration"]
    assert len(set(np.round(np.diff(trajectory["time"]), 6))) > 3  # spaced unevenly
    timed = tmp_path / "timed.json"
    timed.write_text(json.dumps({**data, "trajectory": trajectory}))
    page = tmp_path / "timed.html"
    fps = 30
    result = runner.invoke(app, ["replay", str(timed), "--html", str(page), "--fps", str(fps)])
    assert result.exit_code == 0, result.output
    assert f"{duration:.1f} s at {fps} fps" in result.output
    text = page.read_text()
    assert f"the timed trajectory ({duration:.1f} s) at {fps} fps." in text
    clip = _animation(text)
    tracks = _tracks(text)
    times = tracks["joint1.position"]["times"]  # [frames]
    frames = math.ceil(duration * fps - 0.01) + 1
    assert len(times) == frames and np.array_equal(times[:-1], np.arange(frames - 1))
    assert times[-1] / clip["fps"] == pytest.approx(duration, rel=1e-6)
    # Every frame where the trajectory puts the robot at that time: the base and the gripper.
    placements = pr2.joint_placements(_along(trajectory, times / fps, pr2.wraps))
    for j in (1, pr2.ee_joint):
        position = tracks[f"joint{j}.position"]["values"].reshape(-1, 3)
        assert np.allclose(position, placements[:, j, :3, 3], atol=1e-4), j
        rotation = Rotation.from_quat(tracks[f"joint{j}.quaternion"]["values"].reshape(-1, 4))
        assert np.allclose(rotation.as_matrix(), placements[:, j, :3, :3], atol=1e-4), j


def test_trajectory_states_wrap_and_keep_the_caps(pr2: RobotModel) -> None:
    # The heading crosses pi between samples (3.0 to -3.0 rad: 0.28 rad the short way).
    positions = np.zeros((3, pr2.dof))
    positions[:, 2] = [2.9, 3.0, -3.0]
    time = np.array([0.0, 0.25, 2.25])
    motion = trajectory_states(time, positions, pr2, 4)
    assert motion.scale == 1.0 and motion.duration == 2.25
    assert motion.times is not None and np.allclose(
        motion.times, [0, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 1.75, 2, 2.25]
    )
    turn = 2 * math.pi - 6.0
    expected = wrap_angle(3.0 + turn * (motion.times[1:] - 0.25) / 2.0)
    assert np.allclose(motion.states[1:, 2], expected)
    assert np.all(np.abs(motion.states[:, 2]) >= 2.9)
    # One sample (the start is the goal): the robot stands still for a frame.
    motion = trajectory_states(np.zeros(1), positions[:1], pr2, 4)
    assert motion.duration == 0.25 and np.array_equal(motion.states, positions[[0, 0]])
    # Longer than the caps: faster, within them, from the first sample to the last.
    long = np.zeros((2, pr2.dof))
    long[:, 0] = [0.0, 1.0]
    for fps in (30, 240):
        motion = trajectory_states(np.array([0.0, 1e4]), long, pr2, fps)
        assert motion.duration == pytest.approx(min(MAX_DURATION, MAX_FRAMES / fps))
        assert motion.scale == pytest.approx(1e4 / motion.duration)
        assert len(motion.states) <= MAX_FRAMES + 1
        assert motion.states[0, 0] == 0.0 and motion.states[-1, 0] == 1.0


def test_a_damaged_trajectory_is_refused(
    p3_replay: tuple[Path, Path], pr2: RobotModel, tmp_path: Path
) -> None:
    out, _ = p3_replay
    result = load_result(out)
    assert result.path is not None
    view = view_of(result)
    good = _timed(np.asarray(result.path.waypoints), pr2)
    limited = next(i for i, j in enumerate(pr2.arm_joints) if j.kind != "continuous")
    beyond = [row[:] for row in good["positions"]]
    beyond[2][3 + limited] = pr2.arm_joints[limited].upper + 0.1
    nan = [row[:] for row in good["velocities"]]
    nan[1][0] = math.nan
    turned = [row[:] for row in good["positions"]]
    turned[1][2] = 4.0  # base_theta beyond pi
    # What is damaged, and the field the message names (the wording is the shared check's,
    # hsplan.trajectory.export.check_trajectory, but for the robot's bounds).
    cases: list[tuple[dict[str, Any], str]] = [
        ({"joint_names": good["joint_names"][::-1]}, "joint_names"),
        ({"time": [t + 0.1 for t in good["time"]]}, "time"),
        ({"time": [good["time"][0], *good["time"][2:0:-1], *good["time"][3:]]}, "time"),
        ({"time": [0.0, math.inf, *good["time"][2:]]}, "time"),
        ({"positions": good["positions"][:-1]}, "positions"),
        ({"positions": [good["positions"][0][:-1], *good["positions"][1:]]}, "positions"),
        (
            {"positions": beyond},
            f"positions': row 2 ({good['time'][2]:.3f} s), entry {pr2.arm_joints[limited].name} is",
        ),
        ({"positions": turned}, "positions': row 1"),
        ({"velocities": nan}, "velocities"),
        ({"accelerations": good["accelerations"][1:]}, "accelerations"),
        ({"velocity_limits": good["velocity_limits"][1:]}, "velocity_limits"),
        ({"acceleration_limits": [math.nan] * pr2.dof}, "acceleration_limits"),
        ({"duration": good["duration"] + 1}, "duration"),
    ]
    for change, expected in cases:
        damaged = result.model_copy(update={"trajectory": Trajectory(**{**good, **change})})
        with pytest.raises(HsplanError, match=re.escape(f"field 'trajectory.{expected}")):
            replay_page(view, damaged, source=out)
    # Through the command line: exit 2, the file and the field named, no page.
    data = json.loads(out.read_text())
    file = tmp_path / "damaged.json"
    file.write_text(json.dumps({**data, "trajectory": {**good, "positions": beyond}}))
    page = tmp_path / "x.html"
    run = runner.invoke(app, ["replay", str(file), "--html", str(page)])
    assert run.exit_code == 2, run.output
    assert "field 'trajectory.positions'" in run.stderr and str(file) in run.stderr
    assert "Traceback" not in run.output and not page.exists()


def test_long_paths_play_faster_within_the_frame_cap(pr2: RobotModel) -> None:
    far = np.zeros((3, pr2.dof))
    far[:, 0] = [-1e4, 0.0, 1e4]
    for fps in (30, 240):
        motion = replay_states(far, pr2, fps)
        assert len(motion.states) <= MAX_FRAMES + 1
        assert motion.duration <= MAX_DURATION + 1e-9
        assert motion.scale == pytest.approx(4e4 / min(MAX_DURATION, MAX_FRAMES / fps))
        assert motion.states[0, 0] == -1e4 and motion.states[-1, 0] == 1e4


def test_replay_rebuilds_what_plan_showed(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    """Without --scene, from the files the result names: the very page `plan --html` wrote."""
    out, page = p3_replay
    again = tmp_path / "again.html"
    result = runner.invoke(app, ["replay", str(out), "--html", str(again)])
    assert result.exit_code == 0, result.output
    assert "frames" in result.output and "MB" in result.output
    assert again.read_bytes() == page.read_bytes()


def test_the_page_is_self_contained(p3_replay: tuple[Path, Path]) -> None:
    _, page = p3_replay
    text = page.read_text()
    # No resource is fetched: the markup (scripts aside) has no src or href attribute and no
    # CSS url() or @import; the page's own script fetches nothing; the only URL anywhere is
    # the XHTML namespace name the viewer passes to createElementNS, and the websocket of
    # the viewer's connect(), which a static page never calls.
    markup = re.sub(r"<script>.*?</script>", "", text, flags=re.DOTALL)
    assert not re.search(r"\b(src|href)\s*=", markup, re.IGNORECASE)
    assert "url(" not in markup and "@import" not in markup
    own = text[text.rindex("<script>") :]
    assert "fetch(" not in own and "XMLHttpRequest" not in own
    urls = set(re.findall(r"""(?:https?|wss?|ftp)://[^\s"'`)<>]*""", text))
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}"}, urls
    assert "connect(" not in own
    commands = read_commands(text)
    kinds = [(c["type"], c.get("path", "")) for c in commands]
    for path in ("floor", "obstacles", "target", "robot", "trace/base", "trace/end_effector"):
        assert ("set_object", f"/meshcat/{path}") in kinds
    obstacles = next(c for c in commands if c.get("path") == "/meshcat/obstacles")
    nodes = {node["name"]: node for node in obstacles["object"]["object"]["children"]}
    scene = load_scene(SCENES / "p3_shelf.yaml")
    assert set(nodes) == {o.name for o in scene.obstacles}
    for obstacle in scene.obstacles:  # placed as in the scene (three.js: column-major)
        matrix = np.asarray(nodes[obstacle.name]["matrix"]).reshape(4, 4).T
        assert np.allclose(matrix[:3, 3], obstacle.position)
        assert np.allclose(matrix[:3, :3], obstacle.rotation())
    target = next(c for c in commands if c.get("path") == "/meshcat/target")
    matrix = np.asarray(target["object"]["object"]["matrix"]).reshape(4, 4).T
    assert np.allclose(matrix, _goal_pose("p3_shelf"))
    # Small enough to mail (the PR2's meshes decimated and shared).
    assert len(text.encode()) < 3_000_000


def test_a_result_without_a_path_is_refused(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    out, _ = p3_replay
    data = json.loads(out.read_text())
    data.update(status="TIMED_OUT", path=None, final_cost=None)
    failed = tmp_path / "failed.json"
    failed.write_text(json.dumps(data))
    page = tmp_path / "x.html"
    result = runner.invoke(app, ["replay", str(failed), "--html", str(page)])
    assert result.exit_code == 2
    assert "holds no path; a replay needs a path" in result.stderr
    assert "TIMED_OUT" in result.stderr and str(failed) in result.stderr
    assert "Traceback" not in result.output and not page.exists()


@pytest.mark.parametrize(
    ("waypoints", "expected"),
    [
        ("one", "holds a path of one waypoint"),
        ("ragged", "field 'path.waypoints'"),
        ("huge", "field 'path.waypoints'"),
        ("names", "field 'path.joint_names'"),
    ],
)
def test_a_damaged_path_is_refused(
    p3_replay: tuple[Path, Path], tmp_path: Path, waypoints: str, expected: str
) -> None:
    out, _ = p3_replay
    data = json.loads(out.read_text())
    rows = data["path"]["waypoints"]
    if waypoints == "one":
        data["path"]["waypoints"] = rows[:1]
    elif waypoints == "ragged":
        data["path"]["waypoints"] = [rows[0], rows[1][:-1], *rows[2:]]
    elif waypoints == "huge":
        rows[1][0] = 1e300
    else:
        data["path"]["joint_names"] = data["path"]["joint_names"][::-1]
    damaged = tmp_path / "damaged.json"
    damaged.write_text(json.dumps(data))
    result = runner.invoke(app, ["replay", str(damaged), "--html", str(tmp_path / "x.html")])
    assert result.exit_code == 2, result.output
    assert expected in result.stderr and str(damaged) in result.stderr
    assert "Traceback" not in result.output


def test_outputs_never_overwrite_inputs(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    """--html naming the result being replayed, the scene, or another output is refused
    before anything is written."""
    out, _ = p3_replay
    result_copy = tmp_path / "r.json"
    result_copy.write_text(out.read_text())
    before = result_copy.read_bytes()
    result = runner.invoke(app, ["replay", str(result_copy), "--html", str(result_copy)])
    assert result.exit_code == 2 and "is also the result file" in result.stderr
    assert result_copy.read_bytes() == before
    scene = tmp_path / "scene.yaml"
    scene.write_text((SCENES / "p1_table.yaml").read_text())
    plan = ["plan", str(scene), "--max-samples", "50"]
    for args, expected in (
        (["--html", str(scene)], "is also the scene file"),
        (
            ["--out", str(tmp_path / "x.json"), "--html", str(tmp_path / "x.json")],
            "is also the --out file",
        ),
        (
            ["--out", str(tmp_path / "y.json"), "--plot", str(tmp_path / "y.json")],
            "is also the --out file",
        ),
    ):
        result = runner.invoke(app, [*plan, *args])
        assert result.exit_code == 2, args
        assert expected in result.stderr
    assert scene.read_text() == (SCENES / "p1_table.yaml").read_text()
    assert not (tmp_path / "x.json").exists() and not (tmp_path / "y.json").exists()
    result = runner.invoke(
        app,
        [
            "regions",
            str(scene),
            "--out",
            str(tmp_path / "g.npz"),
            "--html",
            str(tmp_path / "g.json"),
        ],
    )
    assert result.exit_code == 2 and "is also the --out (its .json summary) file" in result.stderr


def test_odd_file_names_give_messages(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    out, _ = p3_replay
    long = "a" * 300
    data = json.loads(out.read_text())
    named = tmp_path / "named.json"
    named.write_text(json.dumps({**data, "scene": "mine", "scene_file": f"/tmp/{long}.yaml"}))
    for args in (
        [str(named), "--html", str(tmp_path / "x.html")],
        [str(out), "--scene", f"/tmp/{long}.yaml", "--html", str(tmp_path / "x.html")],
        [f"/tmp/{long}.json", "--html", str(tmp_path / "x.html")],
        [str(out), "--html", f"/tmp/{long}.html"],
    ):
        result = runner.invoke(app, ["replay", *args])
        assert result.exit_code == 2, (args, result.output)
        assert "Traceback" not in result.output and result.stderr.startswith("error: ")


def test_a_changed_scene_or_robot_is_refused(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    out, _ = p3_replay
    data = json.loads(out.read_text())
    scene = tmp_path / "p3_moved.yaml"
    text = (
        (SCENES / "p3_shelf.yaml")
        .read_text()
        .replace("robot: pr2_right_arm", "robot: pr2_right_arm\n")
    )
    scene.write_text(text.replace("position: [2.0, 1.68, 0.81]", "position: [2.0, 1.66, 0.81]"))
    page = tmp_path / "x.html"
    # The file the result names changed since planning...
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps({**data, "scene_file": str(scene)}))
    result = runner.invoke(app, ["replay", str(moved), "--html", str(page)])
    assert result.exit_code == 2, result.output
    assert "the scene changed since it was planned" in result.stderr
    assert str(scene) in result.stderr
    # ... or --scene names a changed copy, or another scene: refused too.
    result = runner.invoke(app, ["replay", str(out), "--scene", str(scene), "--html", str(page)])
    assert result.exit_code == 2 and "changed since it was planned" in result.stderr
    other = SCENES / "p1_table.yaml"
    result = runner.invoke(app, ["replay", str(out), "--scene", str(other), "--html", str(page)])
    assert result.exit_code == 2
    assert "is scene 'p1_table', the result is of scene 'p3_shelf'" in result.stderr
    assert not page.exists()
    # The same scene with other comments and layout is the scene as planned.
    same = tmp_path / "same.yaml"
    same.write_text("# moved here\n" + (SCENES / "p3_shelf.yaml").read_text())
    result = runner.invoke(app, ["replay", str(out), "--scene", str(same), "--html", str(page)])
    assert result.exit_code == 0, result.output
    # A result written before digests covered the URDF and SRDF: accepted, with a warning.
    config, _ = load_robot_config("pr2_right_arm")
    legacy = tmp_path / "legacy.json"
    legacy_digest = content_digest(config, exclude=config.digest_exclude)
    legacy.write_text(json.dumps({**data, "robot_sha256": legacy_digest}))
    result = runner.invoke(app, ["replay", str(legacy), "--html", str(page)])
    assert result.exit_code == 0, result.output
    assert "predates digests of its URDF and SRDF" in result.stderr
    # A robot config that changed since planning.
    robot = tmp_path / "robot.json"
    robot.write_text(json.dumps({**data, "robot_sha256": "0" * 64}))
    result = runner.invoke(app, ["replay", str(robot), "--html", str(page)])
    assert result.exit_code == 2 and "the robot changed since it was planned" in result.stderr


def test_a_changed_mesh_file_is_a_changed_scene(
    p3_replay: tuple[Path, Path], tmp_path: Path
) -> None:
    """The scene digest covers the mesh files it names: editing one is refused too."""
    out, _ = p3_replay
    mesh = tmp_path / "crate.obj"
    corners = [(x, y, z) for x in (0, 0.2) for y in (0, 0.2) for z in (0, 0.2)]
    faces = ["1 2 4 3", "5 7 8 6", "1 5 6 2", "3 4 8 7", "1 3 7 5", "2 6 8 4"]
    mesh.write_text(
        "".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(f"f {f}\n" for f in faces)
    )
    scene = tmp_path / "p3_crate.yaml"
    scene.write_text(
        (SCENES / "p3_shelf.yaml")
        .read_text()
        .replace(
            "obstacles:\n",
            "obstacles:\n  - {name: crate, type: mesh, file: crate.obj, position: [-2.2, 1.7, 0.0]}\n",
        )
    )
    data = json.loads(out.read_text())
    digest = load_scene(scene).digest(scene)
    assert digest != load_scene(SCENES / "p3_shelf.yaml").digest(SCENES / "p3_shelf.yaml")
    crated = tmp_path / "crated.json"
    crated.write_text(json.dumps({**data, "scene_file": str(scene), "scene_sha256": digest}))
    page = tmp_path / "x.html"
    result = runner.invoke(app, ["replay", str(crated), "--html", str(page)])
    assert result.exit_code == 0, result.output
    commands = read_commands(page.read_text())
    obstacles = next(c for c in commands if c.get("path") == "/meshcat/obstacles")
    assert "crate" in {node["name"] for node in obstacles["object"]["object"]["children"]}
    mesh.write_text(mesh.read_text().replace("v 0.2 ", "v 1.2 "))
    result = runner.invoke(app, ["replay", str(crated), "--html", str(page)])
    assert result.exit_code == 2
    assert "changed since it was planned" in result.stderr and "mesh files" in result.stderr


def test_a_result_whose_scene_is_gone(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    """A bundled scene is found by name when the file the result names is gone (a result
    mailed from another machine); another scene needs --scene."""
    out, _ = p3_replay
    data = json.loads(out.read_text())
    elsewhere = tmp_path / "elsewhere.json"
    elsewhere.write_text(json.dumps({**data, "scene_file": "/nowhere/p3_shelf.yaml"}))
    page = tmp_path / "x.html"
    assert runner.invoke(app, ["replay", str(elsewhere), "--html", str(page)]).exit_code == 0
    gone = tmp_path / "gone.json"
    gone.write_text(
        json.dumps({**data, "scene": "my_scene", "scene_file": "/nowhere/my_scene.yaml"})
    )
    result = runner.invoke(app, ["replay", str(gone), "--html", str(page)])
    assert result.exit_code == 2
    assert "/nowhere/my_scene.yaml" in result.stderr and "--scene" in result.stderr


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("{not json", "not a result file"),
        ('{"scene": "x"}', "not a result file"),
        (None, "not found"),
    ],
)
def test_bad_result_files(tmp_path: Path, content: str | None, expected: str) -> None:
    result_file = tmp_path / "r.json"
    if content is not None:
        result_file.write_text(content)
    result = runner.invoke(app, ["replay", str(result_file), "--html", str(tmp_path / "x.html")])
    assert result.exit_code == 2
    assert expected in result.stderr and "Traceback" not in result.output


def test_replay_options(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    out, _ = p3_replay
    for args, expected in (
        (["--fps", "0"], "--fps"),
        (["--fps", "1000"], "--fps"),
        (["--html", str(tmp_path)], "--html"),
        (["--html", str(tmp_path / "missing" / "x.html")], "--html"),
    ):
        result = runner.invoke(app, ["replay", str(out), *args])
        assert result.exit_code == 2, args
        assert expected in result.output + result.stderr
    # Without --html the page goes beside the result; --open without a display says so.
    copy = tmp_path / "copy.json"
    copy.write_text(out.read_text())
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = runner.invoke(app, ["replay", str(copy), "--open"], env=env)
    assert result.exit_code == 0, result.output
    assert copy.with_suffix(".html").is_file()
    assert "no graphical browser" in result.stderr


def test_plan_html_without_a_path_writes_no_page(tmp_path: Path) -> None:
    page = tmp_path / "p.html"
    result = runner.invoke(
        app,
        [
            "plan",
            "p6_narrow_passage",
            "--max-samples",
            "1",
            "--out",
            str(tmp_path / "r.json"),
            "--html",
            str(page),
        ],
    )
    assert result.exit_code == 1, result.output
    assert "no path" in result.stderr and not page.exists()


def test_regions_html(tmp_path: Path) -> None:
    page, grid = tmp_path / "r.html", tmp_path / "r.npz"
    result = runner.invoke(app, ["regions", "p3_shelf", "--out", str(grid), "--html", str(page)])
    assert result.exit_code == 0, result.output
    labels = np.load(grid)["labels"]
    columns = int(np.any(labels > 0, axis=2).sum())
    commands = read_commands(page.read_text())
    (cells,) = [c for c in commands if c.get("path") == "/meshcat/regions/cells"]
    (geometry,) = cells["object"]["geometries"]
    positions = geometry["data"]["attributes"]["position"]["array"]
    # One box (5 faces, 20 corners) per base cell with some heading in R_m.
    assert columns > 0 and len(positions) == 3 * 20 * columns
    material = cells["object"]["materials"][0]
    assert material["transparent"] and material["opacity"] < 1
    (gvg,) = [c for c in commands if c.get("path") == "/meshcat/regions/gvg"]
    assert gvg["object"]["object"]["type"] == "LineSegments"
    segments = gvg["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    assert len(segments) > 0 and len(segments) % 6 == 0
    assert any(c.get("path") == "/meshcat/robot" for c in commands)


def test_decimation_keeps_the_shape() -> None:
    # A finely tessellated unit sphere: 20,000 triangles.
    u, v = np.meshgrid(np.linspace(0, np.pi, 101), np.linspace(0, 2 * np.pi, 101), indexing="ij")
    vertices = np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], -1).reshape(
        -1, 3
    )
    quads = [
        (i * 101 + j, i * 101 + j + 1, (i + 1) * 101 + j + 1, (i + 1) * 101 + j)
        for i in range(100)
        for j in range(100)
    ]
    triangles = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    mesh = TriangleMesh(vertices, triangles)
    small = decimate(mesh, 0.1)
    assert len(small) < len(mesh) / 4
    # Every vertex stays within a cell of the surface, and the bounds within a cell too.
    assert np.allclose(np.linalg.norm(small.vertices, axis=1), 1.0, atol=0.1 * math.sqrt(3))
    assert np.allclose(small.vertices.min(0), -1, atol=0.1) and np.allclose(
        small.vertices.max(0), 1, atol=0.1
    )
    assert small.triangles.max() < len(small.vertices)
    a, b, c = small.triangles.T
    assert np.all((a != b) & (b != c) & (a != c))
    assert len(np.unique(np.sort(small.triangles, axis=1), axis=0)) == len(small)
    assert decimate(mesh, 0.0) is mesh


def test_merged_boxes() -> None:
    low = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]])
    high = low + np.array([0.1, 0.1, 0.5])
    colors = np.array([[1.0, 0, 0], [0, 0, 1.0]])
    positions, normals, vertex_colors, triangles = merged_boxes(low, high, colors)
    assert positions.shape == (40, 3) and triangles.shape == (20, 3)
    assert np.allclose(positions[:20].min(0), low[0]) and np.allclose(
        positions[20:].max(0), high[1]
    )
    assert np.array_equal(vertex_colors[20:], np.repeat(colors[1:], 20, axis=0))
    # Outward normals: each face's normal points away from its box's centre.
    centre = np.repeat((low + high) / 2, 20, axis=0)
    for tri in triangles:
        p = positions[tri]
        face = np.cross(p[1] - p[0], p[2] - p[0])
        assert np.dot(face, p.mean(0) - centre[tri[0]]) > 0
        assert np.allclose(normals[tri[0]], face / np.linalg.norm(face))


#: Bundled scenes whose replay runs as a user runs it, in a process of its own (one small, one
#: large world); the others replay in this process.
REPLAYED_APART = ("l2_house", "p1_table")


def test_replay_of_every_bundled_scene_is_quick_and_leaves_no_process(tmp_path: Path) -> None:
    """`hsplan replay` on a result of each bundled scene (planned to a first solution); for
    two of them as a user runs it, a console-script process whose process group is empty
    when it returns."""
    for name in sorted(bundled_scenes()):
        out = tmp_path / f"{name}.json"
        planned = runner.invoke(
            app,
            [
                "plan",
                name,
                "--planner",
                "coupled",  # the quickest first path on most scenes: any path replays
                "--first",
                "--max-samples",
                "30000",
                "--raw",
                "--no-trajectory",
                "--out",
                str(out),
                "--quiet",
            ],
        )
        if planned.exit_code != 0:  # a hard scene without a path in this budget: skip it
            continue
        page = tmp_path / f"{name}.html"
        if name not in REPLAYED_APART:
            replayed = runner.invoke(app, ["replay", str(out), "--html", str(page)])
            assert replayed.exit_code == 0, replayed.stderr
            assert page.is_file()
            continue
        process = subprocess.Popen(
            [sys.executable, "-m", "hsplan", "replay", str(out), "--html", str(page)],
            start_new_session=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        _, stderr = process.communicate(timeout=120)
        assert process.returncode == 0, stderr.decode()
        assert page.is_file()
        time.sleep(0.1)
        assert not _group_alive(process.pid), name
    assert len(list(tmp_path.glob("*.html"))) >= len(bundled_scenes()) - 2


def _group_alive(group: int) -> bool:
    """Whether any process of a process group is alive (signal 0 reaches it)."""
    try:
        os.killpg(group, 0)
    except ProcessLookupError:
        return False
    return True


def test_interrupting_replay(p3_replay: tuple[Path, Path], tmp_path: Path) -> None:
    """Ctrl-C while `hsplan replay` starts (it takes about 1.5 s, most of it imports): exit
    130, a one-line message, no page and no temporary file."""
    out, _ = p3_replay
    page = tmp_path / "x.html"
    process = subprocess.Popen(
        [sys.executable, "-m", "hsplan", "replay", str(out), "--html", str(page)],
        stderr=subprocess.PIPE,
    )
    time.sleep(0.4)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, stderr.decode()
    assert b"Traceback" not in stderr and b"interrupted" in stderr
    assert list(tmp_path.iterdir()) == []


# --- carrying: the picked object moves with the hand and stays where it is placed -------------


def _untimed(result: PlanResult) -> PlanResult:
    """``result`` as planned with --no-trajectory."""
    assert result.steps is not None
    steps = [s.model_copy(update={"trajectory": None}) for s in result.steps]
    return result.model_copy(update={"trajectory": None, "steps": steps})


def _page_poses(tracks: dict[str, dict[str, Any]], node: str) -> np.ndarray:
    """The world poses (k, 4, 4) an animated node takes in the page, frame by frame."""
    position = tracks[f"{node}.position"]["values"].reshape(-1, 3)
    quaternion = tracks[f"{node}.quaternion"]["values"].reshape(-1, 4)
    poses = np.tile(np.eye(4), (len(position), 1, 1))
    poses[:, :3, :3] = Rotation.from_quat(quaternion).as_matrix()
    poses[:, :3, 3] = position
    return poses


@pytest.mark.parametrize("timed", [True, False], ids=["trajectory", "path"])
def test_the_carried_object_moves_with_the_hand(
    carry_result: PlanResult, pr2: RobotModel, timed: bool
) -> None:
    """Before the step that picks it ends, the cup is where the scene has it; in the step
    that holds it, it is at ee_pose(q) @ held at every frame; after the step that places it,
    where ``placed`` says. The page's own tracks agree (float32), and show the cup rigid with
    the gripper's joint while held."""
    result = carry_result if timed else _untimed(carry_result)
    assert result.steps is not None and result.path is not None
    pick, carry, _ = result.steps
    assert carry.held is not None and carry.placed is not None
    view = view_of(result)
    fps = 30
    page = replay_page(view, result, fps).text
    path = np.asarray(result.path.waypoints)
    if timed:
        assert result.trajectory is not None
        time = np.asarray(result.trajectory.time)
        positions = np.asarray(result.trajectory.positions)
        motion = trajectory_states(time, positions, pr2, fps)
        # Real time: a frame's place on the trajectory's clock is its time in the page.
        assert motion.scale == 1.0 and motion.times is not None and motion.along is not None
        assert np.allclose(motion.along, motion.times, atol=1e-9)
        durations = [s.trajectory.duration for s in result.steps if s.trajectory is not None]
        bounds = np.cumsum([0.0, *durations])
    else:
        motion = replay_states(path, pr2, fps)
        assert motion.along is not None
        # ``along`` says where each state lies on the path: it is the path there.
        assert np.allclose(
            motion.states, along(path, np.arange(len(path)), motion.along, pr2.wraps), atol=1e-9
        )
        lengths = [len(s.path.waypoints) - 1 for s in result.steps if s.path is not None]
        bounds = np.cumsum([0, *lengths]).astype(float)
    carried = carried_of(result, view.shapes)
    assert carried is not None and carried.objects == ("cup",)
    cup = carried_poses(carried, pr2, motion)["cup"]
    clock, states = motion.along, motion.states
    before, held, after = (
        clock < bounds[1],
        (clock > bounds[1]) & (clock < bounds[2]),
        clock > bounds[2],
    )
    assert before.sum() > 10 and held.sum() > 10 and after.sum() > 10
    scene_cup = np.eye(4)
    scene_cup[:3, 3] = [-1.5, 2.0, 0.96]  # scenes/k2_kitchen_carry.yaml
    assert np.allclose(cup[before], scene_cup, atol=1e-9)
    expected = pr2.ee_poses(states[held]) @ record_pose(carry.held)
    assert np.allclose(cup[held], expected, atol=1e-9)
    assert np.allclose(cup[after], record_pose(carry.placed), atol=1e-9)
    # The cup moved: the carry took it across the kitchen.
    assert np.linalg.norm(cup[held][-1, :3, 3] - cup[held][0, :3, 3]) > 0.5
    # The page: the robot's clip and the cup's, one frame each at the same times.
    (command,) = [c for c in read_commands(page) if c["type"] == "set_animation"]
    robot_clip, obstacle_clip = command["animations"]
    assert robot_clip["path"] == "/meshcat/robot" and obstacle_clip["path"] == "/meshcat/obstacles"
    tracks = {t["name"]: t for t in obstacle_clip["clip"]["tracks"]}
    assert sorted(tracks) == ["carried0.position", "carried0.quaternion"]
    robot_tracks = {t["name"]: t for t in robot_clip["clip"]["tracks"]}
    frames = robot_tracks["joint1.position"]["times"]
    assert np.array_equal(tracks["carried0.position"]["times"], frames)
    drawn = _page_poses(tracks, "carried0")
    assert len(drawn) == len(states)
    assert np.allclose(drawn, cup, atol=1e-5)
    # Held, it is rigid with the gripper's joint as the page draws it.
    gripper = _page_poses(robot_tracks, f"joint{pr2.ee_joint}")
    rigid = gripper[held] @ pr2.ee_placement @ record_pose(carry.held)
    assert np.allclose(drawn[held], rigid, atol=1e-4)
    # The cup is drawn once, as the animated node, at its scene pose until the clip runs.
    (world,) = [
        c
        for c in read_commands(page)
        if c["type"] == "set_object" and c["path"].endswith("obstacles")
    ]
    nodes = world["object"]["object"]["children"]
    names = [n.get("name") for n in nodes]
    assert "cup" not in names and names.count("carried0") == 1
    (node,) = [n for n in nodes if n.get("name") == "carried0"]
    assert [c["name"] for c in node["children"]] == ["cup"]
    assert np.allclose(np.reshape(node["matrix"], (4, 4)).T, scene_cup)
    assert "Carried: cup moves with the hand in carry." in page
    assert pick.held is None


def test_a_result_that_carries_nothing_animates_the_robot_alone(
    p3_replay: tuple[Path, Path],
) -> None:
    _, page = p3_replay
    (command,) = [c for c in read_commands(page.read_text()) if c["type"] == "set_animation"]
    assert [a["path"] for a in command["animations"]] == ["/meshcat/robot"]
    assert "carried0" not in page.read_text() and "Carried:" not in page.read_text()


def _unknown_object(steps: list[dict[str, Any]]) -> None:
    steps[1]["held"]["object"] = "mug"


def _unjoined(steps: list[dict[str, Any]]) -> None:
    steps[2]["path"]["waypoints"].append(steps[2]["path"]["waypoints"][-1])


BAD_CARRIES: dict[str, tuple[Callable[[list[dict[str, Any]]], None], str]] = {
    "unknown object": (_unknown_object, "field 'steps[1].held.object': 'mug' is not an obstacle"),
    "not a unit quaternion": (
        lambda s: s[1]["held"].__setitem__("quaternion", [1.0, 1.0, 0.0, 0.0]),
        "field 'steps[1].held.quaternion'",
    ),
    "short position": (
        lambda s: s[1]["placed"].__setitem__("position", [0.1, 0.2]),
        "field 'steps[1].placed.position'",
    ),
    "placed, not held": (
        lambda s: s[1]["placed"].__setitem__("object", "island"),
        "field 'steps[1].placed.object': 'island', but the step holds 'cup'",
    ),
    "steps not joined": (_unjoined, "the steps' paths join into 8 waypoints; field 'path' has 7"),
}


@pytest.mark.parametrize("case", sorted(BAD_CARRIES))
def test_a_damaged_carry_record_is_refused(
    carry_result: PlanResult, tmp_path: Path, case: str
) -> None:
    damage, expected = BAD_CARRIES[case]
    data = json.loads(carry_result.to_json())
    damage(data["steps"])
    damaged = tmp_path / "damaged.json"
    damaged.write_text(json.dumps(data))
    page = tmp_path / "x.html"
    result = runner.invoke(app, ["replay", str(damaged), "--html", str(page)])
    assert result.exit_code == 2, result.output
    assert expected in result.stderr and str(damaged) in result.stderr, result.stderr
    assert "Traceback" not in result.output and not page.exists()
