# The paper's contact-threshold trade-off (Fahmi et al., Sec. V): the GRF threshold epsilon of
# the contact detection, swept from 0.1 to 0.8 of the static load per leg, on rigid ground and on
# foam (home engine, trot in place, 60 s, three seeds each), for the paper's filter and the
# terrain-aware filter. `./proprio.sh study` runs it into out/study/threshold/ (docs/sweep.md).
name: threshold
datasets:
  - {name: rigid, simulate: {scenario: rigid, engine: home, duration_s: 60, seeds: [1, 2, 3]}}
  - {name: foam, simulate: {scenario: foam, engine: home, duration_s: 60, seeds: [1, 2, 3]}}
estimators: [filter, filter_terrain]
grid:
  "*.contact.epsilon_fraction": [0.1, 0.2, 0.35, 0.5, 0.65, 0.8]
metrics:
  z_drift_m: overall.final_drift_m[2]
  xy_drift_m: overall.xy_drift_m
  ate_m: overall.ate_m
  contact_accuracy: overall.contact_accuracy
  chatter_per_stance: overall.chatter_per_stance
  wall_time_s: run.wall_time_s
pareto: [xy_drift_m, z_drift_m]
