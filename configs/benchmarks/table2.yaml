# The paper's Table II: the ablation on problem 4 (region-specific vs original k-NN; the R_m
# cells' hyper-volume scaled 0.2x, 1x, 5x), harmonious with one goal, 50 trials of 100 s.
name: table2
description: >
  Table II of Kang, Kim and Yoon (IROS 2019): region-specific k-NN against plain k-NN, and the
  hyper-volume ratio of the manipulation-region cells, on problem 4.
scenes:
  - p4_shelf_obstacles
entries:
  - {label: Original k-NN, planner: harmonious, set: {goals: single, knn: original}}
  - {label: Region-specific k-NN, planner: harmonious, set: {goals: single}}
  - {label: Volume 0.2x, planner: harmonious, set: {goals: single, volume_scale: 0.2}}
  - {label: Volume 5x, planner: harmonious, set: {goals: single, volume_scale: 5.0}}
trials: 50
time: 100
seed: 0
