"""``hsplan robots --check NAME``: load a robot config and report what planning will rely on.

Self-collision at every posture, the reach radius, the footprint radius of each posture, the
Eq. 3 weights, the reachability map (built on first use, with its build time and size), and
warnings about anything odd: a posture in collision (an error), an end-effector frame that
does not move with the arm joints, an arm joint with zero range.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hsplan.config.loading import load_robot_config
from hsplan.errors import RobotModelError
from hsplan.robot.model import RobotModel
from hsplan.world.collision import CollisionChecker


@dataclass
class RobotCheck:
    """What :func:`check_robot` found; ``errors`` make ``hsplan robots --check`` exit 2."""

    name: str
    file: str
    dof: int
    reach_radius: float  #: [m] from the base origin: the farthest the arm's geometry gets
    postures: dict[str, list[str]]  #: posture -> colliding pairs "a <-> b" (empty: free)
    footprints: dict[str, float]  #: posture -> footprint radius [m]
    weights: dict[str, float]  #: Eq. 3 weight of each entry
    reachability: dict[str, Any]  #: file, built, build seconds, voxels, samples, bytes
    warnings: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def check_robot(
    reference: str | Path,
    *,
    cache_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RobotCheck:
    """Check the robot config ``reference`` (a name or a YAML path)."""
    from hsplan.regions.reachability import load_or_build
    from hsplan.robot.setup import footprint_radii

    config, path = load_robot_config(reference)
    robot = RobotModel(config, path)
    errors: list[str] = []
    warnings: list[str] = []
    try:
        checker = CollisionChecker(robot, [])
    except RobotModelError as exc:  # rigidly attached bodies in contact
        return RobotCheck(robot.name, str(path), robot.dof, 0.0, {}, {}, {}, {}, [], [exc.message])
    qs = {name: np.concatenate([np.zeros(3), robot.posture(name)]) for name in config.postures}
    footprints = dict(zip(qs, footprint_radii(robot, list(qs.values())), strict=True))
    postures: dict[str, list[str]] = {}
    for name, q in qs.items():
        postures[name] = [f"{a} <-> {b}" for a, b in checker.report(q).pairs]
        if postures[name]:
            errors.append(f"posture '{name}' is in self-collision: {', '.join(postures[name][:3])}")
        outside = [
            j.name
            for j, v in zip(robot.arm_joints, q[3:], strict=True)
            if j.kind != "continuous" and not j.lower - 1e-9 <= v <= j.upper + 1e-9
        ]
        if outside:
            errors.append(f"posture '{name}' is outside the limits of {', '.join(outside)}")
    for joint in robot.arm_joints:  # (a zero range is refused when the robot loads)
        if joint.kind != "continuous" and joint.upper - joint.lower < 1e-3:
            warnings.append(
                f"arm joint '{joint.name}' has almost no range ({joint.upper - joint.lower:.2g})"
            )
    if not _end_effector_moves(robot):
        warnings.append(
            f"end-effector frame '{config.end_effector}' does not move with the arm joints"
        )
    reachability: dict[str, Any] = {}
    # With errors the map is not built: the robot cannot be used as it is.
    if not errors:
        reach, file, built = load_or_build(robot, cache_dir=cache_dir, progress=progress)
        reachability = {
            "file": str(file),
            "built": built,
            "build_seconds": reach.build_seconds,
            "voxels": len(reach.keys),
            "samples": reach.params.samples,
            "valid_samples": reach.valid_samples,
            "bytes": file.stat().st_size,
        }
    weights = dict(zip(robot.joint_names, (float(w) for w in robot.weights), strict=True))
    return RobotCheck(
        robot.name,
        str(path),
        robot.dof,
        float(checker.reach_radius),
        postures,
        footprints,
        weights,
        reachability,
        warnings,
        errors,
    )


def _end_effector_moves(robot: RobotModel, samples: int = 16) -> bool:
    """Whether the end effector's pose changes over random arm configurations."""
    rng = np.random.default_rng(0)
    qs = np.zeros((samples, robot.dof))
    qs[:, 3:] = rng.uniform(robot.arm_lower, robot.arm_upper, (samples, robot.dof - 3))
    poses = robot.ee_poses(qs)
    return bool(np.ptp(poses.reshape(samples, -1), axis=0).max() > 1e-9)
