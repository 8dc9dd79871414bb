# 6-DoF benchmark: the mixture and each scenario, fixed seeds.
env_id: GTMStallRecovery-v0
env_kwargs: {}
scenarios:
  mixed: {seed_start: 0, n_episodes: 50}
  deep_stall: {seed_start: 0, n_episodes: 50}
  stall: {seed_start: 0, n_episodes: 50}
  nose_high: {seed_start: 0, n_episodes: 50}
  nose_low: {seed_start: 0, n_episodes: 50}
  high_bank: {seed_start: 0, n_episodes: 50}
  spiral: {seed_start: 0, n_episodes: 50}
