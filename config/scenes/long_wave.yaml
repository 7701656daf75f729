# Long-wave celerity: still water h = 0.2 m in a flat box 3 m long; an extra water column
# 0.05 m high and 0.3 m wide stands against the left wall and is released at t = 0. The
# long wave that leaves it (crest a ~ 0.02-0.03 m) runs to the right; its crest speed between
# the two gauges must match c = sqrt(g (h + a)) with a the measured crest height (SPEC
# section 5: sqrt(g h) = 1.40 m/s in h = 0.2 m). The crest reaches the 2 m gauge at ~1.3 s,
# well before its reflection from the far wall comes back (~2.7 s).
# Validation: tests/validation/test_long_wave_celerity.py.
name: long_wave
description: water column released at one end of a 3 m flat tank 0.2 m deep; crest speed between two gauges
d0: 0.0125
t_end: 1.6
scheme: paper
layout: {type: box, width_m: 3.0, height_m: 0.4}
fluid:
  # the extra column first (an earlier region wins a shared site), then the still water
  - phase: liquid
    rectangle: {x_m: [0.0, 0.3], z_m: [0.0, 0.25]}
  - phase: liquid
    below_level: {level_m: 0.2}
solver: {method: sa_cg}
gauges:
  x_m: [1.0, 2.0]
  origin: left_wall
output:
  snapshot_times_s: [0.0, 0.5, 1.0, 1.5]
