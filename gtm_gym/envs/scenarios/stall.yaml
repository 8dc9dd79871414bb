name: stall
description: >
  Near and just past the stall boundary alpha_0 = 16.1 deg, low speed, nose
  up elevator and low power held.
variants: [full, longitudinal]
draw:
  V_mps: [24.0, 32.0]
  alpha_deg: [13.0, 22.0]
  gamma_deg: [-10.0, 5.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-10.0, 10.0]
  q_dps: [-3.0, 3.0]
  eta_deg: [-12.0, -4.0]
  throttle: [0.0, 0.3]
  altitude_m: [900.0, 1100.0]
mild:
  alpha_deg: 13.0
  gamma_deg: 0.0
  beta_deg: 0.0
  phi_deg: 0.0
  q_dps: 0.0
