# expect: output.snapshot_time_s
name: dam_break
d0: 0.004
t_end: 0.6
scheme: paper
layout: {type: box, width_m: 0.584, height_m: 0.35}
fluid:
  - phase: liquid
    rectangle: {x_m: [0.0, 0.146], z_m: [0.0, 0.292]}
gauges: {x_m: [0.3, 0.5], origin: left_wall}
output: {snapshot_time_s: [0.0, 0.3, 0.6]}
