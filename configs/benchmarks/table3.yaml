# The paper's Table III: "five random postures as the predefined posture" on problems 1, 4
# and 6. Each posture is the arm of the start and q_pre alike; trial t of a scene uses its
# posture t mod 5, so --trials 5 plans once with each (the paper: 50 tests per problem).
# The postures were drawn by scripts/draw_table3_postures.py --seed 0 (uniform within
# the joint limits, kept if the start is collision-free); redraw them with it, do not edit.
name: table3
description: >
  Table III of Kang, Kim and Yoon (IROS 2019): decoupled, coupled and the harmonious planner
  with one or several goals on problems 1, 4 and 6, each with five random predefined postures.
scenes:
  - p1_table
  - p4_shelf_obstacles
  - p6_narrow_passage
entries:
  - {label: Decoupled, planner: decoupled}
  - {label: Coupled, planner: coupled}
  - {label: Ours + Single, planner: harmonious, set: {goals: single}}
  - {label: Ours + Multi, planner: harmonious, set: {goals: multi}}
trials: 50
time: 100
seed: 0
postures:
  p1_table:
    - [-0.375, -0.006, -3.707, -2.283, 1.968, -0.183, 0.670]
    - [-0.097, 0.520, 0.495, -0.427, -3.124, -0.299, -2.931]
    - [-0.096, -0.186, 0.157, -1.064, -1.258, -1.209, -2.964]
    - [-1.913, 0.764, -0.858, -0.893, -0.731, -0.006, 3.021]
    - [-0.229, 0.725, -0.664, -1.418, -2.293, -0.583, 0.159]
  p4_shelf_obstacles:
    - [-1.355, 0.409, 0.281, -0.153, -0.893, -0.897, -1.119]
    - [-0.502, 0.125, -2.059, -0.255, -1.714, -0.789, -2.614]
    - [-0.544, 0.050, -0.742, -1.858, 2.778, -1.329, -2.479]
    - [-1.041, 0.887, -0.558, -0.158, -2.419, -0.567, 2.686]
    - [0.618, -0.495, 0.159, -0.044, 2.873, -1.782, 2.970]
  p6_narrow_passage:
    - [-2.085, 0.137, -1.878, -0.079, 0.391, -1.552, -1.623]
    - [-0.628, 0.617, 0.087, -1.984, -0.587, -0.189, -2.871]
    - [-1.464, 0.825, 0.536, -2.027, 2.292, -1.969, -0.749]
    - [-1.862, 0.763, -0.541, -1.934, -0.656, -0.188, 0.386]
    - [-2.266, 0.960, 0.698, -0.952, -1.133, -1.701, 1.084]
