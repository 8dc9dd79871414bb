name: deep_stall
description: >
  Settled in the model's stable high-angle-of-attack equilibrium with full or
  nearly full nose-up elevator held and idle power (the 2018 fit has it near
  alpha = 40 deg; MODEL_NOTES §7). Small perturbations around the equilibrium.
variants: [full, longitudinal]
equilibrium:
  eta_deg: [-30.0, -22.0]
  throttle: 0.0
draw:
  perturb_alpha_deg: [-2.0, 2.0]
  perturb_V_mps: [-1.0, 1.0]
  phi_deg: [-5.0, 5.0]
  beta_deg: [-2.0, 2.0]
  altitude_m: [900.0, 1100.0]
mild:
  perturb_alpha_deg: 0.0
  perturb_V_mps: 0.0
  phi_deg: 0.0
  beta_deg: 0.0
