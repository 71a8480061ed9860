"""From a planned path to a motion a robot can execute: timing and export.

Simplification, which shortens the path every planner hands out, is part of planning
(:mod:`hsplan.planning.simplify`); this package takes the simplified path on. It times it
under the robot's limits (:mod:`hsplan.robot.limits`) along the path's edges joined by
bounded, collision-checked blends (:mod:`~hsplan.trajectory.blend`) with TOPP-RA
(:mod:`~hsplan.trajectory.timing`), samples it at a fixed rate into the result's
``trajectory`` (:func:`hsplan.trajectory.timed.add_trajectory`), and writes it for a
controller (:mod:`~hsplan.trajectory.export`). The package imports nothing itself: TOPP-RA
and the planner load only for the commands that time a path.
"""

#: Default sampling rate of a trajectory [Hz] (here, so that the command line can show it
#: without loading TOPP-RA).
DEFAULT_RATE = 100.0
