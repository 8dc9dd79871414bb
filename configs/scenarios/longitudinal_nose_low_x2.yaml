# A training mixture (not a benchmark): the longitudinal scenarios with nose_low drawn twice as
# often (40 % of episodes), for policies that recover fewer of its starts than the recovery
# oracle (benchmarks/results/oracle.md). Repeated names weight a mixture.
name: longitudinal_nose_low_x2
description: deep_stall, stall and nose_high 20 % each, nose_low 40 % (training weighting).
variants: [longitudinal]
mixture: [deep_stall, stall, nose_high, nose_low, nose_low]
