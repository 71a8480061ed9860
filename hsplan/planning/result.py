"""Typed planning results: status, path, cost trace, counters and timings.

A :class:`PlanResult` serialises to JSON with one call (``model_dump_json``); failures carry a
named :class:`PlanStatus` in the manner of MoveIt's error codes, never ``None``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError

from hsplan.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NO_PATH, EXIT_OK, ConfigError
from hsplan.io import is_file, not_a_file, write_atomic
from hsplan.limits import MAX_RESULT_BYTES, MAX_SAMPLES, MAX_TIME


class PlanStatus(StrEnum):
    """Outcome of a planning run."""

    SUCCESS = "SUCCESS"  #: a collision-free path from the start to a goal configuration
    TIMED_OUT = "TIMED_OUT"  #: the budget ended before any path was found
    INVALID_START = "INVALID_START"  #: the start configuration collides or is out of bounds
    GOAL_UNREACHABLE = "GOAL_UNREACHABLE"  #: no goal configuration reaches the target pose
    INVALID_INPUT = "INVALID_INPUT"  #: a scene, robot or planner file is invalid
    #: the planner returned a path that failed the final re-check (a planner bug): not given out
    INVALID_PATH = "INVALID_PATH"
    #: Ctrl-C or SIGTERM stopped planning; the path, if any, is the best one found (re-checked)
    INTERRUPTED = "INTERRUPTED"

    @property
    def exit_code(self) -> int:
        """The CLI's exit code: 0 path found, 1 no (valid) path within the budget, 2 bad input
        or a problem that cannot be planned, 130 interrupted (128 + SIGINT, as shells do)."""
        if self is PlanStatus.SUCCESS:
            return EXIT_OK
        if self is PlanStatus.INTERRUPTED:
            return EXIT_INTERRUPTED
        no_path = self in (PlanStatus.TIMED_OUT, PlanStatus.INVALID_PATH)
        return EXIT_NO_PATH if no_path else EXIT_BAD_INPUT


class Budget(BaseModel):
    """When to stop: wall-clock seconds and/or a cap on drawn samples (whichever comes first),
    or earlier at the first solution (``first``) or once a path costs at most ``cost``."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    time: float | None = Field(default=None, gt=0, le=MAX_TIME, description="Wall-clock limit [s].")
    max_samples: int | None = Field(
        default=None, gt=0, le=MAX_SAMPLES, description="Cap on samples drawn."
    )
    first: bool = Field(default=False, description="Stop at the first (re-checked) solution.")
    cost: float | None = Field(
        default=None, gt=0, le=1e9, description="Stop once the best path costs at most this."
    )

    def model_post_init(self, __context: object) -> None:
        if self.time is None and self.max_samples is None:
            raise ValueError("a budget needs a time limit, a sample cap, or both")


class Record(BaseModel):
    """A part of the result file: its keys are exactly the fields (``hsplan schema result``)."""

    model_config = ConfigDict(extra="forbid")


class Counters(Record):
    """Work done by a planner, and where its time went [s]."""

    samples: int = 0  #: samples drawn (valid or not)
    vertices: int = 0  #: vertices in the roadmap (valid samples, start and goals)
    edges: int = 0  #: edges in the roadmap (lazy: most never checked)
    state_checks: int = 0  #: configurations collision-checked (samples and edge states)
    edge_checks: int = 0  #: edges collision-checked (at the edge or the verification step)
    invalid_edges: int = 0  #: edges found in collision and removed
    edges_rejected: int = 0  #: candidate edges the edge filter found certainly colliding
    edge_states: int = 0  #: interior edge states collision-checked
    edge_states_saved: int = 0  #: interior states of invalid edges skipped by early exit
    #: interior edge states a clearance certificate proved free, not checked
    #: (:mod:`hsplan.world.motion_certificates`)
    edge_states_certified: int = 0
    searches: int = 0  #: graph searches run
    expansions: int = 0  #: vertices expanded by graph search
    goals: int = 0  #: goal configurations in the roadmap
    recalled: int = 0  #: vertices taken from an earlier run's roadmap (a task step, --roadmap)
    time_sampling: float = 0.0
    time_nearest: float = 0.0
    time_collision: float = 0.0
    time_search: float = 0.0
    time_goals: float = 0.0  #: drawing goal configurations during planning (IK)
    time_setup: float = 0.0  #: on the clock before the engine ran (regions, goal source)
    time_regions: float = 0.0  #: region identification (part of time_setup)
    time_bookkeeping: float = 0.0  #: the rest: roadmap growth, edge costs, heuristic values
    time_total: float = 0.0  #: everything, from the planner's start (regions included)
    #: path simplification after planning [s] (not part of ``time_total``, which is planning)
    time_simplify: float = 0.0
    #: time parameterization after simplification [s] (not part of ``time_total``)
    time_trajectory: float = 0.0

    @classmethod
    def total(cls, parts: list[Counters]) -> Counters:
        """The work of several engine runs (a decoupled planner's stages) added up."""
        sums = {name: sum(getattr(c, name) for c in parts) for name in cls.model_fields}
        return cls.model_validate(sums)

    def shares(self) -> dict[str, float]:
        """Share of ``time_total`` [0, 1] in collision checking, nearest neighbours, search,
        sampling, goal drawing, setup (region identification) and bookkeeping."""
        total = max(self.time_total, 1e-12)
        return {
            "collision": self.time_collision / total,
            "nearest": self.time_nearest / total,
            "search": self.time_search / total,
            "sampling": self.time_sampling / total,
            "goals": self.time_goals / total,
            "setup": self.time_setup / total,
            "bookkeeping": self.time_bookkeeping / total,
        }


