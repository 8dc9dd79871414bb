# A training mixture (not a benchmark): the 6-DoF scenarios with high_bank drawn three times and
# spiral twice as often, for the 2018 6-DoF policy, whose failures on the selection set are
# there (high_bank banks of 130-150 deg run out of time: the 2018 fit's roll damping allows a few
# deg/s of roll; spiral overspeeds). Repeated names weight a mixture.
name: full_high_bank_spiral_x3
description: deep_stall, stall, nose_high and nose_low 1/9 each, high_bank 3/9, spiral 2/9 (training weighting).
variants: [full]
mixture: [deep_stall, stall, nose_high, nose_low, high_bank, high_bank, high_bank, spiral, spiral]
