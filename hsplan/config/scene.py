"""The scene file format: room, obstacles, start, target end-effector pose.

All lengths in [m], angles in [rad], poses in the world frame (z up, the floor at z = 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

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
from hsplan.limits import MAX_MAGNITUDE, MAX_OBSTACLES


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


def _relative(file: str, folder: Path | None) -> Path:
    path = Path(file)
    return folder / path if not path.is_absolute() and folder is not None else path


Obstacle = Annotated[
    BoxObstacle
    | CylinderObstacle
    | SphereObstacle
    | MeshObstacle
    | OccupancyMapObstacle
    | PointCloudObstacle,
    Field(discriminator="type"),
]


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


class Goal(Frozen):
    """The target end-effector pose p_goal, and optionally an explicit goal configuration."""

    position: Vec3 = Field(description="End-effector position in the world frame [m].")
    orientation: Orientation = Field(description="End-effector orientation in the world frame.")
    configuration: list[Coordinate] | None = Field(
        default=None,
        description="Explicit goal configuration (x, y, theta, arm joints...) [m, rad]; "
        "if omitted, one is found by inverse kinematics.",
    )

    def pose(self) -> np.ndarray:
        """p_goal as a 4x4 transform in the world frame."""
        pose = np.eye(4)
        pose[:3, :3] = self.orientation.matrix()
        pose[:3, 3] = self.position
        return pose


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
    goal: Goal
    predefined_posture: str = Field(
        description="Posture name of the robot config used as q_pre (arm posture off R_m)."
    )

    @model_validator(mode="after")
    def _unique_names(self) -> Scene:
        seen: set[str] = set()
        for obstacle in self.obstacles:
            if obstacle.name in seen:
                raise ValueError(f"obstacle name '{obstacle.name}' is used twice")
            seen.add(obstacle.name)
        return self

    def digest(self, path: Path | None) -> str:
        """sha256 of the scene's content and of the files it names (meshes, maps and their
        images, point clouds; ``path``: the scene file, to which their names are relative): what a result records as ``scene_sha256``."""
        scene_dir = path.parent if path is not None else None
        files: list[Path] = []
        for o in self.obstacles:
            if isinstance(o, (MeshObstacle, PointCloudObstacle)):
                files.append(o.resolve(scene_dir))
            elif isinstance(o, OccupancyMapObstacle):
                files += o.files(scene_dir)
        return content_digest(self, files)
