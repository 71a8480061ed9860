name: t3_tiago_doorway
description: >
  TIAGo around a corner and through a doorway (made for the differential-drive issue and
  not used to tune anything): a wall at y = 0 splits the 5 m x 5 m floor, with a 0.85 m
  doorway at x = -1.2 (the tucked TIAGo is 0.71 m across). The robot starts tucked in the
  lower room at (1.6, -1.6) facing +x, away from the doorway, and
  brings its tool flange 7 cm in front of a bottle on a 0.7 m side table against the upper
  room's far wall, approaching along +y. A differential base must turn towards the doorway,
  drive through it and turn again.
robot: tiago
workspace: {x: [-2.5, 2.5], y: [-2.5, 2.5]}
obstacles:
  # The wall, 0.1 m thick and 2 m high, from x = -2.5 to -1.625 and from -0.775 to 2.5.
  - {name: wall_west, type: box, size: [0.875, 0.1, 2.0], position: [-2.0625, 0.0, 1.0]}
  - {name: wall_east, type: box, size: [3.275, 0.1, 2.0], position: [0.8625, 0.0, 1.0]}
  # A cabinet beside the doorway in the lower room and a side table in the upper one.
  - {name: cabinet, type: box, size: [0.6, 0.4, 0.9], position: [-0.3, -0.25, 0.45]}
  - {name: side_top, type: box, size: [0.8, 0.4, 0.04], position: [1.6, 2.25, 0.68]}
  - {name: side_leg_a, type: box, size: [0.04, 0.04, 0.66], position: [1.22, 2.07, 0.33]}
  - {name: side_leg_b, type: box, size: [0.04, 0.04, 0.66], position: [1.98, 2.07, 0.33]}
  - {name: side_leg_c, type: box, size: [0.04, 0.04, 0.66], position: [1.22, 2.43, 0.33]}
  - {name: side_leg_d, type: box, size: [0.04, 0.04, 0.66], position: [1.98, 2.43, 0.33]}
  - {name: bottle, type: cylinder, radius: 0.035, length: 0.2, position: [1.6, 2.2, 0.8]}
start: {base: [1.6, -1.6, 0.0], arm: tucked}
goal:
  # The tool flange 7 cm in front of the bottle (-y side), its x axis along +y.
  position: [1.6, 2.095, 0.82]
  orientation: {rpy: [0.0, 0.0, 1.5707963]}
predefined_posture: tucked
