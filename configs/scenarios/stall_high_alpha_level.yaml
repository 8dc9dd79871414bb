# A training scenario (not a benchmark): the corner of stall where the longitudinal cunis2018
# policy shipped until the twenty-seventh session lost metres where the recovery oracle loses
# none. On the selection set (configs/selection/longitudinal.yaml, seeds 20000-20099) its four
# stall starts above 3 m (6.9-19.0 m) all start at more than 20 deg of alpha on a flight path of
# -1.3 to +4.5 deg (of the nine such starts, `python benchmarks/failure_states.py RESULTS
# --all-starts`); the policy pulls the nose further up in its first second, the oracle pushes it
# down (benchmarks/results/oracle.md, "The loss ratio's floor"). The stall draw narrowed to that
# corner: alpha 20-22 deg, flight path -2 to +5 deg; every other range is stall's.
name: stall_high_alpha_level
description: Alpha 20-22 deg on a level or climbing path (the high-alpha corner of stall).
variants: [full, longitudinal]
draw:
  V_mps: [24.0, 32.0]
  alpha_deg: [20.0, 22.0]
  gamma_deg: [-2.0, 5.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-10.0, 10.0]
  q_dps: [-3.0, 3.0]
  eta_deg: [-12.0, -4.0]
  throttle: [0.0, 0.3]
  altitude_m: [900.0, 1100.0]
mild:
  alpha_deg: 20.0
  gamma_deg: 0.0
  beta_deg: 0.0
  phi_deg: 0.0
  q_dps: 0.0
