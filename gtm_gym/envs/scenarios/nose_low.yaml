# What is recoverable (the recovery oracle, benchmarks/results/oracle.md; data in
# benchmarks/results/oracle_longitudinal*/oracle.csv, longitudinal frozen suite, 50 starts):
# on the 2018 fit 18 of the 50 are beyond recovery by the oracle's probe (even the least peak
# airspeed is above the overspeed limit): the steep draws, pitch -25.5 to -59.7 deg; every
# start it recovers has pitch -40.3 deg or above (`python benchmarks/oracle_summary.py --pitch
# benchmarks/results/oracle_longitudinal`). On the corrected 2019 fit it recovers all 50. The draw is
# kept (changing it would change every benchmark); a 2018 success rate near 62 % is the ceiling.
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
