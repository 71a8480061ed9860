"""The scene file format: room, obstacles, start, and the target end-effector pose (or a region
of poses), or a task of several targets.

All lengths in [m], angles in [rad], poses in the world frame (z up, the floor at z = 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from hsplan.config.base import (
    Coordinate,
    FileName,
    Frozen,
    Orientation,
    PositiveFloat,
    Quaternion,
    Vec3,
    content_digest,
)
from hsplan.limits import MAX_ALTERNATIVES, MAX_MAGNITUDE, MAX_OBSTACLES, MAX_TASK_STEPS

#: A tolerance [m]: at most 1 m either way.
Tolerated = Annotated[float, Field(ge=0.0, le=1.0)]


class _Placed(Frozen):
    name: str = Field(description="Unique obstacle name, used in collision reports.")
    position: Vec3 = Field(description="Centre of the shape in the world frame [m].")
    rpy: Vec3 | None = Field(default=None, description="Orientation as roll, pitch, yaw [rad].")
    quaternion: Quaternion | None = Field(
        default=None, description="Orientation as a quaternion (w, x, y, z)."
    )

    @model_validator(mode="after")
    def _one_orientation(self) -> _Placed:
        if self.rpy is not None and self.quaternion is not None:
            raise ValueError("give at most one of 'rpy' and 'quaternion'")
        if self.quaternion is not None and np.linalg.norm(self.quaternion) < 1e-9:
            raise ValueError("quaternion has zero norm")
        return self

    def rotation(self) -> np.ndarray:
        """The 3x3 rotation of the shape in the world frame."""
        if self.quaternion is not None:
            return Orientation(quaternion=self.quaternion).matrix()
        return Orientation(rpy=self.rpy or (0.0, 0.0, 0.0)).matrix()


class BoxObstacle(_Placed):
    """An axis-aligned (in its own frame) box."""

    type: Literal["box"]
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        description="Full edge lengths along the box's x, y, z axes [m]."
    )


class CylinderObstacle(_Placed):
    """A cylinder whose axis is its frame's z axis."""

    type: Literal["cylinder"]
    radius: PositiveFloat = Field(description="Radius [m].")
    length: PositiveFloat = Field(description="Full length along z [m].")


class SphereObstacle(_Placed):
    """A sphere (orientation is ignored)."""

    type: Literal["sphere"]
    radius: PositiveFloat = Field(description="Radius [m].")


class MeshObstacle(_Placed):
    """A triangle mesh file loaded by coal (STL, OBJ, DAE, ...)."""

    type: Literal["mesh"]
    file: str = Field(description="Mesh file; a relative path is relative to the scene file.")
    scale: Vec3 = Field(default=(1.0, 1.0, 1.0), description="Scale along x, y, z.")

    def resolve(self, scene_dir: Path | None) -> Path:
        """The mesh file: ``file``, relative to the scene's folder unless absolute."""
        path = Path(self.file)
        return scene_dir / path if not path.is_absolute() and scene_dir is not None else path


class OccupancyMapObstacle(Frozen):
    """An occupancy grid map as ROS ``map_server`` writes it (a YAML file naming a PGM or PNG
    image): its occupied cells are solid from the floor to ``height``."""

    type: Literal["occupancy_map"]
    name: str = Field(description="Unique obstacle name, used in collision reports.")
    file: str = Field(
        description="The map's YAML file (map_server format); a relative path is relative to "
        "the scene file, and the image it names is relative to the YAML file."
    )
    height: PositiveFloat = Field(
        default=2.0, description="Height [m] of the occupied cells, solid from the floor up."
    )
    unknown: Literal["occupied", "free"] = Field(
        default="occupied", description="What the map's unknown cells count as."
    )

    def resolve(self, scene_dir: Path | None) -> Path:
        """The map YAML: ``file``, relative to the scene's folder unless absolute."""
        return _relative(self.file, scene_dir)

    def files(self, scene_dir: Path | None) -> list[Path]:
        """The map YAML and, if it names one, its image (for the scene's digest)."""
        path = self.resolve(scene_dir)
        try:
            import yaml

            image = yaml.safe_load(path.read_text(encoding="utf-8")).get("image")
        except Exception:  # unreadable: the map reader reports it when the scene is built
            return [path]
        return [path] + ([_relative(image, path.parent)] if isinstance(image, str) else [])


