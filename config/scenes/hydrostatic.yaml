# Water 0.2 m deep at rest in a box: the lowest liquid row must carry rho g (its depth).
name: hydrostatic
description: still water 0.2 m deep in a 0.4 m wide box, 2 s at rest
d0: 0.01
t_end: 2.0
scheme: paper
layout: {type: box, width_m: 0.4, height_m: 0.3}
fluid:
  - phase: liquid
    below_level: {level_m: 0.2}
gauges:
  x_m: [0.2]
  origin: left_wall
output:
  snapshot_times_s: [0.0, 0.5, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0]
