name: high_bank
description: >
  Bank 45-180 deg either way, inverted included (FAA/ICAO upset: bank beyond
  45 deg), moderate speed, nose near the horizon.
variants: [full]
draw:
  V_mps: [30.0, 45.0]
  bank_abs_deg: [45.0, 180.0]
  bank_sign: [-1, 1]
  theta_deg: [-15.0, 10.0]
  alpha_deg: [2.0, 10.0]
  beta_deg: [-5.0, 5.0]
  p_dps: [-10.0, 10.0]
  eta_deg: [-5.0, 0.0]
  throttle: [0.2, 0.6]
  altitude_m: [900.0, 1100.0]
mild:
  bank_abs_deg: 45.0
  beta_deg: 0.0
  p_dps: 0.0
