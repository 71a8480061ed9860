name: m1_office
description: >
  A map scene: a 30 m x 15 m office floor given as a ROS map_server occupancy map
  (maps/office.yaml, 5 cm cells, drawn by scripts/draw_office_map.py): a 2 m corridor
  east-west through the middle, five offices south and four north of it, 1 m doors, pillars
  along the corridor, an unscanned store room (unknown, so occupied) and ragged scanned wall
  faces. Furniture stands on the map as boxes. The robot starts tucked in the south-west
  office; the target, a cup on a table by the east wall of the north-east office, is 28 m
  away: out of the office, along the corridor, into the last office.
robot: pr2_right_arm
workspace: {x: [-15.0, 15.0], y: [-7.5, 7.5]}
obstacles:
  - {name: floor, type: occupancy_map, file: maps/office.yaml, height: 2.0, unknown: occupied}
  # Desks in the south-west office and along the route.
  - {name: desk_sw, type: box, size: [1.6, 0.8, 0.75], position: [-10.5, -6.5, 0.375]}
  - {name: desk_se, type: box, size: [1.6, 0.8, 0.75], position: [-3.0, -6.5, 0.375]}
  - {name: printer, type: box, size: [0.6, 0.6, 1.0], position: [0.0, -0.65, 0.5]}
  - {name: desk_ne, type: box, size: [0.8, 1.6, 0.75], position: [9.0, 6.2, 0.375]}
  - {name: cabinet_ne, type: box, size: [0.5, 1.2, 1.4], position: [8.0, 2.0, 0.7]}
  # The table by the north-east office's east wall, and the cup on it.
  - {name: table_top, type: box, size: [0.6, 1.2, 0.05], position: [14.0, 4.5, 0.7]}
  - {name: table_leg_a, type: box, size: [0.05, 0.05, 0.675], position: [13.75, 3.95, 0.3375]}
  - {name: table_leg_b, type: box, size: [0.05, 0.05, 0.675], position: [14.25, 3.95, 0.3375]}
  - {name: table_leg_c, type: box, size: [0.05, 0.05, 0.675], position: [13.75, 5.05, 0.3375]}
  - {name: table_leg_d, type: box, size: [0.05, 0.05, 0.675], position: [14.25, 5.05, 0.3375]}
  - {name: cup, type: cylinder, radius: 0.03, length: 0.12, position: [13.85, 4.5, 0.785]}
start: {base: [-13.0, -4.5, 0.0], arm: tucked}
goal:
  # Pre-grasp 5 cm in front of the cup, gripper horizontal, approach axis +x.
  position: [13.77, 4.5, 0.80]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
