# A training mixture (not a benchmark): longitudinal_stall_nose_low_x2.yaml with the steep, fast
# corner of nose_low (nose_low_steep_fast.yaml, where the longitudinal cunis2019 policy crosses
# the load-factor limit) added twice: deep_stall and nose_high 1/8 each, stall and nose_low 1/4
# each, the corner 1/4. Paths are relative to the repository root.
name: longitudinal_steep_nose_low
description: deep_stall, nose_high 1/8; stall, nose_low, steep fast nose_low 1/4 each (training weighting).
variants: [longitudinal]
mixture: [deep_stall, stall, stall, nose_high, nose_low, nose_low, configs/scenarios/nose_low_steep_fast.yaml, configs/scenarios/nose_low_steep_fast.yaml]
