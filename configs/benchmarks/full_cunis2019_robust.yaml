# 6-DoF benchmark on the corrected 2019 fit (aero: cunis2019) under perturbation: moderate
# Dryden turbulence, strong parameter randomisation and moderate sensor noise
# (docs/robustness.md); the same fixed seeds as full_cunis2019.yaml.
env_id: GTMStallRecovery-v0
env_kwargs:
  aero: cunis2019
  turbulence: moderate
  randomize: strong
  sensor_noise: moderate
scenarios:
  mixed: {seed_start: 0, n_episodes: 50}
  deep_stall: {seed_start: 0, n_episodes: 50}
  stall: {seed_start: 0, n_episodes: 50}
  nose_high: {seed_start: 0, n_episodes: 50}
  nose_low: {seed_start: 0, n_episodes: 50}
  high_bank: {seed_start: 0, n_episodes: 50}
  spiral: {seed_start: 0, n_episodes: 50}
