# The steep, fast corner of nose_low (configs/scenarios/nose_low_steep_fast.yaml: 45-55 m/s,
# pitch -60 to -43 deg) on the corrected fit, seeds 30000-30099 (disjoint from the benchmark,
# the training's validation and the other selection sets): where the longitudinal cunis2019
# policy's nose_low failures are (agents/pretrained/README.md).
#   gtm-eval --policy POLICY --suite configs/selection/longitudinal_cunis2019_steep_nose_low.yaml --no-plots
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2019}
scenarios:
  configs/scenarios/nose_low_steep_fast.yaml: {seed_start: 30000, n_episodes: 100}