class PointCloudObstacle(Frozen):
    """A point cloud (PLY, PCD or NumPy .npy of N x 3 points [m] in the world frame), checked
    as an octree of occupied voxels."""

    type: Literal["point_cloud"]
    name: str = Field(description="Unique obstacle name, used in collision reports.")
    file: str = Field(description="Point file; a relative path is relative to the scene file.")
    resolution: Annotated[float, Field(ge=0.005, le=1.0)] = Field(
        description="Voxel edge [m]: every voxel holding a point is solid."
    )
    floor_cut: Annotated[float, Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)] | None = Field(
        default=None,
        description="If given, points at or below this height [m] are dropped (a scan's floor).",
    )

    def resolve(self, scene_dir: Path | None) -> Path:
        """The point file: ``file``, relative to the scene's folder unless absolute."""
        return _relative(self.file, scene_dir)


class MoveItSceneObstacle(_Placed):
    """A MoveIt planning-scene text file (``.scene``, as RViz's MotionPlanning panel exports
    it and ``PlanningScene::loadGeometryFromStream`` reads it): each of its shapes is an
    obstacle ``name/object``, or ``name/object.i`` for the shapes of an object of several
    (read by :mod:`hsplan.world.moveit_scene`). ``position`` and ``rpy`` or ``quaternion``
    place the file's frame in the world (MoveIt's planning frame; default: the world's)."""

    type: Literal["moveit_scene"]
    file: str = Field(
        description="The .scene file (old or new format); a relative path is relative to the "
        "scene file."
    )
    position: Vec3 = Field(
        default=(0.0, 0.0, 0.0), description="Origin of the file's frame in the world [m]."
    )

    def resolve(self, scene_dir: Path | None) -> Path:
        """The .scene file: ``file``, relative to the scene's folder unless absolute."""
        return _relative(self.file, scene_dir)

    def pose(self) -> np.ndarray:
        """The 4x4 pose of the file's frame in the world."""
        pose = np.eye(4)
        pose[:3, :3] = self.rotation()
        pose[:3, 3] = self.position
        return pose


def _relative(file: str, folder: Path | None) -> Path:
    path = Path(file)
    return folder / path if not path.is_absolute() and folder is not None else path


Obstacle = Annotated[
    BoxObstacle
    | CylinderObstacle
    | SphereObstacle
    | MeshObstacle
    | OccupancyMapObstacle
    | PointCloudObstacle
    | MoveItSceneObstacle,
    Field(discriminator="type"),
]
#: The obstacle types, as the ``type`` field names them.
OBSTACLE_TYPES = (
    "box",
    "cylinder",
    "mesh",
    "moveit_scene",
    "occupancy_map",
    "point_cloud",
    "sphere",
)


class Workspace(Frozen):
    """Bounds of the base position [m]; theta is always [-pi, pi)."""

    x: tuple[Coordinate, Coordinate]
    y: tuple[Coordinate, Coordinate]

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        for axis, (lo, hi) in (("x", self.x), ("y", self.y)):
            if not lo < hi:
                raise ValueError(f"workspace.{axis}: lower bound {lo} is not below {hi}")
        return self


class Start(Frozen):
    """The start configuration: base pose and arm joints."""

    base: Vec3 = Field(description="Base x [m], y [m], theta [rad] in the world frame.")
    arm: str | list[Coordinate] = Field(
        description="A posture name of the robot config, or one value per arm joint [rad]."
    )


class PoseSpec(Frozen):
    """An end-effector pose in the world frame."""

    position: Vec3 = Field(description="End-effector position in the world frame [m].")
    orientation: Orientation = Field(description="End-effector orientation in the world frame.")

    def pose(self) -> np.ndarray:
        """The pose as a 4x4 transform in the world frame."""
        pose = np.eye(4)
        pose[:3, :3] = self.orientation.matrix()
        pose[:3, 3] = self.position
        return pose


