# The 2018 longitudinal frozen nose_low starts with the overspeed limit lowered from 75 to
# 74 m/s: how much speed margin do the starts where the oracle rides 75 m/s leave?
# (agents/pretrained/README.md, twenty-first session). Regenerate:
#   gtm-oracle --suite benchmarks/results/oracle_longitudinal_overspeed74/suite.yaml \
#     --out benchmarks/results/oracle_longitudinal_overspeed74 --seeds 13,0,29 --jit \
#     --max-iter 300 --max-wall 1800
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {failure: {overspeed_mps: 74.0}}
scenarios:
  nose_low: {seed_start: 0, n_episodes: 50}
