# The longitudinal cunis2019 frozen nose_low starts with the load-factor limit lowered from 2.5 g
# to 2.4 g: does the steep, fast corner need the limit ridden exactly? (agents/pretrained/README.md,
# seventeenth session). Regenerate:
#   gtm-oracle --suite benchmarks/results/oracle_longitudinal_cunis2019_nz2.4/suite.yaml \
#     --out benchmarks/results/oracle_longitudinal_cunis2019_nz2.4 --seeds 7,23,27,31,47
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2019, failure: {nz_max: 2.4}}
scenarios:
  nose_low: {seed_start: 0, n_episodes: 50}
