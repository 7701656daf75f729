# Dam break of Koshizuka & Oka (1996): a water column L = 0.146 m wide and 2L high collapses
# in a tank 4L wide. Validation: surge front x_front / L against T = t sqrt(2 g / L), compared
# with Martin & Moyce (1952) in reference/martin_moyce_1952_n2.csv.
name: dam_break
description: Koshizuka & Oka (1996) dam break, L = 0.146 m, column 2L high, tank 4L wide
d0: 0.004
t_end: 0.6
scheme: paper
layout: {type: box, width_m: 0.584, height_m: 0.35}
# After the surge hits the far wall (t ~ 0.2 s) its run-up leaves the 0.35 m wall top as a thin
# jet (v_max 5.8 m/s at t = 0.27 s) that flies up to 1.41 m above the floor by t = 0.6 s
# (measured at d0 = 0.004): ballistic water, not a blow-up, so the tank counts 2 m above its
# walls as inside (checks.headroom_m; with the default 1 m the run stopped at t = 0.577 s).
checks: {headroom_m: 2.0}
fluid:
  - phase: liquid
    rectangle: {x_m: [0.0, 0.146], z_m: [0.0, 0.292]}
gauges:
  x_m: [0.3, 0.5]
  origin: left_wall
  front_below_z_m: 0.01
output:
  snapshot_times_s: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
