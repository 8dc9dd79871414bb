name: deep_stall
description: >
  Settled in the chosen model's own high-angle-of-attack equilibrium with full or
  nearly full nose-up elevator held and idle power: near alpha = 41 deg on
  cunis2018, near 22 deg on cunis2019 (MODEL_NOTES §7, §7b). Small perturbations
  around the equilibrium. The equilibrium is longitudinally stable on both fits;
  on cunis2019 it is laterally unstable in 6-DoF (a real root near +0.7 1/s): the
  aircraft rolls off into a steep spiral within seconds if nothing is done.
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
