# A training scenario (not a benchmark): the slow corner of nose_high where the longitudinal
# cunis2018 policy shipped until the twenty-seventh session lost metres where the recovery
# oracle loses few. On the frozen suite its three largest ratios (seeds 36, 29, 44: 7.0, 13.5
# and 3.4 m against 0.0, 3.3 and 0.0 m) start at 24.5-25.8 m/s and 31-44 deg of pitch; on the
# selection set (configs/selection/longitudinal.yaml) its recovered starts above 3 m below 47
# deg of pitch start at 24.1-27.3 m/s (`python benchmarks/failure_states.py RESULTS --all-
# starts`). The nose_high draw narrowed to that corner: 24-27 m/s, pitch 28-46 deg, a pitch-up
# rate of 1.5-5 deg/s; every other range is nose_high's. Drawn alone in training it did not
# lower that policy's nose_high loss; with the alpha shaping term weighted 2 it did
# (agents/pretrained/README.md, twenty-seventh session).
name: nose_high_slow
description: Pitch 28-46 deg nose up at 24-27 m/s, still pitching up (the slow corner of nose_high).
variants: [full, longitudinal]
draw:
  V_mps: [24.0, 27.0]
  theta_deg: [28.0, 46.0]
  alpha_deg: [4.0, 14.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-15.0, 15.0]
  q_dps: [1.5, 5.0]
  eta_deg: [-8.0, 0.0]
  throttle: [0.2, 0.8]
  altitude_m: [900.0, 1100.0]
mild:
  theta_deg: 28.0
  q_dps: 1.5
  phi_deg: 0.0
  beta_deg: 0.0
