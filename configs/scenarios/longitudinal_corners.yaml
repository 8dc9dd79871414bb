# A training mixture (not a benchmark), the one the shipped 2018 longitudinal policy's last run
# trained on (twenty-seventh session, agents/pretrained/README.md):
# longitudinal_nose_low_x2.yaml (its earlier runs' mixture) with the high-alpha corner of stall
# (stall_high_alpha_level.yaml) and the slow corner of nose_high (nose_high_slow.yaml) added
# once each: deep_stall, stall, nose_high and the two corners 1/7 each, nose_low 2/7. Paths are
# relative to the repository root.
name: longitudinal_corners
description: deep_stall, stall, nose_high, high-alpha stall, slow nose_high 1/7 each; nose_low 2/7 (training weighting).
variants: [longitudinal]
mixture: [deep_stall, stall, nose_high, nose_low, nose_low, configs/scenarios/stall_high_alpha_level.yaml, configs/scenarios/nose_high_slow.yaml]