class CostPoint(Record):
    """One improvement of the best solution."""

    time: float  #: since the start of planning [s]
    cost: float  #: path length under the Eq. 3 metric
    samples: int  #: samples drawn when it was found


class PlanPath(Record):
    """Waypoints of a path; consecutive ones are joined by straight lines in C-space."""

    joint_names: list[str]
    waypoints: list[list[float]]

    @classmethod
    def joined(cls, paths: list[PlanPath]) -> PlanPath:
        """Paths one after the other, each starting where the previous one ends (that
        waypoint once): a task's steps."""
        waypoints: list[list[float]] = []
        for path in paths:
            waypoints += path.waypoints[1:] if waypoints else path.waypoints
        return cls(joint_names=paths[0].joint_names, waypoints=waypoints)

    @property
    def array(self) -> np.ndarray:
        """The waypoints as an (n, dof) float array, in the order of ``joint_names``."""
        return np.asarray(self.waypoints, dtype=float).reshape(len(self.waypoints), -1)


class Trajectory(Record):
    """The path timed under the robot's velocity and acceleration limits
    (:mod:`hsplan.trajectory`), sampled at a fixed rate; ``hsplan export`` writes it as CSV,
    JSON or a ``trajectory_msgs/JointTrajectory``-shaped YAML.

    It starts at the start and ends at the path's goal configuration, both at rest. Angles of
    wrapping entries (base heading, continuous joints) are in [-pi, pi), as in ``path``:
    differentiate them on the circle.
    """

    joint_names: list[str]  #: as ``path.joint_names``: base_x, base_y, base_theta, arm joints
    time: list[float]  #: [s] from 0, increasing; the last entry is ``duration``
    positions: list[list[float]]  #: (n, dof) [m] or [rad]
    velocities: list[list[float]]  #: (n, dof) [m/s] or [rad/s]
    accelerations: list[list[float]]  #: (n, dof) [m/s^2] or [rad/s^2]
    velocity_limits: list[float]  #: (dof,) applied limit of each entry [m/s] or [rad/s]
    acceleration_limits: list[float]  #: (dof,) applied limit of each entry [m/s^2], [rad/s^2]
    duration: float  #: [s]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(time (n,), positions, velocities, accelerations (n, dof))`` as float arrays."""
        n = len(self.time)
        return (
            np.asarray(self.time, dtype=float),
            np.asarray(self.positions, dtype=float).reshape(n, -1),
            np.asarray(self.velocities, dtype=float).reshape(n, -1),
            np.asarray(self.accelerations, dtype=float).reshape(n, -1),
        )


class ReachedGoal(Record):
    """Where the path's end put the end effector, for a target that accepts more than one
    pose: which of its poses it is nearest (0: the scene's own, i: alternative i), the pose,
    and how far outside the region it lies (within the final re-check's 1 mm / 0.01 rad)."""

    alternative: int
    position: list[float]  #: [m], world frame
    quaternion: list[float]  #: (w, x, y, z), world frame
    position_error: float  #: [m] beyond the region's tolerance
    rotation_error: float  #: [rad] beyond the region's tolerance


class HeldObject(Record):
    """An object and a pose of it: in a step's ``held``, the pose in the end effector's frame
    of the object the hand holds; in its ``placed``, the world pose where it was left."""

    object: str
    position: list[float]  #: [m]
    quaternion: list[float]  #: (w, x, y, z)


class RegionStats(Record):
    """How a region-guided planner (harmonious) saw the scene."""

    source: str  #: "computed", or the regions file used
    time: float  #: region identification [s], inside the planning clock
    manipulation_cells: int  #: cells of R_m
    base_cells: int  #: cells of R_b
    manipulation_mass: float  #: the harmonious PMF's probability of R_m (Eq. 2)
    vertices_manipulation: int  #: roadmap vertices tagged R_m
    vertices_base: int  #: roadmap vertices tagged R_b


