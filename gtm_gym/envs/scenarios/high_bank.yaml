# On the 2018 fit this scenario is a race against the 30 s episode: its roll damping is about
# 50 times the wind-tunnel data's, so full aileron rolls the aircraft at 2.7-3.2 deg/s
# (35-45 m/s), and with pro-roll rudder at 9-14 deg/s (30-40 m/s) until the sideslip leaves
# the data's envelope within 3-6 s (the corrected 2019 fit: 188-224 deg/s;
# benchmarks/roll_authority.py). From banks above about 110 deg the shipped 2018 policy runs
# out of time or rolls while diving at idle thrust, losing 80-320 m
# (agents/pretrained/README.md). The draw is kept: it is the same upset on both fits, and the
# gap is the 2018 fit's, which the docs name.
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