class Tolerance(Frozen):
    """How far from the target pose a reached pose may be."""

    position: tuple[Tolerated, Tolerated, Tolerated] = Field(
        default=(0.0, 0.0, 0.0),
        description="Half-widths of the box of positions accepted around the target's, along "
        "the world's x, y and z [m].",
    )
    rotation: float = Field(
        default=0.0,
        ge=0.0,
        le=float(np.pi),
        description="Largest rotation from the target's orientation accepted [rad].",
    )


class FreeAxis(Frozen):
    """A world axis the target may be carried round by any angle."""

    direction: Vec3 = Field(default=(0.0, 0.0, 1.0), description="The axis' direction.")
    point: Vec3 | None = Field(
        default=None,
        description="A point of the axis [m], e.g. on a cylinder's axis (default: the target's "
        "position).",
    )


class Goal(PoseSpec):
    """The target end-effector pose p_goal, or a region around it: tolerances, free rotation
    about an axis, alternative poses. Optionally an explicit goal configuration (exact poses
    only)."""

    configuration: list[Coordinate] | None = Field(
        default=None,
        description="Explicit goal configuration (x, y, theta, arm joints...) [m, rad]; "
        "if omitted, one is found by inverse kinematics.",
    )
    tolerance: Tolerance | None = Field(
        default=None, description="Poses accepted near the target (and each alternative)."
    )
    free_axis: FreeAxis | None = Field(
        default=None,
        description="The target carried round this world axis by any angle is accepted too "
        "(a cylinder grasped from any side: the vertical axis through the cylinder's).",
    )
    alternatives: list[PoseSpec] = Field(
        default_factory=list,
        max_length=MAX_ALTERNATIVES,
        description="Other poses accepted as well (alternative grasps), with the same "
        "tolerances and free axis.",
    )

    @model_validator(mode="after")
    def _region(self) -> Goal:
        if self.free_axis is not None and np.linalg.norm(self.free_axis.direction) < 1e-9:
            raise ValueError("free_axis.direction has zero length")
        if self.configuration is not None and not self.is_exact:
            raise ValueError(
                "an explicit configuration needs an exact target: drop tolerance, free_axis "
                "and alternatives, or the configuration"
            )
        return self

    @property
    def is_exact(self) -> bool:
        """Whether the goal is one pose (no tolerance, free axis or alternatives)."""
        loose = self.tolerance is not None and (
            any(self.tolerance.position) or self.tolerance.rotation > 0
        )
        return not (loose or self.free_axis is not None or self.alternatives)


class KeepLevel(Frozen):
    """A path constraint while an object is held: the object's own ``axis`` stays within
    ``tolerance`` of world vertical (+z) at every state of the step (a glass of water)."""

    axis: Vec3 = Field(
        default=(0.0, 0.0, 1.0),
        description="The held object's axis kept upright, in the object's own frame.",
    )
    tolerance: float = Field(
        gt=0.0,
        lt=float(np.pi / 2),
        description="Largest angle [rad] between that axis and world vertical at any state.",
    )

    @model_validator(mode="after")
    def _axis(self) -> KeepLevel:
        if np.linalg.norm(self.axis) < 1e-9:
            raise ValueError("keep_level.axis has zero length")
        return self


#: Step fields of carrying, at their defaults (left out of digests: see Scene.digest_exclude).
CARRY_DEFAULTS: dict[str, Any] = {
    "pick": None,
    "place": False,
    "keep_level": None,
    "touch_links": None,
    "lift": None,
}
#: The lift after a pick when a step does not give ``lift`` [m].
DEFAULT_LIFT = 0.05


