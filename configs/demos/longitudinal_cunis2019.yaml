# Oracle demonstrations for behaviour cloning the longitudinal cunis2019 policy's throttle
# (issue 15; agents/clone.py, agents/pretrained/README.md): nose_low and its steep, fast corner
# (configs/scenarios/nose_low_steep_fast.yaml), where the policy held full throttle in the dive
# and the oracle idles. Seeds 40000+, disjoint from the frozen benchmark (0-399), the training's
# validation (10000+), benchmarks/robust_validation.py (10010-10109) and the selection sets
# (20000+, 30000+), so cloning never sees a start it is judged on. The load-factor limit is
# 2.4 g, not the env's 2.5 g: a copy of a flight that rides 2.5 g exactly fails on its first
# imitation error, and the margin costs the oracle 6-10 m on the steepest starts
# (benchmarks/results/oracle_longitudinal_cunis2019_nz2.4).
#   gtm-oracle --suite configs/demos/longitudinal_cunis2019.yaml \
#     --out benchmarks/results/oracle_longitudinal_cunis2019_demos --workers 2
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2019, failure: {nz_max: 2.4}}
scenarios:
  configs/scenarios/nose_low_steep_fast.yaml: {seed_start: 40000, n_episodes: 14}
  nose_low: {seed_start: 40000, n_episodes: 14}
