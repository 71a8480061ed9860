# Coupled baseline: LazyPRM* over the full base + arm space, uniform sampling, one goal.
k_rrg: null        # k = ceil(k_rrg log(n + 1)); null = the authors' 1.5 e + e / d
resolution: 0.01   # edge collision-check step in metric units (~1 cm at the end effector)
batch: 32          # samples drawn and collision-checked together
