"""A resolved planning problem: scene + robot + collision world + start + goal.

:func:`load_problem` is the one place where a scene file becomes something planners can use;
it raises :class:`~hsplan.errors.HsplanError` subclasses for every kind of bad input.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from time import perf_counter
from typing import TYPE_CHECKING

import numpy as np

from hsplan.config.loading import load_robot_config, load_scene
from hsplan.config.scene import Scene
from hsplan.errors import ConfigError, GoalUnreachableError, ProblemError, StartInCollisionError
from hsplan.regions.regions import RegionInputs
from hsplan.robot.ik import pose_error, solve_ik
from hsplan.robot.metric import wrap_angle
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker
from hsplan.world.shapes import build_shapes

if TYPE_CHECKING:
    from hsplan.regions.inverse import InverseReachability
    from hsplan.regions.reachability import ReachabilityMap

#: IK tolerances a goal configuration must meet: 1 mm and 0.01 rad.
GOAL_POSITION_TOLERANCE = 1e-3
GOAL_ORIENTATION_TOLERANCE = 1e-2


@dataclass(frozen=True)
class GoalResolution:
    """How the goal configuration was obtained."""

    method: str  #: "explicit" or "reachability"
    base_samples: int  #: base poses tried
    ik_calls: int
    time: float  #: [s]
    position_error: float  #: [m]
    orientation_error: float  #: [rad]


@dataclass(frozen=True)
class Problem:
    """Everything a planner needs, validated. Configurations are (x, y, theta, arm...)."""

    scene: Scene
    scene_path: Path | None
    robot: RobotModel
    checker: CollisionChecker
    lower: np.ndarray  #: lower bounds of every entry [m, rad]
    upper: np.ndarray  #: upper bounds of every entry [m, rad]
    start: np.ndarray
    goal_pose: np.ndarray  #: target end-effector pose p_goal, 4x4 in the world frame
    goal: np.ndarray  #: a collision-free configuration reaching goal_pose
    predefined: np.ndarray  #: q_pre, the predefined arm posture [rad]
    goal_resolution: GoalResolution

    @property
    def name(self) -> str:
        return self.scene.name

    @property
    def weights(self) -> np.ndarray:
        return self.robot.weights

    @property
    def wraps(self) -> np.ndarray:
        return self.robot.wraps

    def region_inputs(self) -> RegionInputs:
        """What region identification reads from this problem
        (:func:`~hsplan.regions.regions.compute_regions`)."""
        return RegionInputs(
            self.name,
            self.robot,
            self.checker,
            self.scene.workspace,
            self.goal_pose,
            self.predefined,
        )

    def in_bounds(self, q: np.ndarray) -> bool:
        """Whether q lies within the bounds (wrapping entries are always inside)."""
        q = np.asarray(q)
        inside = (q >= self.lower - 1e-9) & (q <= self.upper + 1e-9)
        return bool(np.all(inside | self.wraps))


def load_problem(
    scene_path: str | Path,
    *,
    seed: int = 0,
    robot: RobotModel | None = None,
    cache_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Problem:
    """Load a scene file and resolve it into a :class:`Problem`.

    ``seed`` drives goal resolution (the only random step). A pre-built ``robot`` matching
    the scene's robot config may be passed to skip loading it again. Goal resolution uses the
    robot's reachability map from ``cache_dir`` (default: the user cache folder), building it
    on first use; ``progress(done, total)`` reports that build.
    """
    path = Path(scene_path)
    scene = load_scene(path)
    return build_problem(
        scene, path, seed=seed, robot=robot, cache_dir=cache_dir, progress=progress
    )


def build_problem(
    scene: Scene,
    path: Path | None = None,
    *,
    seed: int = 0,
    robot: RobotModel | None = None,
    cache_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Problem:
    """Resolve a validated scene (see :func:`load_problem`)."""
    scene_dir = path.parent if path is not None else None
    if robot is None:
        config, config_path = load_robot_config(scene.robot, relative_to=scene_dir, source=path)
        robot = RobotModel(config, config_path)
    shapes = [s for o in scene.obstacles for s in build_shapes(o, scene_dir, path)]
    checker = CollisionChecker(robot, shapes)
    lower = np.concatenate([[scene.workspace.x[0], scene.workspace.y[0], -np.pi], robot.arm_lower])
    upper = np.concatenate([[scene.workspace.x[1], scene.workspace.y[1], np.pi], robot.arm_upper])
    predefined = robot.posture(scene.predefined_posture, source=path, field="predefined_posture")
    # Wrapped like every sampled or interpolated configuration, so that states holding q_pre
    # hold exactly these values (the checker remembers them; see remember_arm).
    predefined = np.where(robot.wraps[3:], wrap_angle(predefined), predefined)

    start = _start_configuration(scene, robot, lower, upper, path)
    report = checker.report(start)
    if not report.free:
        pairs = report.named()
        more = f" (and {len(report.pairs) - 5} more)" if len(report.pairs) > 5 else ""
        raise StartInCollisionError(
            f"field 'start': the start configuration collides: {pairs}{more}", source=path
        )

    goal_pose = scene.goal.pose()
    gx, gy = scene.goal.position[:2]
    reach = checker.reach_radius
    wx, wy = scene.workspace.x, scene.workspace.y
    if not (wx[0] - reach <= gx <= wx[1] + reach and wy[0] - reach <= gy <= wy[1] + reach):
        raise ProblemError(
            f"field 'goal.position': target ({gx:.3g}, {gy:.3g}) lies outside the workspace "
            f"x {list(wx)}, y {list(wy)} by more than the robot's reach ({reach:.2f} m)",
            source=path,
        )
    rng = np.random.default_rng(seed)
    reach_map = None
    if scene.goal.configuration is None:
        from hsplan.regions.reachability import load_or_build

        reach_map, _, _ = load_or_build(robot, cache_dir=cache_dir, progress=progress)
    goal, resolution = resolve_goal(
        scene, robot, checker, goal_pose, lower, upper, rng, path, reach=reach_map
    )
    return Problem(
        scene, path, robot, checker, lower, upper, start, goal_pose, goal, predefined, resolution
    )


def with_arm_posture(
    problem: Problem, arm: np.ndarray | Sequence[float], *, field: str = "posture"
) -> Problem:
    """``problem`` with the arm at ``arm`` both at the start and as q_pre (the paper's
    Table III: each "random predefined posture" is also the initial one). The goal stays.
    ``field`` names the value in errors: wrong length, out of bounds, or a colliding start."""
    robot = problem.robot
    values = np.asarray(arm, dtype=float)
    if values.shape != (len(robot.arm_joints),):
        raise ConfigError(
            f"field '{field}': {values.size} values, expected {len(robot.arm_joints)} "
            f"(joints {', '.join(j.name for j in robot.arm_joints)})",
            source=problem.scene_path,
        )
    values = np.where(robot.wraps[3:], wrap_angle(values), values)
    start = np.concatenate([problem.start[:3], values])
    _check_bounds(start, robot, problem.lower, problem.upper, problem.scene_path, field)
    report = problem.checker.report(start)
    if not report.free:
        pairs = report.named()
        raise StartInCollisionError(
            f"field '{field}': the start with the arm at this posture collides: {pairs}",
            source=problem.scene_path,
        )
    return replace(problem, start=start, predefined=values)


def _start_configuration(
    scene: Scene, robot: RobotModel, lower: np.ndarray, upper: np.ndarray, path: Path | None
) -> np.ndarray:
    arm_spec = scene.start.arm
    if isinstance(arm_spec, str):
        arm = robot.posture(arm_spec, source=path, field="start.arm")
    else:
        if len(arm_spec) != len(robot.arm_joints):
            raise ConfigError(
                f"field 'start.arm': {len(arm_spec)} values, expected {len(robot.arm_joints)} "
                f"(joints {', '.join(j.name for j in robot.arm_joints)}) or a posture name "
                f"({', '.join(sorted(robot.config.postures))})",
                source=path,
            )
        arm = np.asarray(arm_spec, dtype=float)
    start = np.concatenate([scene.start.base, arm])
    start[robot.wraps] = wrap_angle(start[robot.wraps])
    _check_bounds(start, robot, lower, upper, path, "start")
    return start


def _check_bounds(
    q: np.ndarray,
    robot: RobotModel,
    lower: np.ndarray,
    upper: np.ndarray,
    path: Path | None,
    field: str,
) -> None:
    for i, name in enumerate(robot.joint_names):
        if robot.wraps[i]:
            continue
        if not lower[i] - 1e-9 <= q[i] <= upper[i] + 1e-9:
            raise ProblemError(
                f"field '{field}': {name} = {q[i]:.4g} is outside its bounds "
                f"[{lower[i]:.4g}, {upper[i]:.4g}]",
                source=path,
            )


def resolve_goal(
    scene: Scene,
    robot: RobotModel,
    checker: CollisionChecker,
    goal_pose: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    path: Path | None = None,
    *,
    reach: ReachabilityMap | None = None,
    base_samples: int = 300,
) -> tuple[np.ndarray, GoalResolution]:
    """A collision-free goal configuration reaching ``goal_pose`` within 1 mm / 0.01 rad.

    An explicit ``goal.configuration`` is validated and used as is; otherwise base poses are
    drawn from the target's inverse reachability map (Sec. IV-A) and the arm is solved by IK,
    seeded with the map's sample for that pose, then random restarts.
    """
    start = perf_counter()
    if scene.goal.configuration is not None:
        goal = np.asarray(scene.goal.configuration, dtype=float)
        if len(goal) != robot.dof:
            raise ConfigError(
                f"field 'goal.configuration': {len(goal)} values, expected {robot.dof} "
                f"({', '.join(robot.joint_names)})",
                source=path,
            )
        goal[robot.wraps] = wrap_angle(goal[robot.wraps])
        _check_bounds(goal, robot, lower, upper, path, "goal.configuration")
        pos, rot = pose_error(robot.ee_pose(goal), goal_pose)
        if pos > GOAL_POSITION_TOLERANCE or rot > GOAL_ORIENTATION_TOLERANCE:
            raise GoalUnreachableError(
                f"field 'goal.configuration': it places the end effector {pos * 1000:.1f} mm / "
                f"{rot:.3f} rad away from the target pose (tolerance 1 mm / 0.01 rad)",
                source=path,
            )
        report = checker.report(goal)
        if not report.free:
            pairs = report.named()
            raise GoalUnreachableError(
                f"field 'goal.configuration': it collides: {pairs}", source=path
            )
        return goal, GoalResolution("explicit", 0, 0, perf_counter() - start, pos, rot)

    from hsplan.regions.grid import BaseGrid
    from hsplan.regions.inverse import inverse_reachability

    if reach is None:
        raise GoalUnreachableError(
            "goal resolution needs the robot's reachability map", source=path
        )
    grid = BaseGrid.cover(scene.workspace.x, scene.workspace.y, 0.1, np.pi / 6)
    inverse = inverse_reachability(reach, grid, goal_pose, rng=rng)
    if not inverse.reachable.any():
        raise GoalUnreachableError(
            f"field 'goal': the target pose (position {list(scene.goal.position)}) is outside the "
            "arm's reachability map from every base pose in the workspace; move the target or "
            "give goal.configuration explicitly",
            source=path,
        )
    fallback = robot.posture(scene.predefined_posture)
    for sample in range(1, base_samples + 1):
        q = goal_attempt(robot, checker, goal_pose, reach, inverse, rng, fallback)
        if q is not None:
            pos, rot = pose_error(robot.ee_pose(q), goal_pose)
            return q, GoalResolution(
                "reachability", sample, sample, perf_counter() - start, pos, rot
            )
    raise GoalUnreachableError(
        f"field 'goal': no collision-free configuration reaches the target pose "
        f"(position {list(scene.goal.position)}) from {base_samples} base poses drawn from its "
        f"inverse reachability map ({int(inverse.reachable.sum())} reachable base cells); move "
        "the target or the obstacles, or give goal.configuration explicitly",
        source=path,
    )


def goal_attempt(
    robot: RobotModel,
    checker: CollisionChecker,
    goal_pose: np.ndarray,
    reach: ReachabilityMap,
    inverse: InverseReachability,
    rng: np.random.Generator,
    fallback_arm: np.ndarray,
) -> np.ndarray | None:
    """One try at a goal configuration: a base pose drawn from the target's inverse
    reachability, IK seeded with the map's arm sample there (``fallback_arm`` where the map
    has none), kept if it reaches ``goal_pose`` within 1 mm / 0.01 rad and is collision-free.

    Goal resolution repeats this until it succeeds; multi-goal planners call it during
    planning, so that every goal configuration is drawn the same way.
    """
    from hsplan.regions.grid import target_in_base

    drawn = inverse.draw(rng, 1)
    if not len(drawn):
        return None
    base = drawn[0]
    _, row = reach.lookup(target_in_base(base[None], goal_pose))
    seed_arm = reach.seeds[row[0]] if row[0] >= 0 else fallback_arm
    result = solve_ik(robot, base, goal_pose, rng, seed_arm=seed_arm, attempts=2)
    if not result.success:
        return None
    q = result.configuration
    pos, rot = pose_error(robot.ee_pose(q), goal_pose)
    if pos <= GOAL_POSITION_TOLERANCE and rot <= GOAL_ORIENTATION_TOLERANCE and checker.is_free(q):
        return q
    return None
