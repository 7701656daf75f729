# Long-wave celerity: still water h = 0.2 m in a flat box 3 m long; an extra water column
# 0.05 m high and 0.3 m wide stands against the left wall and is released at t = 0. The
# long wave that leaves it (crest a ~ 0.02 m) runs to the right past gauges at 1 m and 2 m;
# the speed of its front at half crest height must match c = sqrt(g (h + a)) with a the
# measured crest height (docs/model.md §9: sqrt(g h) = 1.40 m/s in h = 0.2 m). The hump has
# passed the 2 m gauge by ~1.8 s (Boussinesq reference: 1.73 s); the front reflected from the
# far wall (3 m) is back there only after ~2.5 s, so t_end = 2.1 s sees the whole hump, a
# smoothing window after it, and no reflection.
# Validation: tests/validation/test_long_wave_celerity.py.
name: long_wave
description: water column released at one end of a 3 m flat tank 0.2 m deep; wave speed between two gauges
d0: 0.01
t_end: 2.1
scheme: paper
layout: {type: box, width_m: 3.0, height_m: 0.4}
fluid:
  # the extra column first (an earlier region wins a shared site), then the still water
  - phase: liquid
    rectangle: {x_m: [0.0, 0.3], z_m: [0.0, 0.25]}
  - phase: liquid
    below_level: {level_m: 0.2}
# The still water does not start on the lattice: a lattice start lets the column's push run ahead
# as a lattice mode carrying real water (front 1.23 c); every fluid particle is moved once by a
# seeded uniform +-0.1 d0 (docs/notes/long_wave.md). The test runs seeds 1-2 at
# d0 = 0.005, where the front converges (at this d0 = 0.01 the median front is ~1.04-1.05 c).
start: {jitter_d0: 0.1, seed: 1}
solver: {method: sa_cg}
gauges:
  x_m: [1.0, 2.0]
  origin: left_wall
  # the level the particles' volume gives, which the dilating surface layer of the paper scheme
  # does not lift (with the jittered start the top-edge rule read 5.7-7.2 mm at the 1 m gauge at
  # t = 0.2-0.4 s, where the reference has 1.6 mm); flat floor under both gauges
  rule: volume
output:
  snapshot_times_s: [0.0, 0.7, 1.4, 2.1]
