# Larger longitudinal suite: 400 episodes per scenario (seeds 0-399, the frozen
# longitudinal.yaml's 50 among them), so that each success rate's 95 % Wilson interval is at
# most +-4.9 points (the frozen 50 give up to +-13.4). An option; the frozen suite stays.
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {}
scenarios:
  deep_stall: {seed_start: 0, n_episodes: 400}
  stall: {seed_start: 0, n_episodes: 400}
  nose_high: {seed_start: 0, n_episodes: 400}
  nose_low: {seed_start: 0, n_episodes: 400}
