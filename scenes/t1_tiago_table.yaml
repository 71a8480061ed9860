name: t1_tiago_table
description: >
  Problem 1 for the TIAGo (tiago_no_hand from example-robot-data, config made by
  `hsplan robots init`): the 5 m x 4 m room with a 0.7 m table near the far wall; the robot
  starts tucked at (-1.8, -1.0) and brings its tool flange 8 cm in front of the standing
  cylinder, horizontally from -x. TIAGo's base is differential: it turns in place and
  drives along its heading, and every path and trajectory keeps to that.
robot: tiago
workspace: {x: [-2.5, 2.5], y: [-2.0, 2.0]}
obstacles:
  - {name: table_top, type: box, size: [0.6, 1.2, 0.05], position: [1.9, 0.0, 0.7]}
  - {name: table_leg_a, type: box, size: [0.05, 0.05, 0.675], position: [1.65, -0.55, 0.3375]}
  - {name: table_leg_b, type: box, size: [0.05, 0.05, 0.675], position: [2.15, -0.55, 0.3375]}
  - {name: table_leg_c, type: box, size: [0.05, 0.05, 0.675], position: [1.65, 0.55, 0.3375]}
  - {name: table_leg_d, type: box, size: [0.05, 0.05, 0.675], position: [2.15, 0.55, 0.3375]}
  - {name: object, type: cylinder, radius: 0.03, length: 0.12, position: [1.75, 0.0, 0.785]}
start: {base: [-1.8, -1.0, 0.0], arm: tucked}
goal:
  # The tool flange 8 cm in front of the object, its x axis (along the last link) along +x.
  position: [1.64, 0.0, 0.80]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
