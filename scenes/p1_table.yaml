name: p1_table
description: >
  Problem 1 of the paper: grasp an object on a table in the 5 m x 4 m room. The table
  (top 0.6 m x 1.2 m x 0.05 m at 0.7 m, four legs) stands near the far wall at x = 1.9; the
  robot starts tucked at (-1.8, -1.0) with nothing between it and the table, and the gripper
  approaches the standing cylinder horizontally from -x.
robot: pr2_right_arm
workspace: {x: [-2.5, 2.5], y: [-2.0, 2.0]}
obstacles:
  # (Names avoid a trailing "_<digit>": collision reports would cut it off.)
  - {name: table_top, type: box, size: [0.6, 1.2, 0.05], position: [1.9, 0.0, 0.7]}
  - {name: table_leg_a, type: box, size: [0.05, 0.05, 0.675], position: [1.65, -0.55, 0.3375]}
  - {name: table_leg_b, type: box, size: [0.05, 0.05, 0.675], position: [2.15, -0.55, 0.3375]}
  - {name: table_leg_c, type: box, size: [0.05, 0.05, 0.675], position: [1.65, 0.55, 0.3375]}
  - {name: table_leg_d, type: box, size: [0.05, 0.05, 0.675], position: [2.15, 0.55, 0.3375]}
  - {name: object, type: cylinder, radius: 0.03, length: 0.12, position: [1.75, 0.0, 0.785]}
start: {base: [-1.8, -1.0, 0.0], arm: tucked}
goal:
  # Pre-grasp 5 cm in front of the object, gripper horizontal, approach axis +x.
  position: [1.67, 0.0, 0.80]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
