name: l2_house
description: >
  A large scene: a 20 m x 16 m single-storey house of nine rooms and a corridor, all joined
  by 0.9 m doors, for planning over long distances through many doors. The robot starts
  tucked in the living room at the south-west; the target, a cup on the kitchen counter, is
  at the north-east corner, at the far end of the only route: living room -> corridor
  (10 m, 1.5 m wide, east-west through the middle) -> dining room at its east end -> kitchen.
  Bathroom, guest and children's bedrooms open south off the corridor, the main bedroom and
  an office north; a study opens off the living room. Walls are 2 m high, out of the arm's
  reach, so the tucked robot (~0.68 m wide) must head through the doors.
robot: pr2_right_arm
workspace: {x: [-10.0, 10.0], y: [-8.0, 8.0]}
obstacles:
  # (Names avoid a trailing "_<digit>": collision reports would cut it off.)
  # Exterior walls, 0.1 m thick and 2 m high, just outside the workspace (the base centre is
  # bounded by the workspace; the walls keep the arm inside too).
  - {name: wall_west, type: box, size: [0.1, 16.2, 2.0], position: [-10.05, 0.0, 1.0]}
  - {name: wall_east, type: box, size: [0.1, 16.2, 2.0], position: [10.05, 0.0, 1.0]}
  - {name: wall_south, type: box, size: [20.0, 0.1, 2.0], position: [0.0, -8.05, 1.0]}
  - {name: wall_north, type: box, size: [20.0, 0.1, 2.0], position: [0.0, 8.05, 1.0]}
  # Interior walls, 0.1 m thick, 2 m high, centred on the room boundaries. Each door is a
  # 0.9 m gap between two wall segments.
  # x = -5, the west end of the corridor: living room <-> corridor door at y = 0 (gap
  # y -0.45..0.45).
  - {name: wall_west_end_south, type: box, size: [0.1, 7.55, 2.0], position: [-5.0, -4.225, 1.0]}
  - {name: wall_west_end_north, type: box, size: [0.1, 7.55, 2.0], position: [-5.0, 4.225, 1.0]}
  # y = 1.5 between the living room and the study; door at x = -7.5.
  - {name: wall_study_west, type: box, size: [2.05, 0.1, 2.0], position: [-8.975, 1.5, 1.0]}
  - {name: wall_study_east, type: box, size: [2.0, 0.1, 2.0], position: [-6.05, 1.5, 1.0]}
  # y = -0.75, the corridor's south side: doors to the bathroom (x = -3.5), the guest
  # bedroom (x = -0.25) and the children's bedroom (x = 3.25).
  - {name: wall_corridor_south_a, type: box, size: [1.0, 0.1, 2.0], position: [-4.45, -0.75, 1.0]}
  - {name: wall_corridor_south_b, type: box, size: [2.35, 0.1, 2.0], position: [-1.875, -0.75, 1.0]}
  - {name: wall_corridor_south_c, type: box, size: [2.6, 0.1, 2.0], position: [1.5, -0.75, 1.0]}
  - {name: wall_corridor_south_d, type: box, size: [1.25, 0.1, 2.0], position: [4.325, -0.75, 1.0]}
  # y = 0.75, the corridor's north side: doors to the main bedroom (x = -2.5) and the
  # office (x = 2.5).
  - {name: wall_corridor_north_a, type: box, size: [2.0, 0.1, 2.0], position: [-3.95, 0.75, 1.0]}
  - {name: wall_corridor_north_b, type: box, size: [4.1, 0.1, 2.0], position: [0.0, 0.75, 1.0]}
  - {name: wall_corridor_north_c, type: box, size: [2.0, 0.1, 2.0], position: [3.95, 0.75, 1.0]}
  # Partitions between the rooms along the corridor (no doors).
  - {name: wall_bathroom_guest, type: box, size: [0.1, 7.2, 2.0], position: [-2.0, -4.4, 1.0]}
  - {name: wall_guest_children, type: box, size: [0.1, 7.2, 2.0], position: [1.5, -4.4, 1.0]}
  - {name: wall_bedroom_office, type: box, size: [0.1, 7.2, 2.0], position: [0.0, 4.4, 1.0]}
  # x = 5, the east end of the corridor: corridor <-> dining room door at y = 0.
  - {name: wall_east_end_south, type: box, size: [0.1, 7.55, 2.0], position: [5.0, -4.225, 1.0]}
  - {name: wall_east_end_north, type: box, size: [0.1, 7.55, 2.0], position: [5.0, 4.225, 1.0]}
  # y = 1.5 between the dining room and the kitchen; door at x = 7.5.
  - {name: wall_kitchen_west, type: box, size: [2.0, 0.1, 2.0], position: [6.05, 1.5, 1.0]}
  - {name: wall_kitchen_east, type: box, size: [2.05, 0.1, 2.0], position: [8.975, 1.5, 1.0]}
  # Living room (x -10..-5, y -8..1.5): sofa on the west wall, coffee table, TV stand on the
  # corridor wall, armchair, bookcase on the south wall. The start is south of the coffee table.
  - {name: sofa, type: box, size: [0.9, 2.2, 0.8], position: [-9.5, -3.0, 0.4]}
  - {name: coffee_table, type: cylinder, radius: 0.4, length: 0.45, position: [-8.3, -3.0, 0.225]}
  - {name: tv_stand, type: box, size: [0.45, 1.6, 0.55], position: [-5.3, -3.0, 0.275]}
  - {name: armchair, type: box, size: [0.8, 0.8, 0.8], position: [-9.4, -0.6, 0.4]}
  - {name: bookcase, type: box, size: [1.6, 0.35, 1.8], position: [-7.5, -7.8, 0.9]}
  # Study (x -10..-5, y 1.5..8): desk and chair on the north wall, shelf on the west wall.
  - {name: study_desk, type: box, size: [1.4, 0.7, 0.75], position: [-8.0, 7.5, 0.375]}
  - {name: study_chair, type: cylinder, radius: 0.3, length: 1.0, position: [-8.0, 6.75, 0.5]}
  - {name: study_shelf, type: box, size: [0.35, 2.0, 1.9], position: [-9.8, 4.5, 0.95]}
  # Bathroom (x -5..-2, y -8..-0.75): bathtub, toilet, washbasin.
  - {name: bathtub, type: box, size: [0.75, 1.7, 0.55], position: [-2.45, -7.1, 0.275]}
  - {name: toilet, type: cylinder, radius: 0.2, length: 0.45, position: [-4.7, -7.6, 0.225]}
  - {name: washbasin, type: box, size: [0.4, 0.5, 0.85], position: [-4.75, -3.0, 0.425]}
  # Guest bedroom (x -2..1.5, y -8..-0.75): bed, wardrobe.
  - {name: guest_bed, type: box, size: [1.6, 2.0, 0.55], position: [-0.25, -6.9, 0.275]}
  - {name: guest_wardrobe, type: box, size: [0.6, 1.4, 1.9], position: [1.15, -3.0, 0.95]}
  # Children's bedroom (x 1.5..5, y -8..-0.75): bed, desk, toy box.
  - {name: children_bed, type: box, size: [0.9, 1.9, 0.5], position: [4.5, -6.9, 0.25]}
  - {name: children_desk, type: box, size: [1.2, 0.6, 0.7], position: [2.4, -7.6, 0.35]}
  - {name: toy_box, type: box, size: [0.8, 0.5, 0.5], position: [2.2, -2.0, 0.25]}
  # Main bedroom (x -5..0, y 0.75..8): bed and nightstands on the north wall, wardrobe,
  # dresser.
  - {name: main_bed, type: box, size: [1.8, 2.1, 0.55], position: [-2.5, 6.9, 0.275]}
  - {name: nightstand_west, type: box, size: [0.45, 0.4, 0.55], position: [-3.75, 7.7, 0.275]}
  - {name: nightstand_east, type: box, size: [0.45, 0.4, 0.55], position: [-1.25, 7.7, 0.275]}
  - {name: main_wardrobe, type: box, size: [0.6, 2.0, 1.9], position: [-4.65, 3.5, 0.95]}
  - {name: dresser, type: box, size: [1.0, 0.5, 0.9], position: [-0.6, 3.0, 0.45]}
  # Office (x 0..5, y 0.75..8): desk and chair on the north wall, filing cabinet.
  - {name: office_desk, type: box, size: [1.6, 0.8, 0.75], position: [2.5, 7.45, 0.375]}
  - {name: office_chair, type: cylinder, radius: 0.3, length: 1.0, position: [2.5, 6.6, 0.5]}
  - {name: filing_cabinet, type: box, size: [0.5, 0.6, 1.3], position: [4.65, 4.0, 0.65]}
  # Dining room (x 5..10, y -8..1.5): table, sideboard, display cabinet, all south of the
  # route from the corridor door to the kitchen door.
  - {name: dining_table, type: box, size: [1.0, 2.0, 0.75], position: [7.5, -4.5, 0.375]}
  - {name: sideboard, type: box, size: [0.45, 1.6, 0.9], position: [9.7, -4.5, 0.45]}
  - {name: display_cabinet, type: box, size: [1.2, 0.45, 1.9], position: [7.5, -7.7, 0.95]}
  # Kitchen (x 5..10, y 1.5..8): a 0.9 m high counter along the east wall (front face at
  # x = 9.4), island, fridge and pantry shelf on the north wall, and the target cup on the
  # counter, 0.15 m behind its front edge (as problem 1's object on its table).
  - {name: counter, type: box, size: [0.6, 3.6, 0.9], position: [9.7, 5.9, 0.45]}
  - {name: kitchen_island, type: box, size: [1.6, 0.9, 0.9], position: [7.0, 5.0, 0.45]}
  - {name: fridge, type: box, size: [0.7, 0.7, 1.8], position: [5.45, 7.55, 0.9]}
  - {name: pantry_shelf, type: box, size: [1.8, 0.35, 1.9], position: [7.5, 7.8, 0.95]}
  - {name: cup, type: cylinder, radius: 0.03, length: 0.12, position: [9.55, 6.5, 0.96]}
start: {base: [-7.5, -5.5, 0.0], arm: tucked}
goal:
  # Pre-grasp 5 cm in front of the cup (x 9.55), gripper horizontal, approach axis +x:
  # problem 1's grasp geometry on the counter.
  position: [9.47, 6.5, 0.975]
  orientation: {rpy: [0.0, 0.0, 0.0]}
predefined_posture: tucked
