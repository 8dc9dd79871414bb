# What is recoverable (the recovery oracle, benchmarks/results/oracle.md; data in
# benchmarks/results/oracle_longitudinal*/oracle.csv, longitudinal frozen suite, 50 starts):
# on the 2018 fit it found no recovery for 16 of the 50, pitch 47.6 to 59.7 deg (it recovers
# some up to 55.1 deg: `python benchmarks/oracle_summary.py --pitch
# benchmarks/results/oracle_longitudinal`); IPOPT stopped on a non-finite model value (15) or in
# restoration (1), so these are "none found", not evidence that no recovery exists. On the
# corrected 2019 fit it recovers all 50, with no altitude lost.
name: nose_high
description: >
  Pitch 25-60 deg nose up at low speed (FAA/ICAO upset: pitch above 25 deg).
variants: [full, longitudinal]
draw:
  V_mps: [24.0, 34.0]
  theta_deg: [25.0, 60.0]
  alpha_deg: [4.0, 14.0]
  beta_deg: [-3.0, 3.0]
  phi_deg: [-15.0, 15.0]
  q_dps: [0.0, 5.0]
  eta_deg: [-8.0, 0.0]
  throttle: [0.2, 0.8]
  altitude_m: [900.0, 1100.0]
mild:
  theta_deg: 25.0
  q_dps: 0.0
  phi_deg: 0.0
  beta_deg: 0.0
