# Oracle demonstrations of the longitudinal cunis2019 stall scenario (issue 15; agents/clone.py,
# agents/pretrained/README.md): from stall, where the eighteenth session's policy lost 1.59x
# the oracle's altitude, its first action pushed the nose down (elevator +0.56 from frozen
# stall seed 20, which the oracle recovers without loss, holding the nose up through 13-27 deg
# of alpha at full thrust). Its first second of elevator cloned from these, the policy shipped
# since the nineteenth session loses 1.08x (1.27x with both losses floored at 1 m, the
# ratio since the twenty-sixth session; benchmarks/results/oracle.md).
# Seeds 40000+, disjoint from every set a policy is judged on (see
# configs/demos/longitudinal_cunis2019.yaml); the load-factor limit 2.4 g as there.
#   gtm-oracle --suite configs/demos/longitudinal_cunis2019_stall.yaml \
#     --out benchmarks/results/oracle_longitudinal_cunis2019_stall_demos --workers 1
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2019, failure: {nz_max: 2.4}}
scenarios:
  stall: {seed_start: 40000, n_episodes: 14}
