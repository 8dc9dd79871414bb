# A wider validation set for choosing between trained longitudinal cunis2018 candidates (issue
# 15): the benchmark's scenarios and fit on seeds 20000-20099, disjoint from the frozen
# benchmark (seeds 0-399), from the training's validation (10000+) and from
# benchmarks/robust_validation.py (10010-10109). On this fit about 38 % of nose_low draws are
# beyond recovery (the oracle's probe on the frozen suite), so its nose_low success is capped
# well below 100 %. Choose on this, then report the frozen suite.
#   gtm-eval --policy POLICY --suite configs/selection/longitudinal.yaml --no-plots
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2018}
scenarios:
  deep_stall: {seed_start: 20000, n_episodes: 100}
  stall: {seed_start: 20000, n_episodes: 100}
  nose_high: {seed_start: 20000, n_episodes: 100}
  nose_low: {seed_start: 20000, n_episodes: 100}
