name: p4_shelf_obstacles
description: >
  Problem 4 of the paper: problem 3 (reach into a narrow bookshelf at (2.0, 1.6)) plus
  ground obstacles in the base's way. A row of a crate, a drum and a crate across the
  room at x = 0.2 (y from -0.65 to 1.95, gaps of 0.2 m and 0.3 m, narrower than the base)
  blocks every straight route from the start to the shelf; the base must detour through
  the 1.35 m wide opening at the -y end of the row (y from -2.0 to -0.65).
robot: pr2_right_arm
workspace: {x: [-2.5, 2.5], y: [-2.0, 2.0]}
obstacles:
  # Shelf from REFERENCE.md: boards 0.8 x 0.28 x 0.02, 0.33 m apart, centred at (2.0, 1.6).
  # (Names avoid a trailing "_<digit>": collision reports would cut it off.)
  - {name: shelf_board1, type: box, size: [0.8, 0.28, 0.02], position: [2.0, 1.6, 0.01]}
  - {name: shelf_board2, type: box, size: [0.8, 0.28, 0.02], position: [2.0, 1.6, 0.34]}
  - {name: shelf_board3, type: box, size: [0.8, 0.28, 0.02], position: [2.0, 1.6, 0.67]}
  - {name: shelf_board4, type: box, size: [0.8, 0.28, 0.02], position: [2.0, 1.6, 1.00]}
  - {name: shelf_board5, type: box, size: [0.8, 0.28, 0.02], position: [2.0, 1.6, 1.33]}
  - {name: shelf_side_left, type: box, size: [0.02, 0.28, 1.34], position: [1.59, 1.6, 0.67]}
  - {name: shelf_side_right, type: box, size: [0.02, 0.28, 1.34], position: [2.41, 1.6, 0.67]}
  - {name: shelf_back, type: box, size: [0.84, 0.02, 1.34], position: [2.0, 1.75, 0.67]}
  # Obstacles on the bookshelf: the target bottle on the third board and books beside it.
  - {name: bottle, type: cylinder, radius: 0.03, length: 0.26, position: [2.0, 1.68, 0.81]}
  - {name: books_left, type: box, size: [0.12, 0.2, 0.24], position: [1.72, 1.62, 0.80]}
  - {name: books_right, type: box, size: [0.12, 0.2, 0.24], position: [2.28, 1.62, 0.80]}
  # Ground obstacles (0.5 m high: they block the base, an arm may pass above them).
  - {name: crate_north, type: box, size: [0.6, 0.9, 0.5], position: [0.2, 1.5, 0.25]}
  - {name: drum, type: cylinder, radius: 0.3, length: 0.8, position: [0.2, 0.55, 0.4]}
  - {name: crate_south, type: box, size: [0.6, 0.6, 0.5], position: [0.2, -0.35, 0.25]}
start: {base: [-1.8, -1.0, 0.0], arm: tucked}
goal:
  # REFERENCE.md's grasp position (2.0, 1.6, 0.95), 4 cm under the fourth board.
  # ADJUSTED ORIENTATION: the authors' quaternion (w, x, y, z) = (0.5, -0.5, 0.5, 0.5) points
  # the PR2 tool frame's approach axis (x) straight down, which inside this compartment puts
  # the wrist and forearm through the fourth board (no collision-free IK solution from 300
  # base poses, seeds 0-4; without the shelf it is reachable). Its z axis points +y, into the
  # shelf: the authors' end-effector frame evidently approached along z. We keep its y axis
  # (-1, 0, 0) and make the approach axis (x) point +y, into the shelf: a yaw of +90 deg,
  # quaternion (w, x, y, z) = (0.7071, 0, 0, 0.7071). The position and the shelf are unchanged.
  position: [2.0, 1.6, 0.95]
  orientation: {quaternion: [0.70710678, 0.0, 0.0, 0.70710678]}
predefined_posture: tucked
