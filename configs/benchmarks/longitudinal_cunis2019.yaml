# Longitudinal benchmark on the corrected 2019 fit (aero: cunis2019): a fixed seed list per
# scenario (episode i of a scenario is reset with seeds[i]), the same seeds as
# longitudinal.yaml, so every policy meets the same upsets.
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2019}
scenarios:
  deep_stall: {seed_start: 0, n_episodes: 50}
  stall: {seed_start: 0, n_episodes: 50}
  nose_high: {seed_start: 0, n_episodes: 50}
  nose_low: {seed_start: 0, n_episodes: 50}
