# Parameters of the harmonious planner (the paper's values); --set KEY=VALUE overrides them.
rho_sample: 0.8          # share of samples from the harmonious sampler (Alg. 2)
goals: multi             # multi ("Ours + Multi") or single ("Ours + Single")
rho_goal: 0.01           # multi: share of samples spent on a new goal configuration
max_goals: 50            # multi: most goal configurations
knn: region              # region-specific k-NN (Sec. IV-C), or original
volume_scale: 1.0        # multiplies the hyper-volume of R_m cells (Eq. 1)
regions: null            # a file from `hsplan regions SCENE --out` instead of computing
region_resolution: 0.1   # base grid cell [m]
region_theta_resolution: 0.5235987755982988  # base grid heading cell [rad], 30 degrees
