# Oracle demonstrations for behaviour cloning the 6-DoF cunis2019 policy's lateral controls
# (issue 15; agents/clone.py, agents/pretrained/README.md): stall and high_bank, the two
# scenarios furthest from the oracle, where the policy's aileron mean lies past a bound the
# oracle is not at on 20.8 % of the oracle's states (`python -m agents.clone
# agents/pretrained/full_cunis2019 --demos benchmarks/results/oracle_full_cunis2019_30 --report`).
# Seeds 40000+, disjoint from the frozen benchmark (0-399), the training's validation (10000+),
# benchmarks/robust_validation.py (10010-10109) and the selection set (20000+), so cloning never
# sees a start it is judged on. The load-factor limit is 2.4 g, not the env's 2.5 g, so a copy
# has a margin (configs/demos/longitudinal_cunis2019.yaml says why). The nineteenth session
# stopped the solve after 12 starts (3-20 min each while trainings shared the cores); raise
# n_episodes and rerun the command to add more: it keeps the starts already solved.
#   gtm-oracle --suite configs/demos/full_cunis2019.yaml \
#     --out benchmarks/results/oracle_full_cunis2019_demos --workers 2 \
#     --max-iter 300 --max-wall 1200 --mu-init 1e-4 --bound-push 1e-8
env_id: GTMStallRecovery-v0
env_kwargs: {aero: cunis2019, failure: {nz_max: 2.4}}
scenarios:
  stall: {seed_start: 40000, n_episodes: 7}
  high_bank: {seed_start: 40000, n_episodes: 5}
