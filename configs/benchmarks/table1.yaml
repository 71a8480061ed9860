# The paper's Table I: the six problems, decoupled / coupled / harmonious single / harmonious
# multi, 50 trials of 100 s each (the paper's setting). Every entry of a scene plans to the
# same goal configuration; `--trials` / `--time` override the counts for a shorter run.
name: table1
description: >
  Table I of Kang, Kim and Yoon (IROS 2019): time-outs, initial-solution time and final cost of
  the decoupled and coupled baselines and the harmonious planner with one or several goal
  configurations, on the paper's six problems.
scenes:
  - p1_table
  - p2_table_obstacles
  - p3_shelf
  - p4_shelf_obstacles
  - p5_bad_posture
  - p6_narrow_passage
entries:
  - {label: Decoupled, planner: decoupled}
  - {label: Coupled, planner: coupled}
  - {label: Ours + Single, planner: harmonious, set: {goals: single}}
  - {label: Ours + Multi, planner: harmonious, set: {goals: multi}}
trials: 50
time: 100
seed: 0
