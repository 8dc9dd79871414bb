name: mixed
description: An equal mixture of every scenario the variant supports.
variants: [full, longitudinal]
mixture: [deep_stall, stall, nose_high, nose_low, high_bank, spiral]
