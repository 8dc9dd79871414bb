name: spiral
description: >
  Steep descending spiral: high bank, nose low, rolling and yawing into the
  turn with pitch rate, high speed.
variants: [full]
draw:
  V_mps: [38.0, 50.0]
  bank_abs_deg: [50.0, 80.0]
  bank_sign: [-1, 1]
  theta_deg: [-50.0, -25.0]
  alpha_deg: [3.0, 9.0]
  beta_deg: [-4.0, 4.0]
  p_dps: [5.0, 20.0]
  q_dps: [20.0, 50.0]
  r_dps: [10.0, 30.0]
  eta_deg: [-6.0, -2.0]
  xi_deg: [-3.0, 3.0]
  throttle: [0.3, 0.8]
  altitude_m: [900.0, 1100.0]
mild:
  bank_abs_deg: 50.0
  theta_deg: -25.0
  p_dps: 5.0
  q_dps: 20.0
  r_dps: 10.0