class TaskStep(Frozen):
    """One step of a task: a named target, reached from where the previous step ended; it may
    pick an object (grasped when the step ends), carry it (keep it level) and place it."""

    name: FileName = Field(description="What the step does, e.g. 'pick' or 'place'.")
    goal: Goal = Field(description="The step's target pose or region.")
    hold: str | None = Field(
        default=None,
        description="A posture name of the robot config the arm holds while the base travels "
        "in this step (its q_pre; default: the scene's predefined_posture, or, while an object "
        "is held, the arm as the lift left it). Without pick, nothing is attached to the hand.",
    )
    pick: str | None = Field(
        default=None,
        description="An obstacle of the scene grasped when this step ends: it leaves the world "
        "and moves with the end effector from then on.",
    )
    place: bool = Field(
        default=False,
        description="The held object is released where it is when this step ends and rejoins "
        "the world there.",
    )
    keep_level: KeepLevel | None = Field(
        default=None, description="Keep the held object level at every state of this step."
    )
    touch_links: list[str] | None = Field(
        default=None,
        max_length=64,
        description="With pick: the robot links the held object may touch (default: the end "
        "effector's link and the links below it).",
    )
    lift: float | None = Field(
        default=None,
        ge=0.0,
        le=0.5,
        description=f"With pick: how far the next step first lifts the end effector straight "
        f"up, the base still [m] (default {DEFAULT_LIFT}).",
    )

    @property
    def lift_height(self) -> float:
        """The lift after this step's pick [m]."""
        return DEFAULT_LIFT if self.lift is None else self.lift


