name: p2_table_obstacles
description: >
  Problem 2 of the paper: problem 1 (grasp an object on a table) plus ground obstacles in
  the base's way. A row of two crates and a drum across the room at x = -0.4 blocks every
  straight route from the start to the table (the gaps between them, 0.25 m, are narrower
  than the base); the base must detour through the 1.35 m wide opening at the +y end of
  the row (y from 0.65 to 2.0).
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
  # Ground obstacles (0.5 m high: they block the base, an arm may pass above them).
  - {name: crate_south, type: box, size: [0.6, 0.8, 0.5], position: [-0.4, -1.55, 0.25]}
  - {name: drum, type: cylinder, radius: 0.3, length: 0.8, position: [-0.4, -0.6, 0.4]}
  - {name: crate_north, type: box, size: [0.6, 0.7, 0.5], position: [-0.4, 0.3, 0.25]}
start: {base: [-1.8, -1.0, 0.0], arm: tucked}
goal:
  # Pre-grasp 5 cm in front of the object, gripper horizontal, approach axis +x.
  position: [1.67, 0.0, 0.80]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
