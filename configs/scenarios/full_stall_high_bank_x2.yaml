# A training mixture (not a benchmark): the 6-DoF scenarios with stall and high_bank drawn twice
# as often (a quarter of episodes each), for the 6-DoF policy whose altitude loss there is
# furthest from the recovery oracle's (benchmarks/results/oracle.md). Repeated names weight a
# mixture.
name: full_stall_high_bank_x2
description: deep_stall, nose_high, nose_low and spiral 1/8 each, stall and high_bank 1/4 each (training weighting).
variants: [full]
mixture: [deep_stall, stall, stall, nose_high, nose_low, high_bank, high_bank, spiral]
