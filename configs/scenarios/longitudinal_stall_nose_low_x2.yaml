# A training mixture (not a benchmark): the longitudinal scenarios with stall and nose_low drawn
# twice as often (a third of episodes each), for policies whose altitude loss or success there
# is furthest from the recovery oracle's (benchmarks/results/oracle.md). Repeated names weight a
# mixture.
name: longitudinal_stall_nose_low_x2
description: deep_stall and nose_high 1/6 each, stall and nose_low 1/3 each (training weighting).
variants: [longitudinal]
mixture: [deep_stall, stall, stall, nose_high, nose_low, nose_low]
