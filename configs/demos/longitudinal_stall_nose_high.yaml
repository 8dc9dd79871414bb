# Oracle demonstrations of the longitudinal cunis2018 stall and nose_high scenarios (issue 15;
# agents/clone.py, agents/pretrained/README.md). With both losses floored at 1 m (the loss
# ratio since the twenty-sixth session) the 2018 policy shipped then lost 1.40x the oracle's
# altitude on stall and 1.34x on nose_high, each from one to three starts: stall seed 34 (its
# first second pulls the nose up from 21 deg of alpha, 19.3 m lost; the oracle pushes to full
# nose-down first and loses nothing) and nose_high seeds 36, 44 and 29 (7.0, 3.4 and 13.5 m
# against 0.0, 0.0 and 3.3 m): `python benchmarks/oracle_summary.py
# benchmarks/results/oracle_longitudinal --policy-results
# runs/results/longitudinal-longitudinal/results.json --largest 3`.
# Seeds 40000+, disjoint from every set a policy is judged on (see
# configs/demos/longitudinal_cunis2019.yaml); the load-factor limit 2.4 g as there.
# Most draws cost both the policy and the oracle under a metre, so only the starts where the
# shipped policy loses more than 3 m are solved (the screen: gtm-eval --policy
# agents/pretrained/longitudinal --suite configs/demos/longitudinal_stall_nose_high.yaml
# --no-plots): 9 stall, 12 nose_high. Solved so far (twenty-sixth session, 7 of the 9 stall
# starts; agents/pretrained/README.md says what cloning them gave):
#   gtm-oracle --suite configs/demos/longitudinal_stall_nose_high.yaml \
#     --out benchmarks/results/oracle_longitudinal_stall_demos --workers 1 --scenarios stall \
#     --seeds 40004,40036,40045,40083,40104,40116,40153,40177,40190
# and, not yet run:
#   gtm-oracle --suite configs/demos/longitudinal_stall_nose_high.yaml \
#     --out benchmarks/results/oracle_longitudinal_nose_high_demos --workers 1 \
#     --scenarios nose_high \
#     --seeds 40032,40037,40048,40061,40083,40085,40093,40100,40148,40153,40177,40196
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs: {aero: cunis2018, failure: {nz_max: 2.4}}
scenarios:
  stall: {seed_start: 40000, n_episodes: 200}
  nose_high: {seed_start: 40000, n_episodes: 200}