class RoadmapReport(Record):
    """What a run did with its roadmap file (``--roadmap``, :mod:`hsplan.planning.roadmaps`):
    what it recalled, what the world's changes did to it (:mod:`hsplan.planning.changes`),
    what was checked ahead and what was saved."""

    file: str
    recalled: bool  #: a file was read (False: none yet; this run wrote the first)
    read_bytes: int = 0
    read_time: float = 0.0  #: [s] reading, checking the guard and refreshing, before planning
    #: obstacles added, moved (or changed) and removed since the roadmap's world
    added: list[str] = Field(default_factory=list)
    moved: list[str] = Field(default_factory=list)
    removed: list[str] = Field(default_factory=list)
    vertices: int = 0  #: in the file
    edges: int = 0  #: in the file
    #: vertices near an added or moved obstacle (its box, within the robot's reach); of
    #: those, the ones the robot's coarse spheres put in touch with it, dropped with their
    #: edges (unchecked: some may be free; the roadmap loses only density there)
    near_vertices: int = 0
    near_dropped: int = 0
    near_dropped_edges: int = 0
    #: near an added or moved obstacle and checked again before a path used them (where the
    #: problem does not say which shapes each obstacle is)
    suspect_vertices: int = 0
    unchecked_again: int = 0  #: checked edges near an added or moved obstacle
    #: vertices found colliding (by a path, or checked before the save), dropped with their
    #: edges from the saved file
    dropped_vertices: int = 0
    dropped_edges: int = 0
    kept_checked: int = 0  #: checked edges recalled as checked
    ahead_valid: int = 0  #: edges checked ahead before the save and found free
    ahead_dropped: int = 0  #: edges checked ahead and found colliding (not saved)
    ahead_time: float = 0.0  #: [s] checking ahead, off the planning clock
    saved_bytes: int = 0
    saved_vertices: int = 0
    saved_edges: int = 0
    save_time: float = 0.0  #: [s] writing the file
    not_saved: str = ""  #: why the roadmap was not written (over the size cap), if it was not


#: Why planning stopped: the time limit, the sample cap, the first solution (``first``), a
#: path within the ``cost`` target, or an interruption (Ctrl-C).
StopReason = Literal["time", "samples", "first", "cost", "interrupt"]


class StageReport(Record):
    """One stage of a staged planner (decoupled): the base alone or the arm alone."""

    name: Literal["tuck", "base", "arm"]  #: arm to q_pre at the start base; base; arm to goal
    attempt: int = 0  #: 0, or the retry (another goal base pose) this stage belongs to
    started: float  #: [s] since the planner's clock started
    time: float  #: [s] spent in the stage
    share: float | None  #: [s] the stage was allotted (None: no time limit)
    initial_solution_time: float | None  #: [s] since the stage started; None: none found
    cost: float | None  #: the stage's best path cost (Eq. 3 metric)
    samples: int
    solved: bool
    stopped_by: StopReason


class StepResult(Record):
    """One step of a task (:mod:`hsplan.planning.tasks`): its share of the budget, when it ran,
    and what it found. Its path starts where the previous step's ended."""

    name: str
    status: PlanStatus
    message: str = ""
    budget: Budget  #: the step's share of the task's budget
    started: float  #: [s] since the task's clock started
    time: float  #: [s] the step took (goal resolution, planning and simplification)
    initial_solution_time: float | None = None  #: [s] since the step's planning started
    raw_cost: float | None = None
    final_cost: float | None = None
    path: PlanPath | None = None
    raw_path: PlanPath | None = None
    trajectory: Trajectory | None = None  #: the step's path timed, at rest at both ends
    goal_reached: ReachedGoal | None = None
    counters: Counters = Field(default_factory=Counters)
    stopped_by: StopReason | None = None
    regions: RegionStats | None = None
    #: the object held during the step (its pose in the end effector's frame), or None
    held: HeldObject | None = None
    #: where the step left the object it placed (world pose), or None
    placed: HeldObject | None = None
    #: waypoints at the path's start that lift the end effector after a pick (0: none)
    lift_waypoints: int = 0


@dataclass(frozen=True)
class Progress:
    """A snapshot of a planner at work, for live displays (:func:`hsplan.planning.plan`'s
    ``observer`` gets one after every batch of samples)."""

    elapsed: float  #: [s] since the planner's clock started
    samples: int
    vertices: int
    goals: int
    best_cost: float | None
    solutions: int  #: improvements found so far


