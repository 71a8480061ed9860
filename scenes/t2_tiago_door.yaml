name: t2_tiago_door
description: >
  TIAGo through a door: a wall at x = 0 splits the 6 m x 4 m room, with a 0.9 m door at
  y = 0.8 (the tucked TIAGo is 0.71 m across). The robot starts tucked in the left room at
  (-2.2, -1.2) and brings its tool flange 5 cm in front of a box on a 0.75 m table in the far
  corner of the right room. TIAGo's base is differential: it turns in place and drives
  along its heading.
robot: tiago
workspace: {x: [-3.0, 3.0], y: [-2.0, 2.0]}
obstacles:
  # The wall, 0.1 m thick and 2 m high, from y = -2 to 0.35 and from 1.25 to 2.
  - {name: wall_low, type: box, size: [0.1, 2.35, 2.0], position: [0.0, -0.825, 1.0]}
  - {name: wall_high, type: box, size: [0.1, 0.75, 2.0], position: [0.0, 1.625, 1.0]}
  # The door's lintel above 2 m is left out: nothing reaches that high.
  - {name: table_top, type: box, size: [0.5, 0.8, 0.05], position: [2.5, -1.4, 0.725]}
  - {name: table_leg_a, type: box, size: [0.05, 0.05, 0.7], position: [2.3, -1.75, 0.35]}
  - {name: table_leg_b, type: box, size: [0.05, 0.05, 0.7], position: [2.7, -1.75, 0.35]}
  - {name: table_leg_c, type: box, size: [0.05, 0.05, 0.7], position: [2.3, -1.05, 0.35]}
  - {name: table_leg_d, type: box, size: [0.05, 0.05, 0.7], position: [2.7, -1.05, 0.35]}
  - {name: box, type: box, size: [0.06, 0.06, 0.1], position: [2.35, -1.4, 0.8]}
start: {base: [-2.2, -1.2, 0.0], arm: tucked}
goal:
  # The tool flange 5 cm in front of the box (-x side), its x axis along +x.
  position: [2.27, -1.4, 0.82]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
