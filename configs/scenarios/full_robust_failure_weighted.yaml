# A training mixture (not a benchmark): the 6-DoF scenarios weighted by the robust policy's
# failure rate on the 2018 robust suite (nose_high 3/10, nose_low and high_bank 2/10 each),
# for the robust policy (sixteenth session; not better, agents/pretrained/README.md).
name: full_robust_failure_weighted
description: nose_high 30 %, nose_low and high_bank 20 % each, deep_stall, stall, spiral 10 % each (training weighting).
variants: [full]
mixture: [deep_stall, stall, nose_high, nose_high, nose_high, nose_low, nose_low, high_bank, high_bank, spiral]
