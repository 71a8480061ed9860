"""The robot config format: which URDF, which joints are planned, postures, sphere models.

A robot is data: a second robot needs only a new YAML file in ``configs/robots/``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from hsplan.config.base import Coordinate, FileName, Frozen, PositiveFloat, Vec3


class ModelSource(Frozen):
    """Where a URDF or SRDF file comes from: the example-robot-data package or a file path."""

    package: Literal["example-robot-data"] | None = Field(
        default=None, description="Take 'path' relative to example-robot-data's robots folder."
    )
    path: str = Field(
        description="File path; relative to the package's robots folder when 'package' is set, "
        "otherwise relative to the robot config file."
    )


class SphereSpec(Frozen):
    """A sphere in the base frame [m]."""

    center: Vec3
    radius: PositiveFloat


class BaseSpec(Frozen):
    """The mobile base: a planar joint x, y, theta, driven holonomically or differentially."""

    type: Literal["planar"] = "planar"
    drive: Literal["holonomic", "differential"] = Field(
        default="holonomic",
        description="holonomic: moves in any direction (the PR2); differential: turns in "
        "place and drives along its heading, forwards or backwards (TIAGo, Fetch, Stretch).",
    )
    frame: str | None = Field(
        default=None,
        description="URDF link the planar joint carries (default: the URDF's root link).",
    )


class RegionSpheres(Frozen):
    """Sphere models of Sec. IV-A used by manipulation-region analysis.

    S_b approximates the base (and every body rigid with it); S_m approximates the arm in the
    predefined posture. When ``base`` is omitted, or for S_m always, the spheres cover the
    collision meshes with radii of at most ``max_radius``.
    """

    base: list[SphereSpec] | None = Field(
        default=None, description="S_b in the base frame; derived from the meshes if omitted."
    )
    max_radius: PositiveFloat = Field(
        default=0.04,
        ge=0.005,
        description="Largest sphere radius when deriving S_b and S_m from the meshes [m]; the "
        "models are at most this much wider than the robot.",
    )


#: A limit of motion: at least 1e-3 (a millimetre or a milliradian per second, or per second
#: squared: anything slower is a typo, and TOPP-RA finds no timing under it).
Limit = Annotated[float, Field(ge=1e-3, le=1e4)]


class MotionLimits(Frozen):
    """Velocity and acceleration limits that time a path into a trajectory
    (:mod:`hsplan.trajectory`).

    The base's linear limits bound the speed and acceleration of its centre in the plane
    (applied per axis as limit / sqrt(2), so that the norm never exceeds them); its angular
    limits bound the heading's rate. Arm joints move at most at their URDF velocity limit,
    scaled by ``arm_velocity_scale``, and accelerate at most at ``arm_acceleration`` (a URDF
    carries no acceleration limits); ``arm_velocity`` and ``arm_accelerations`` override single
    joints (a velocity above the URDF's is refused when the robot loads).
    """

    base_linear_velocity: Limit = Field(
        default=0.5, description="Largest speed of the base in the plane [m/s]."
    )
    base_linear_acceleration: Limit = Field(
        default=0.5, description="Largest acceleration of the base in the plane [m/s^2]."
    )
    base_angular_velocity: Limit = Field(
        default=1.0, description="Largest turning rate of the base [rad/s]."
    )
    base_angular_acceleration: Limit = Field(
        default=1.0, description="Largest angular acceleration of the base [rad/s^2]."
    )
    arm_velocity_scale: float = Field(
        default=1.0,
        ge=1e-3,
        le=1.0,
        description="Share of each arm joint's URDF velocity limit that is used, (0, 1].",
    )
    arm_acceleration: Limit = Field(
        default=2.0, description="Largest acceleration of every arm joint [rad/s^2 or m/s^2]."
    )
    arm_velocity: dict[str, Limit] = Field(
        default_factory=dict,
        description="Velocity limit of single arm joints [rad/s or m/s], at most the URDF's.",
    )
    arm_accelerations: dict[str, Limit] = Field(
        default_factory=dict,
        description="Acceleration limit of single arm joints [rad/s^2 or m/s^2].",
    )


class RobotConfig(Frozen):
    """A mobile manipulator: planar base + one planned arm, everything else locked."""

    name: FileName = Field(
        description="Robot name, used in cache file names: letters, digits, '_', '-', '.'."
    )
    description: str = ""
    urdf: ModelSource
    srdf: ModelSource | None = Field(
        default=None, description="SRDF whose disable_collisions pairs filter self-collision."
    )
    base: BaseSpec = Field(default_factory=BaseSpec)
    arm_joints: list[str] = Field(min_length=1, description="Planned arm joints, base to tip.")
    end_effector: str = Field(description="URDF frame (link) of the end effector.")
    locked_joints: dict[str, Coordinate] = Field(
        default_factory=dict,
        description="Value of every joint that is not planned [rad or m]; a joint missing "
        "here is locked at its neutral value clipped into its limits.",
    )
    postures: dict[str, list[Coordinate]] = Field(
        description="Named arm postures, one value per arm joint [rad]."
    )
    disable_collisions: list[tuple[str, str]] = Field(
        default_factory=list, description="Extra link pairs whose self-collision is ignored."
    )
    metric_weights: list[PositiveFloat] | None = Field(
        default=None,
        description="Override of the Eq. 3 weights (x, y, theta, arm joints...); by default "
        "w_x = w_y = 1 and each angular DoF is weighted by its distance to the end effector.",
    )
    weights_posture: str | None = Field(
        default=None,
        description="Posture at which the joint-to-end-effector distances are measured "
        "(default: all arm joints at 0, clipped into their limits).",
    )
    region_spheres: RegionSpheres = Field(default_factory=RegionSpheres)
    limits: MotionLimits = Field(
        default_factory=MotionLimits,
        description="Velocity and acceleration limits for timing paths into trajectories.",
    )

    @model_validator(mode="after")
    def _consistent(self) -> RobotConfig:
        n = len(self.arm_joints)
        if len(set(self.arm_joints)) != n:
            raise ValueError("arm_joints lists a joint twice")
        for name, values in self.postures.items():
            if len(values) != n:
                raise ValueError(
                    f"postures.{name}: {len(values)} values, expected {n} (one per arm joint)"
                )
        if not self.postures:
            raise ValueError("postures: at least one named posture is required")
        if self.weights_posture is not None and self.weights_posture not in self.postures:
            raise ValueError(
                f"weights_posture: unknown posture '{self.weights_posture}'; "
                f"valid choices: {', '.join(sorted(self.postures))}"
            )
        if self.metric_weights is not None and len(self.metric_weights) != n + 3:
            raise ValueError(f"metric_weights: expected {n + 3} values (x, y, theta, arm)")
        for field in ("arm_velocity", "arm_accelerations"):
            unknown = sorted(set(getattr(self.limits, field)) - set(self.arm_joints))
            if unknown:
                raise ValueError(
                    f"limits.{field} names joints that are not arm joints: {', '.join(unknown)}; "
                    f"valid choices: {', '.join(self.arm_joints)}"
                )
        overlap = set(self.arm_joints) & set(self.locked_joints)
        if overlap:
            raise ValueError(
                f"locked_joints names planned arm joints: {', '.join(sorted(overlap))}"
            )
        return self

    @property
    def digest_exclude(self) -> dict[str, Any] | None:
        """What a content digest leaves out: the drive of a holonomic base (the default), so
        that such a config digests as configs did before drives existed, and its recorded
        results still replay."""
        return {"base": {"drive"}} if self.base.drive == "holonomic" else None

    @property
    def dof(self) -> int:
        """Planned degrees of freedom: 3 for the base plus the arm joints."""
        return 3 + len(self.arm_joints)
