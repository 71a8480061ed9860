"""From a planned path to a motion a robot can execute: timing and export.

Simplification, which shortens the path every planner hands out, is part of planning
(:mod:`hsplan.planning.simplify`); this package takes the simplified path on. It times it
under the robot's limits (:mod:`~hsplan.trajectory.limits`) along the path's edges joined by
bounded, collision-checked blends (:mod:`~hsplan.trajectory.blend`) with TOPP-RA
(:mod:`~hsplan.trajectory.timing`), samples it at a fixed rate into the result's
``trajectory``, and writes it for a controller (:mod:`~hsplan.trajectory.export`).
"""

from __future__ import annotations

from time import perf_counter

import numpy as np

from hsplan.errors import HsplanError
from hsplan.planning.result import PlanResult, Trajectory
from hsplan.problem import Problem
from hsplan.trajectory.limits import applied_limits
from hsplan.trajectory.timing import DEFAULT_DEVIATION, TimingSpace, TrajectoryError, time_path

#: Default sampling rate of a trajectory [Hz].
DEFAULT_RATE = 100.0


def add_trajectory(
    problem: Problem,
    result: PlanResult,
    rate: float = DEFAULT_RATE,
    deviation: float = DEFAULT_DEVIATION,
) -> PlanResult:
    """``result`` with its path timed into ``trajectory`` (sampled at ``rate`` [Hz]), and
    ``counters.time_trajectory``; unchanged without a path. A path that cannot be timed keeps
    no trajectory and says why in ``message``."""
    if result.path is None:
        return result
    started = perf_counter()
    velocity, acceleration = applied_limits(problem.robot)
    space = TimingSpace(
        are_free=problem.checker.are_free,
        weights=problem.weights,
        wraps=problem.wraps,
        resolution=result.verification_resolution or 0.0025,
        velocity=velocity,
        acceleration=acceleration,
    )
    update: dict[str, object] = {}
    try:
        timed = time_path(np.asarray(result.path.waypoints), space, rate, deviation)
    except TrajectoryError as error:
        note = f"no trajectory: {error}"
        update["message"] = f"{result.message}; {note}" if result.message else note
    else:
        update["trajectory"] = Trajectory(
            joint_names=list(result.path.joint_names),
            time=timed.time.tolist(),
            positions=timed.positions.tolist(),
            velocities=timed.velocities.tolist(),
            accelerations=timed.accelerations.tolist(),
            velocity_limits=velocity.tolist(),
            acceleration_limits=acceleration.tolist(),
            duration=timed.duration,
        )
        if timed.rate < rate:
            note = (
                f"the {timed.duration:.0f} s trajectory is sampled at {timed.rate:.3g} Hz, not "
                f"{rate:g} Hz (at most {len(timed.time)} samples)"
            )
            update["message"] = f"{result.message}; {note}" if result.message else note
    counters = result.counters.model_copy(update={"time_trajectory": perf_counter() - started})
    update["counters"] = counters
    return result.model_copy(update=update)


__all__ = ["DEFAULT_RATE", "HsplanError", "TrajectoryError", "add_trajectory", "applied_limits"]
