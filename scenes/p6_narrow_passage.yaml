name: p6_narrow_passage
description: >
  Problem 6 of the paper: a narrow passage where the arm must change posture for the base
  to pass. Two long 1.5 m high walls (x from -1.4 to 0.5) divide the room and leave a single
  corridor 0.78 m wide and 1.9 m long along y = 0 between the start and the table of
  problem 1. The predefined posture `side` holds the arm out to the front right, which makes
  the robot at least ~0.85 m wide in every heading: with it the base cannot enter the
  corridor (a decoupled planner fails). With the arm tucked (~0.68 m wide) the base passes,
  heading along the corridor within about +-14 deg.
robot: pr2_right_arm
workspace: {x: [-2.5, 2.5], y: [-2.0, 2.0]}
obstacles:
  # The table and object of problem 1.
  - {name: table_top, type: box, size: [0.6, 1.2, 0.05], position: [1.9, 0.0, 0.7]}
  - {name: table_leg_a, type: box, size: [0.05, 0.05, 0.675], position: [1.65, -0.55, 0.3375]}
  - {name: table_leg_b, type: box, size: [0.05, 0.05, 0.675], position: [2.15, -0.55, 0.3375]}
  - {name: table_leg_c, type: box, size: [0.05, 0.05, 0.675], position: [1.65, 0.55, 0.3375]}
  - {name: table_leg_d, type: box, size: [0.05, 0.05, 0.675], position: [2.15, 0.55, 0.3375]}
  - {name: object, type: cylinder, radius: 0.03, length: 0.12, position: [1.75, 0.0, 0.785]}
  # The corridor walls: from the room's side walls to y = -0.39 and from y = 0.39, too high
  # for the arm to reach over (the arm reaches at most ~1.4 m high). The corridor is long
  # enough (1.9 m) that in `side` the arm cannot stick out of an end to make room while the
  # base is in its middle 0.4 m (more than ~0.75 m from both ends).
  - {name: wall_south, type: box, size: [1.9, 1.61, 1.5], position: [-0.45, -1.195, 0.75]}
  - {name: wall_north, type: box, size: [1.9, 1.61, 1.5], position: [-0.45, 1.195, 0.75]}
start: {base: [-1.8, -1.0, 0.0], arm: tucked}
goal:
  # Pre-grasp 5 cm in front of the object, gripper horizontal, approach axis +x.
  position: [1.67, 0.0, 0.80]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: side
