# expect: gauges.x_m.0 = -2.0 | outside the tank | shoreline
name: landslide
d0: 0.02
t_end: 3.0
layout: {type: sloped_beach, depth_m: 0.2, slope_deg: 10.0, flat_length_m: 5.0, shore_extent_m: 1.5, wall_top_m: 0.6}
fluid:
  - phase: solid
    above_bed: {x_m: [-0.2, 0.0], height_m: 0.5}
  - phase: liquid
    below_level: {level_m: 0.0}
physics:
  liquid: {density_kg_m3: 1000.0}
  solid: {density_kg_m3: 2650.0}
gauges: {x_m: [-2.0, 3.0], origin: shoreline}
output: {snapshot_times_s: [0.0, 1.7, 3.0]}
