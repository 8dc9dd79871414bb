# Oracle demonstrations of the longitudinal cunis2018 nose_low scenario (issue 15;
# agents/clone.py, agents/pretrained/README.md): the shipped 2018 policy recovers 29 of the 31
# frozen nose_low starts the oracle recovers. On both misses (seeds 0 and 13) its first action
# is full nose-up elevator (-1.00, -0.98) where the oracle's is -0.41 and -0.35; seed 0 then
# crosses the load-factor limit in 0.3 s, seed 13 eases to 1.5-1.7 g and overspeeds later
# (`python benchmarks/oracle_report.py benchmarks/results/oracle_longitudinal --policy
# agents/pretrained/longitudinal --table nose_low:0`).
# The first second of both actions cloned from these, then 4M PPO steps, the policy shipped since
# the twentieth session recovers all 31 (agents/pretrained/README.md).
# Seeds 40000+, disjoint from every set a policy is judged on (see
# configs/demos/longitudinal_cunis2019.yaml); the load-factor limit 2.4 g as there.
# On this fit about 38 % of nose_low draws are beyond recovery, and IPOPT runs to its cap twice
# (8 s, then 15 s) before the probe settles such a start: 895 s for seed 40001 beside a training. So only the 20
# of these 60 starts the baseline recovers are solved. On the frozen suite the baseline recovers
# every nose_low start the oracle recovers (agents/pretrained/RESULTS.md), and of the first eight
# seeds here the oracle found exactly the baseline's three (40000, 40003, 40004; the stored
# rows of 40001, 40002, 40005-40007, infeasible by the probe, come from that first pass, which
# `--seeds 40001,40002,40005,40006,40007` repeats). All 20 solved starts were found:
#   gtm-eval --policy baseline --suite configs/demos/longitudinal_nose_low.yaml --no-plots
#   gtm-oracle --suite configs/demos/longitudinal_nose_low.yaml \
#     --out benchmarks/results/oracle_longitudinal_nose_low_demos --workers 2 --seeds \
#     40000,40003,40004,40012,40017,40019,40020,40026,40030,40031,40032,40034,40037,40038,40045,40047,40048,40049,40052,40055
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2018, failure: {nz_max: 2.4}}
scenarios:
  nose_low: {seed_start: 40000, n_episodes: 60}
