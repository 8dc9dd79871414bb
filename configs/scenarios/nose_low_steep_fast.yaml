# A training scenario (not a benchmark): the corner of nose_low where the shipped longitudinal
# cunis2019 policy fails. On the selection set (configs/selection/longitudinal_cunis2019.yaml,
# seeds 20000-20099) its 13 nose_low failures all start faster than 45 m/s on a flight path
# steeper than -43 deg, and all cross 2.5 g in the first 0.3 s, where the recovery oracle rides
# 2.50 g for seconds. The nose_low draw narrowed to that corner: airspeed 45-55 m/s, pitch -60
# to -43 deg; every other range is nose_low's.
name: nose_low_steep_fast
description: Pitch 43-60 deg nose down at 45-55 m/s (the steep, fast corner of nose_low).
variants: [full, longitudinal]
draw:
  V_mps: [45.0, 55.0]
  theta_deg: [-60.0, -43.0]
  alpha_deg: [0.0, 5.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-15.0, 15.0]
  q_dps: [-3.0, 0.0]
  eta_deg: [-3.0, 2.0]
  throttle: [0.3, 1.0]
  altitude_m: [900.0, 1100.0]
mild:
  theta_deg: -43.0
  V_mps: 45.0
  phi_deg: 0.0
  beta_deg: 0.0
  q_dps: 0.0
