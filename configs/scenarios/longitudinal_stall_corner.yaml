# A training mixture (not a benchmark): longitudinal_nose_low_x2.yaml (the 2018 longitudinal
# policy's mixture until the twenty-seventh session) with the high-alpha corner of stall
# (stall_high_alpha_level.yaml) added once: deep_stall, stall, nose_high and the corner 1/6
# each, nose_low 1/3. Paths are relative to the repository root.
name: longitudinal_stall_corner
description: deep_stall, stall, nose_high, high-alpha stall 1/6 each; nose_low 1/3 (training weighting).
variants: [longitudinal]
mixture: [deep_stall, stall, nose_high, nose_low, nose_low, configs/scenarios/stall_high_alpha_level.yaml]
