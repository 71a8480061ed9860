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
from hsplan.config.scene import Goal, Scene, TaskStep
from hsplan.errors import ConfigError, GoalUnreachableError, ProblemError, StartInCollisionError
from hsplan.regions.regions import RegionInputs
from hsplan.robot.ik import pose_error, solve_ik
from hsplan.robot.metric import wrap_angle
from hsplan.robot.model import RobotModel
from hsplan.robot.targets import TargetRegion, target_region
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
    #: the poses the goal accepts (goal_pose is its first); one pose for an exact target
    target: TargetRegion
    step: str = "goal"  #: the task step planned (a one-target scene: "goal")
    #: how many of ``checker.shapes`` each of ``scene.obstacles`` is, in order (empty: not
    #: known, a problem built by hand)
    obstacle_shapes: tuple[int, ...] = ()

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
            tuple(self.target.representatives()),
        )

    def for_step(
        self,
        step: TaskStep,
        start: np.ndarray,
        *,
        seed: int = 0,
        cache_dir: Path | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> Problem:
        """This problem with another target: ``step``'s goal (a pose or region), its held arm
        posture as q_pre, from ``start`` (the previous step's end). The world, robot and
        checker stay; the goal configuration is resolved again (``seed``)."""
        path = self.scene_path
        field = "goal" if self.scene.task is None else f"task[{self.scene.steps.index(step)}]"
        predefined = self.predefined
        fallback = self.robot.posture(self.scene.predefined_posture)  # the IK seed of last resort
        if step.hold is not None:
            fallback = self.robot.posture(step.hold, source=path, field=f"{field}.hold")
            predefined = np.where(self.robot.wraps[3:], wrap_angle(fallback), fallback)
        goal = step.goal
        goal_field = "goal" if self.scene.task is None else f"{field}.goal"
        region = target_region(goal)
        gx, gy = goal.position[:2]
        reach = self.checker.reach_radius
        wx, wy = self.scene.workspace.x, self.scene.workspace.y
        if not (wx[0] - reach <= gx <= wx[1] + reach and wy[0] - reach <= gy <= wy[1] + reach):
            raise ProblemError(
                f"field '{goal_field}.position': target ({gx:.3g}, {gy:.3g}) lies outside the "
                f"workspace x {list(wx)}, y {list(wy)} by more than the robot's reach "
                f"({reach:.2f} m)",
                source=path,
            )
        rng = np.random.default_rng(seed)
        reach_map = None
        if goal.configuration is None:
            from hsplan.regions.reachability import load_or_build

            reach_map, _, _ = load_or_build(self.robot, cache_dir=cache_dir, progress=progress)
        q, resolution = resolve_goal(
            goal,
            self.scene,
            self.robot,
            self.checker,
            region,
            self.lower,
            self.upper,
            rng,
            path,
            reach=reach_map,
            field=goal_field,
            fallback=fallback,
        )
        return replace(
            self,
            start=np.asarray(start, dtype=float),
            goal_pose=region.nominal.copy(),
            goal=q,
            predefined=predefined,
            goal_resolution=resolution,
            target=region,
            step=step.name,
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
    built = [build_shapes(o, scene_dir, path) for o in scene.obstacles]
    shapes = [s for each in built for s in each]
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

    problem = Problem(
        scene,
        path,
        robot,
        checker,
        lower,
        upper,
        start,
        np.eye(4),
        start,
        predefined,
        GoalResolution("explicit", 0, 0, 0.0, 0.0, 0.0),
        TargetRegion.exact(np.eye(4)),
        obstacle_shapes=tuple(len(each) for each in built),
    )
    first = scene.steps[0]
    return problem.for_step(first, start, seed=seed, cache_dir=cache_dir, progress=progress)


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
    goal: Goal,
    scene: Scene,
    robot: RobotModel,
    checker: CollisionChecker,
    target: TargetRegion,
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    path: Path | None = None,
    *,
    reach: ReachabilityMap | None = None,
    base_samples: int = 300,
    field: str = "goal",
    fallback: np.ndarray | None = None,
) -> tuple[np.ndarray, GoalResolution]:
    """A collision-free goal configuration reaching ``target`` (its pose within 1 mm / 0.01
    rad, or a pose of its region).

    An explicit ``goal.configuration`` is validated and used as is; otherwise base poses are
    drawn from the target's inverse reachability map (Sec. IV-A; for a region, that of its
    representatives) and the arm is solved by IK, seeded with the map's sample for that pose,
    then random restarts. ``field`` names the goal in messages; ``fallback`` is the arm seed
    where the map has none (default: the scene's predefined posture).
    """
    start = perf_counter()
    if goal.configuration is not None:
        q = np.asarray(goal.configuration, dtype=float)
        if len(q) != robot.dof:
            raise ConfigError(
                f"field '{field}.configuration': {len(q)} values, expected {robot.dof} "
                f"({', '.join(robot.joint_names)})",
                source=path,
            )
        q[robot.wraps] = wrap_angle(q[robot.wraps])
        _check_bounds(q, robot, lower, upper, path, f"{field}.configuration")
        pos, rot = pose_error(robot.ee_pose(q), target.nominal)
        if pos > GOAL_POSITION_TOLERANCE or rot > GOAL_ORIENTATION_TOLERANCE:
            raise GoalUnreachableError(
                f"field '{field}.configuration': it places the end effector {pos * 1000:.1f} mm"
                f" / {rot:.3f} rad away from the target pose (tolerance 1 mm / 0.01 rad)",
                source=path,
            )
        report = checker.report(q)
        if not report.free:
            pairs = report.named()
            raise GoalUnreachableError(
                f"field '{field}.configuration': it collides: {pairs}", source=path
            )
        return q, GoalResolution("explicit", 0, 0, perf_counter() - start, pos, rot)

    from hsplan.regions.grid import BaseGrid
    from hsplan.regions.inverse import region_inverse_reachability

    if reach is None:
        raise GoalUnreachableError(
            "goal resolution needs the robot's reachability map", source=path
        )
    grid = BaseGrid.cover(scene.workspace.x, scene.workspace.y, 0.1, np.pi / 6)
    inverse = region_inverse_reachability(reach, grid, target.representatives(), rng=rng)
    kind = "target pose" if target.is_exact else "target region"
    if not inverse.reachable.any():
        raise GoalUnreachableError(
            f"field '{field}': the {kind} (position {list(goal.position)}) is outside the "
            "arm's reachability map from every base pose in the workspace; move the target or "
            f"give {field}.configuration explicitly",
            source=path,
        )
    if fallback is None:
        fallback = robot.posture(scene.predefined_posture)
    for sample in range(1, base_samples + 1):
        found = goal_attempt(robot, checker, target, reach, inverse, rng, fallback)
        if found is not None:
            pos, rot, _ = target.error(robot.ee_pose(found))
            return found, GoalResolution(
                "reachability", sample, sample, perf_counter() - start, pos, rot
            )
    raise GoalUnreachableError(
        f"field '{field}': no collision-free configuration reaches the {kind} "
        f"(position {list(goal.position)}) from {base_samples} base poses drawn from its "
        f"inverse reachability map ({int(inverse.reachable.sum())} reachable base cells); move "
        f"the target or the obstacles, or give {field}.configuration explicitly",
        source=path,
    )


def goal_attempt(
    robot: RobotModel,
    checker: CollisionChecker,
    target: TargetRegion,
    reach: ReachabilityMap,
    inverse: InverseReachability,
    rng: np.random.Generator,
    fallback_arm: np.ndarray,
) -> np.ndarray | None:
    """One try at a goal configuration: a base pose drawn from the target's inverse
    reachability, IK seeded with the map's arm sample there (``fallback_arm`` where the map
    has none), kept if it reaches the target within 1 mm / 0.01 rad and is collision-free.

    For a region: the base is drawn from the representatives' inverse reachability, one
    representative the map reaches from there is picked, a pose of the region near it drawn,
    and the base moved with it (:meth:`~hsplan.robot.targets.TargetRegion.draw`). Goal
    resolution repeats this until it succeeds; multi-goal planners call it during planning,
    so that every goal configuration is drawn the same way.
    """
    from hsplan.regions.grid import target_in_base

    drawn = inverse.draw(rng, 1)
    if not len(drawn):
        return None
    base = drawn[0]
    if target.is_exact:
        pose = target.nominal
    else:
        representatives = target.representatives()
        rows = [reach.lookup(target_in_base(base[None], r))[1][0] for r in representatives]
        reached = [k for k, row in enumerate(rows) if row >= 0] or list(range(len(rows)))
        k = int(reached[rng.integers(len(reached))])
        pose, motion, pivot = target.draw(rng, k)
        base = _moved(base, pivot, motion)
    _, row = reach.lookup(target_in_base(base[None], pose))
    seed_arm = reach.seeds[row[0]] if row[0] >= 0 else fallback_arm
    result = solve_ik(robot, base, pose, rng, seed_arm=seed_arm, attempts=2)
    if not result.success:
        return None
    q = result.configuration
    pos, rot = pose_error(robot.ee_pose(q), pose)
    if pos <= GOAL_POSITION_TOLERANCE and rot <= GOAL_ORIENTATION_TOLERANCE and checker.is_free(q):
        return q
    return None


def _moved(base: np.ndarray, pivot: np.ndarray, motion: np.ndarray) -> np.ndarray:
    """``base`` (x, y, theta) turned by ``motion[2]`` about ``pivot`` (x, y), then shifted by
    ``motion[:2]``."""
    c, s = np.cos(motion[2]), np.sin(motion[2])
    dx, dy = base[0] - pivot[0], base[1] - pivot[1]
    x = pivot[0] + c * dx - s * dy + motion[0]
    y = pivot[1] + s * dx + c * dy + motion[1]
    return np.array([x, y, float(wrap_angle(np.asarray(base[2] + motion[2])))])
