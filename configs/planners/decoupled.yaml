# Decoupled baseline: the base alone (arm at q_pre), then the arm alone (base at the goal base).
budget_ratio: [1.5, 8.5]   # budget split base : arm (the paper's best); a tuck stage takes half the arm's
retries: 1                 # other goal base poses tried when the arm stage finds nothing in 1/(1+retries) of its share
resolution: 0.01           # edge collision-check step in metric units, as for every planner
batch: 32                  # samples drawn and collision-checked together
