name: nose_low
description: >
  Pitch 10-60 deg nose down at high speed (FAA/ICAO upset: pitch below -10 deg).
variants: [full, longitudinal]
draw:
  V_mps: [38.0, 55.0]
  theta_deg: [-60.0, -10.0]
  alpha_deg: [0.0, 5.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-15.0, 15.0]
  q_dps: [-3.0, 0.0]
  eta_deg: [-3.0, 2.0]
  throttle: [0.3, 1.0]
  altitude_m: [900.0, 1100.0]
mild:
  theta_deg: -10.0
  V_mps: 38.0
  phi_deg: 0.0
  beta_deg: 0.0
  q_dps: 0.0
