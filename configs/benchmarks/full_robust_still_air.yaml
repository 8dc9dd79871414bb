# The 6-DoF robust suite (full_robust.yaml) in still air: strong parameter randomisation and
# moderate sensor noise, no turbulence, the same fixed seeds (so the same initial conditions
# and drawn aircraft). The recovery oracle solves these starts (gtm-oracle does not model
# turbulence; the noise leaves its open-loop actions' flight unchanged): what is achievable
# on each drawn aircraft, benchmarks/results/oracle.md.
env_id: GTMStallRecovery-v0
env_kwargs:
  randomize: strong
  sensor_noise: moderate
scenarios:
  mixed: {seed_start: 0, n_episodes: 50}
