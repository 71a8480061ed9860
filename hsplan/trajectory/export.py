"""A planned trajectory as text other tools read: CSV, JSON, or a ROS ``JointTrajectory``.

``hsplan plan`` times its path under the robot's limits into a
:class:`hsplan.planning.result.Trajectory` (the result's ``trajectory`` field): ``n`` samples
of ``dof`` entries, positions [m] or [rad], velocities [m/s] or [rad/s], accelerations
[m/s^2] or [rad/s^2], at times [s] from 0. This module only reads it, in two steps:

1. :func:`check_trajectory` is the one check of a trajectory read from a file (``replay``
   calls it too): the result has a path and a trajectory of that path's entries; ``time`` has
   two entries at least (the start and the goal), starts at 0, increases by 1 ns at least (ROS
   counts nanoseconds) and ends at ``duration``; every array is ``n`` by ``dof`` and finite,
   the limits positive. A damaged file fails here, naming the field, never half-way through
   a format.
2. A function of :data:`FORMATS` (name -> function, the names ``hsplan export --format``
   offers) turns a checked trajectory into text:

   - ``csv``: a header row, then one row per sample: ``time`` [s], one column per entry for
     positions (``<name>``), then velocities (``<name>.velocity``), then accelerations
     (``<name>.acceleration``). Floats are written in full (``repr``): they read back exactly.
   - ``json``: the trajectory as the result holds it (the model's keys), indented.
   - ``ros``: a ``trajectory_msgs/JointTrajectory`` as YAML (``joint_names``, and ``points``
     with ``positions``, ``velocities``, ``accelerations`` and ``time_from_start``), the form
     ``rostopic pub -f`` reads. ``time_from_start`` is a ROS 1 duration ``{secs, nsecs}``
     (ROS 2's ``builtin_interfaces/Duration`` names them ``sec`` and ``nanosec``). The planar
     base (entries ``base_x``, ``base_y``, ``base_theta``) becomes the variables of MoveIt's
     planar virtual joint, ``<base_joint>/x``, ``<base_joint>/y``, ``<base_joint>/theta``;
     ``base_joint`` defaults to ``virtual_joint``, the MoveIt Setup Assistant's name. (MoveIt
     itself carries a multi-DOF joint in a ``MultiDOFJointTrajectory``: a consumer splits the
     base off by these names.)

Every format keeps the result's angles as they are: wrapping entries (the base heading,
continuous joints) lie in [-pi, pi) and jump by 2 pi where they cross it.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
import yaml

from hsplan.errors import ConfigError, HsplanError, UnknownNameError

if TYPE_CHECKING:
    from hsplan.planning.result import PlanResult, Trajectory

#: MoveIt Setup Assistant's name of the virtual joint between the world and the robot.
BASE_JOINT = "virtual_joint"
#: Longest trajectory [s]: a ROS duration counts its seconds in an int32 (68 years; a longer
#: one is a damaged file).
MAX_DURATION = float(2**31 - 1)
#: Smallest step between two samples [s]: ROS durations count nanoseconds.
MIN_STEP = 1e-9
#: The arrays of a trajectory, one row per sample.
SAMPLED = ("positions", "velocities", "accelerations")


def check_trajectory(result: PlanResult, source: str | Path | None = None) -> Trajectory:
    """The result's trajectory, checked as described in the module docstring; raises
    :class:`HsplanError` (no path, no trajectory) or :class:`ConfigError` (a damaged
    trajectory) naming ``source`` (the result file) and the field."""
    if result.path is None:
        raise HsplanError(
            f"field 'path': the result of {result.scene} / {result.planner} (status "
            f"{result.status.value}) holds no path, and so no trajectory to export",
            source=source,
        )
    trajectory = result.trajectory
    if trajectory is None:
        held = f"field 'trajectory': the result of {result.scene} / {result.planner} holds a path"
        command = f"hsplan plan {result.scene_file or result.scene} --planner {result.planner}"
        if result.counters.time_trajectory > 0:  # timing ran, and the result says why it failed
            raise HsplanError(
                f"{held} that could not be timed ({result.message or 'no reason recorded'}); "
                f"plan it again with another seed for another path: {command} --seed ...",
                source=source,
            )
        raise HsplanError(
            f"{held} but no trajectory (it was planned with --no-trajectory, or by an hsplan "
            f"without trajectories); plan it again without --no-trajectory: {command} --seed "
            f"{result.seed} ...",
            source=source,
        )

    def bad(field: str, problem: str) -> ConfigError:
        return ConfigError(f"field 'trajectory.{field}': {problem}", source=source)

    names = trajectory.joint_names
    if names != result.path.joint_names:
        raise bad(
            "joint_names",
            f"{_listed(names)}; the path's (field 'path.joint_names') are "
            f"{_listed(result.path.joint_names)}",
        )
    if not names or len(set(names)) < len(names):
        raise bad("joint_names", f"{_listed(names)}: not one distinct name per entry")
    dof, n = len(names), len(trajectory.time)
    if n < 2:
        held = "no times" if n == 0 else "one time"
        raise bad("time", f"{held}; a trajectory has two at least (the start and the goal)")
    _check_time(bad, trajectory.time, trajectory.duration)
    for field in SAMPLED:
        rows = getattr(trajectory, field)
        if len(rows) != n:
            raise bad(field, f"{len(rows)} rows for {n} times (field 'trajectory.time')")
        for i, row in enumerate(rows):
            if len(row) != dof:
                raise bad(field, f"row {i} has {len(row)} values, not one per entry ({dof})")
        _check_finite(bad, field, rows, names)
    for field in ("velocity_limits", "acceleration_limits"):
        limits = getattr(trajectory, field)
        if len(limits) != dof:
            raise bad(field, f"{len(limits)} values, not one per entry ({dof})")
        for name, limit in zip(names, limits, strict=True):
            if not (math.isfinite(limit) and limit > 0):
                raise bad(field, f"entry {name} is {limit!r}, not a positive number")
    return trajectory


def _check_finite(
    bad: Callable[[str, str], ConfigError], field: str, rows: list[list[float]], names: list[str]
) -> None:
    wrong = np.argwhere(~np.isfinite(np.asarray(rows, dtype=float)))
    if len(wrong):
        i, j = (int(k) for k in wrong[0])
        raise bad(field, f"row {i}, entry {names[j]} is {rows[i][j]!r}, not a finite number")


def _check_time(bad: Callable[[str, str], ConfigError], time: list[float], duration: float) -> None:
    t = np.asarray(time, dtype=float)
    if not np.all(np.isfinite(t)) or t.max() > MAX_DURATION:
        raise bad("time", f"not finite times within {MAX_DURATION:.0f} s")
    if t[0] != 0.0:
        raise bad("time", f"starts at {time[0]!r} s, not 0")
    early = np.flatnonzero(np.diff(t) < MIN_STEP)
    if len(early):
        i = int(early[0]) + 1
        raise bad(
            "time",
            f"not increasing: entry {i} ({time[i]!r} s) is not after entry {i - 1} "
            f"({time[i - 1]!r} s) by 1 ns at least",
        )
    if not (
        math.isfinite(duration) and math.isclose(duration, time[-1], rel_tol=1e-9, abs_tol=1e-9)
    ):
        raise bad("duration", f"{duration!r} s, but field 'trajectory.time' ends at {time[-1]!r} s")


def _listed(names: Sequence[str]) -> str:
    return ", ".join(names) if names else "(none)"


# --- formats ---------------------------------------------------------------------------------


def to_csv(trajectory: Trajectory, *, base_joint: str = BASE_JOINT) -> str:
    """One header row and one row per sample: time [s], positions, velocities, accelerations
    (``base_joint`` is not used: the columns keep the result's entry names)."""
    names = trajectory.joint_names
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(
        ["time", *names, *(f"{n}.velocity" for n in names), *(f"{n}.acceleration" for n in names)]
    )
    for t, q, v, a in zip(
        trajectory.time,
        trajectory.positions,
        trajectory.velocities,
        trajectory.accelerations,
        strict=True,
    ):
        writer.writerow([repr(float(x)) for x in (t, *q, *v, *a)])
    return buffer.getvalue()


def to_json(trajectory: Trajectory, *, base_joint: str = BASE_JOINT) -> str:
    """The trajectory model as JSON, indented (``base_joint`` is not used)."""
    return trajectory.model_dump_json(indent=2) + "\n"


def to_ros(trajectory: Trajectory, *, base_joint: str = BASE_JOINT) -> str:
    """A ``trajectory_msgs/JointTrajectory`` as YAML, the base as MoveIt's planar joint
    ``base_joint`` (see the module docstring)."""
    from hsplan.robot.model import BASE_JOINT_NAMES

    planar = dict(zip(BASE_JOINT_NAMES, ("x", "y", "theta"), strict=True))
    names = [f"{base_joint}/{planar[n]}" if n in planar else n for n in trajectory.joint_names]
    points = [
        {
            "positions": [float(x) for x in q],
            "velocities": [float(x) for x in v],
            "accelerations": [float(x) for x in a],
            "time_from_start": ros_duration(t),
        }
        for t, q, v, a in zip(
            trajectory.time,
            trajectory.positions,
            trajectory.velocities,
            trajectory.accelerations,
            strict=True,
        )
    ]
    document = {"joint_names": names, "points": points}
    return yaml.safe_dump(document, sort_keys=False, default_flow_style=None, allow_unicode=True)


def ros_duration(seconds: float) -> dict[str, int]:
    """``seconds`` [s] (>= 0) as a ROS 1 duration ``{secs, nsecs}``, to the nearest
    nanosecond (``nsecs`` in [0, 1e9))."""
    secs = math.floor(seconds)
    nsecs = round((seconds - secs) * 1e9)  # the fraction is exact: only its scaling rounds
    if nsecs == 1_000_000_000:
        secs, nsecs = secs + 1, 0
    return {"secs": int(secs), "nsecs": int(nsecs)}


class Exporter(Protocol):
    """A format: a checked trajectory (and the name of the base's planar joint) to text."""

    def __call__(self, trajectory: Trajectory, *, base_joint: str = BASE_JOINT) -> str: ...


#: Every export format by name: ``hsplan export --format`` offers these.
FORMATS: dict[str, Exporter] = {"csv": to_csv, "json": to_json, "ros": to_ros}

#: What ``hsplan export`` puts in place of the result file's suffix, per format.
SUFFIXES: dict[str, str] = {"csv": ".csv", "json": ".trajectory.json", "ros": ".ros.yaml"}


def export(trajectory: Trajectory, name: str, *, base_joint: str = BASE_JOINT) -> str:
    """``trajectory`` (checked by :func:`check_trajectory`) as text in the format ``name``."""
    if name not in FORMATS:
        raise UnknownNameError("export format", name, FORMATS)
    return FORMATS[name](trajectory, base_joint=base_joint)
