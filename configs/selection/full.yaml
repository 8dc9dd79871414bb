# A wider validation set for choosing between trained 6-DoF candidates on the 2018 fit
# (issue 15): the benchmark's scenarios on seeds 20000-20049, disjoint from the frozen benchmark
# (seeds 0-399), from the training's validation (10000+) and from
# benchmarks/robust_validation.py (10010-10109). Choose on this, then report the frozen suite.
#   gtm-eval --policy POLICY --suite configs/selection/full.yaml --no-plots
env_id: GTMStallRecovery-v0
env_kwargs: {}
scenarios:
  mixed: {seed_start: 20000, n_episodes: 50}
  deep_stall: {seed_start: 20000, n_episodes: 50}
  stall: {seed_start: 20000, n_episodes: 50}
  nose_high: {seed_start: 20000, n_episodes: 50}
  nose_low: {seed_start: 20000, n_episodes: 50}
  high_bank: {seed_start: 20000, n_episodes: 50}
  spiral: {seed_start: 20000, n_episodes: 50}