class PlanResult(Record):
    """Everything ``hsplan plan`` writes."""

    scene: str
    robot: str
    planner: str
    parameters: dict[str, object]
    seed: int
    budget: Budget
    status: PlanStatus
    message: str = ""
    initial_solution_time: float | None = None  #: [s]
    #: cost of ``path``: the simplified path when simplification ran, else the planner's own
    final_cost: float | None = None
    cost_trace: list[CostPoint] = Field(default_factory=list)
    counters: Counters = Field(default_factory=Counters)
    #: what to execute: the planner's path after simplification (``raw_path`` without it)
    path: PlanPath | None = None
    #: the planner's own path and cost, before simplification (the paper's tables compare
    #: these); equal to ``path`` / ``final_cost`` when simplification was off (``--raw``)
    raw_path: PlanPath | None = None
    raw_cost: float | None = None
    #: ``path`` timed under the robot's limits (None: no path, or timing was not asked for)
    trajectory: Trajectory | None = None
    verification_resolution: float | None = None  #: resolution of the final path re-check
    #: the pose reached at the path's end (None: no path)
    goal_reached: ReachedGoal | None = None
    regions: RegionStats | None = None  #: region-guided planners only
    stopped_by: StopReason | None = None  #: why planning stopped (None: it never started)
    stages: list[StageReport] | None = None  #: staged planners (decoupled) only
    #: a task's steps, in order (None: a one-target scene); ``path`` runs through them all
    steps: list[StepResult] | None = None
    roadmap: RoadmapReport | None = None  #: ``--roadmap`` runs only
    #: What was planned, to rebuild it later (``hsplan replay``): the scene and robot config
    #: files (absolute) and sha256 digests of their validated content
    #: (:meth:`hsplan.config.scene.Scene.digest`: with its mesh files;
    #: :meth:`hsplan.robot.model.RobotModel.digest`: with its URDF and SRDF).
    scene_file: str | None = None
    scene_sha256: str | None = None
    robot_file: str | None = None
    robot_sha256: str | None = None
    #: Base positions (n, 2) and region tags (n,) of the roadmap's vertices, for plots; not
    #: serialised.
    _vertex_xy: Any = PrivateAttr(default=None)
    _vertex_tags: Any = PrivateAttr(default=None)
    #: The run's roadmap (:class:`~hsplan.planning.engine.lazyprm.RoadmapMemory`), for the
    #: next step of a task or a roadmap file; planners on the LazyPRM* engine only.
    _memory: Any = PrivateAttr(default=None)
    #: a task's step problems (each in its own world), for timing its steps
    _step_problems: Any = PrivateAttr(default=None)

    @property
    def solved(self) -> bool:
        """Whether the run gave a path (SUCCESS, or INTERRUPTED with the best path so far)."""
        return self.path is not None

    @property
    def waypoints(self) -> np.ndarray | None:
        """``path`` as an (n, dof) array (None: no path)."""
        return self.path.array if self.path is not None else None

    @property
    def raw_waypoints(self) -> np.ndarray | None:
        """``raw_path``, the planner's own path before simplification, as an (n, dof) array."""
        return self.raw_path.array if self.raw_path is not None else None

    @property
    def costs(self) -> np.ndarray:
        """The cost trace as a (k, 3) array: time [s], cost, samples of each improvement."""
        rows = [(p.time, p.cost, p.samples) for p in self.cost_trace]
        return np.asarray(rows, dtype=float).reshape(len(rows), 3)

    def to_json(self, *, indent: int | None = 2) -> str:
        """The result as ``hsplan plan`` writes it (:meth:`from_json` reads it back)."""
        return self.model_dump_json(indent=indent)

    @classmethod
    def from_json(cls, text: str | bytes, *, source: Path | None = None) -> PlanResult:
        """A result from its JSON text, validated; a :class:`~hsplan.errors.ConfigError`
        naming the first bad field otherwise (``source``: the file it came from)."""
        try:
            return cls.model_validate_json(text)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"]) or "top level"
            raise ConfigError(
                f"not a result file of hsplan plan ({exc.error_count()} problems; first at "
                f"'{where}': {first['msg']})",
                source=source,
            ) from None

    def save(self, path: str | Path) -> Path:
        """Write the result JSON to ``path`` (atomically), as ``hsplan plan --out``."""
        return write_atomic(Path(path), self.to_json() + "\n")

    @classmethod
    def load(cls, path: str | Path) -> PlanResult:
        """A result file written by ``hsplan plan`` (or :meth:`save`), validated."""
        file = Path(path)
        if not is_file(file):
            raise ConfigError(f"result file {file} {not_a_file(file)}")
        try:
            if file.stat().st_size > MAX_RESULT_BYTES:
                raise ConfigError(f"result file {file} is larger than {MAX_RESULT_BYTES} bytes")
            data = file.read_bytes()
        except OSError as exc:
            raise ConfigError(
                f"result file {file} cannot be read ({exc.strerror or exc})"
            ) from None
        return cls.from_json(data, source=file)


#: What receives :class:`Progress` snapshots.
Observer = Callable[[Progress], None]