class Scene(Frozen):
    """A mobile manipulation problem: where the robot is, what is around it, what it must reach."""

    name: FileName = Field(
        description="Scene name, used in result file names: letters, digits, '_', '-', '.'."
    )
    description: str = Field(default="", description="Free text.")
    robot: str = Field(
        description="A robot config name in configs/robots/, or a path to a robot YAML file."
    )
    workspace: Workspace
    obstacles: list[Obstacle] = Field(default_factory=list, max_length=MAX_OBSTACLES)
    start: Start
    goal: Goal | None = Field(
        default=None, description="The target; a scene with a task gives its steps instead."
    )
    task: list[TaskStep] | None = Field(
        default=None,
        min_length=1,
        max_length=MAX_TASK_STEPS,
        description="Steps planned in order, each from the previous step's end (instead of goal).",
    )
    predefined_posture: str = Field(
        description="Posture name of the robot config used as q_pre (arm posture off R_m)."
    )

    @model_validator(mode="after")
    def _goal_or_task(self) -> Scene:
        if (self.goal is None) == (self.task is None):
            raise ValueError("give either 'goal' (one target) or 'task' (steps), not both")
        if self.task is not None:
            names = [step.name for step in self.task]
            if len(set(names)) != len(names):
                raise ValueError(f"task step names must differ: {names}")
            self._check_carrying()
        return self

    def _check_carrying(self) -> None:
        """Pick, place and keep_level in an order that makes sense: an object is picked from
        the world with the hand empty, held steps may keep it level, a place needs it held."""
        assert self.task is not None
        pickable = {
            o.name: o
            for o in self.obstacles
            if isinstance(o, (BoxObstacle, CylinderObstacle, SphereObstacle, MeshObstacle))
        }
        names = [o.name for o in self.obstacles]
        held: str | None = None
        for i, step in enumerate(self.task):
            where = f"task[{i}] ('{step.name}')"
            if step.keep_level is not None and held is None:
                raise ValueError(
                    f"{where}: keep_level with nothing held (an earlier step must pick an object)"
                )
            if step.pick is not None and step.place:
                raise ValueError(f"{where}: pick and place in one step")
            if step.place and held is None:
                raise ValueError(f"{where}: place with nothing held")
            if step.pick is None:
                if step.touch_links is not None or step.lift is not None:
                    raise ValueError(f"{where}: touch_links and lift go with pick")
            else:
                if held is not None:
                    raise ValueError(
                        f"{where}: picks '{step.pick}' while '{held}' is held (place it first)"
                    )
                if step.pick not in pickable:
                    kinds = "box, cylinder, sphere or mesh"
                    if step.pick in names:
                        raise ValueError(
                            f"{where}: pick '{step.pick}' is not a {kinds} obstacle "
                            "(maps, point clouds and MoveIt scenes cannot be picked)"
                        )
                    listed = ", ".join(sorted(pickable)) or "none"
                    raise ValueError(
                        f"{where}: pick '{step.pick}' is not an obstacle of the scene "
                        f"(pickable: {listed})"
                    )
            if step.place:
                held = None
            if step.pick is not None:
                held = step.pick

    @property
    def target(self) -> Goal:
        """The (first) target: ``goal``, or the first step's."""
        if self.goal is not None:
            return self.goal
        assert self.task is not None
        return self.task[0].goal

    @property
    def steps(self) -> list[TaskStep]:
        """The steps planned: the task's, or one step ``goal`` of a one-target scene."""
        if self.task is not None:
            return list(self.task)
        return [TaskStep(name="goal", goal=self.target)]

    @model_validator(mode="after")
    def _unique_names(self) -> Scene:
        seen: set[str] = set()
        for obstacle in self.obstacles:
            if obstacle.name in seen:
                raise ValueError(f"obstacle name '{obstacle.name}' is used twice")
            seen.add(obstacle.name)
        return self

    def _files(self, path: Path | None) -> list[Path]:
        """The files the obstacles name (meshes, maps and their images, point clouds, MoveIt
        scenes)."""
        return [f for o in self.obstacles for f in self.obstacle_files(o, path)]

    @staticmethod
    def obstacle_files(obstacle: Obstacle, path: Path | None) -> list[Path]:
        """The files one obstacle names (its mesh, map and image, cloud or MoveIt scene)."""
        scene_dir = path.parent if path is not None else None
        if isinstance(obstacle, (MeshObstacle, PointCloudObstacle, MoveItSceneObstacle)):
            return [obstacle.resolve(scene_dir)]
        if isinstance(obstacle, OccupancyMapObstacle):
            return list(obstacle.files(scene_dir))
        return []

    def obstacle_digest(self, obstacle: Obstacle, path: Path | None) -> str:
        """sha256 of one obstacle and the files it names (what the per-obstacle guard of a
        saved roadmap holds: :mod:`hsplan.planning.changes`)."""
        return content_digest(obstacle, self.obstacle_files(obstacle, path))

    def workspace_digest(self) -> str:
        """sha256 of the workspace alone."""
        return content_digest(self.workspace)

    def digest_exclude(self) -> dict[str, Any] | None:
        """What a content digest leaves out: the goal-region and task fields at their defaults,
        so that a scene with one exact target digests as scenes did before regions and tasks
        existed (its recorded results still replay)."""
        exclude: dict[str, Any] = {}
        if self.task is None:
            exclude["task"] = True
        else:
            # Carrying fields at their defaults: a task that carries nothing digests as before.
            unset_steps = {
                i: {k for k, v in CARRY_DEFAULTS.items() if getattr(step, k) == v}
                for i, step in enumerate(self.task)
            }
            exclude["task"] = {i: keys for i, keys in unset_steps.items() if keys}
        if self.goal is not None:
            loose: dict[str, Any] = {"tolerance": None, "free_axis": None, "alternatives": []}
            unset = {k for k, v in loose.items() if getattr(self.goal, k) == v}
            if unset:
                exclude["goal"] = unset
        return exclude or None

    def digest(self, path: Path | None) -> str:
        """sha256 of the scene's content and of the files it names (meshes, maps and their
        images, point clouds, MoveIt scenes; ``path``: the scene file, to which their names
        are relative): what a result records as ``scene_sha256``."""
        return content_digest(self, self._files(path), exclude=self.digest_exclude())

    def world_digest(self, path: Path | None) -> str:
        """sha256 of the world alone: the workspace, the obstacles and the files they name, not
        the start, the targets or the names (what guards a saved roadmap)."""
        return content_digest(
            self,
            self._files(path),
            exclude={
                n: True for n in type(self).model_fields if n not in ("workspace", "obstacles")
            },
        )
