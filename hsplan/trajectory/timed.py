"""A result's path timed into its ``trajectory``: the one entry point of this package that
``hsplan plan`` and ``hsplan bench`` call."""

from __future__ import annotations

from time import perf_counter

import numpy as np

from hsplan.planning.result import PlanPath, PlanResult, Trajectory
from hsplan.problem import Problem
from hsplan.trajectory import DEFAULT_RATE
from hsplan.trajectory.timing import (
    DEFAULT_DEVIATION,
    SampleCollision,
    TimingSpace,
    TrajectoryError,
    time_path,
)


def add_trajectory(
    problem: Problem,
    result: PlanResult,
    rate: float = DEFAULT_RATE,
    deviation: float = DEFAULT_DEVIATION,
) -> PlanResult:
    """``result`` with its path timed into ``trajectory`` (sampled at ``rate`` [Hz]), and
    ``counters.time_trajectory``; unchanged without a path. A path that cannot be timed keeps
    no trajectory and says why in ``message``; a simplified path whose motion is found to touch
    an obstacle (:class:`~hsplan.trajectory.timing.SampleCollision`) is replaced by the
    planner's own path, timed instead, and ``message`` says so."""
    if result.path is None:
        return result
    started = perf_counter()
    velocity, acceleration = problem.robot.velocity_limits, problem.robot.acceleration_limits
    space = TimingSpace(
        are_free=problem.checker.are_free,
        weights=problem.weights,
        wraps=problem.wraps,
        resolution=result.verification_resolution or 0.0025,
        velocity=velocity,
        acceleration=acceleration,
        drive=problem.robot.drive.kind,
    )
    update: dict[str, object] = {}
    notes = [result.message] if result.message else []
    try:
        timed = time_path(np.asarray(result.path.waypoints), space, rate, deviation)
    except SampleCollision as error:
        # The motion along the simplified path's own edges touches an obstacle: that path is
        # not safe to hand out. The planner's path (a different one) is tried instead.
        timed = None
        if result.raw_path is not None and result.raw_path != result.path:
            notes.append(f"the simplified path was dropped: {error}")
            update.update(path=result.raw_path, final_cost=result.raw_cost)
            try:
                timed = time_path(np.asarray(result.raw_path.waypoints), space, rate, deviation)
            except TrajectoryError as again:
                notes.append(f"no trajectory: {again}")
        else:  # not simplified (--raw): there is no other path
            notes.append(f"no trajectory: {error}")
    except TrajectoryError as error:
        timed = None
        notes.append(f"no trajectory: {error}")
    if timed is not None:
        path = update.get("path", result.path)
        assert isinstance(path, PlanPath)
        update["trajectory"] = Trajectory(
            joint_names=list(path.joint_names),
            time=timed.time.tolist(),
            positions=timed.positions.tolist(),
            velocities=timed.velocities.tolist(),
            accelerations=timed.accelerations.tolist(),
            velocity_limits=velocity.tolist(),
            acceleration_limits=acceleration.tolist(),
            duration=timed.duration,
        )
        if timed.rate < rate:
            notes.append(
                f"the {timed.duration:.0f} s trajectory is sampled at {timed.rate:.3g} Hz, not "
                f"{rate:g} Hz (at most {len(timed.time)} samples)"
            )
    update["message"] = "; ".join(notes)
    counters = result.counters.model_copy(update={"time_trajectory": perf_counter() - started})
    update["counters"] = counters
    return result.model_copy(update=update)
