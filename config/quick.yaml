# Quick pipeline (tests/pipeline/test_pipeline.py): `snakemake -c2 --configfile config/quick.yaml`.
# Merged over config/config.yaml. Coarse particles (d0 = 0.025 m) and t_end = 2.8 s, long
# enough for the main crests to pass the 3 m gauge; the 1.7 s snapshot of extract is kept
# (snapshot times after t_end are rejected, so the scene's list is cut at 2.8 s here).
multiphase:
  set:
    d0: 0.025
    t_end: 2.8
    output.snapshot_times_s: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.7, 2.0, 2.5]
compare:
  plot:
    t_range_s: [0.0, 2.8]
    marker_size: 4.0
threads:
  multiphase: 1
  single: 1
speed_accuracy:
  dam_break:
    grid:
      schemes: [paper, stabilized]
      d0: [0.01, 0.008]
  landslide:
    run:
      set: {t_end: 2.8, output.snapshot_times_s: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.7, 2.0, 2.5]}
    grid:
      schemes: [paper, stabilized]
      d0: [0.04, 0.03]
    points: []
stability:
  alpha_dt: [0.2, 0.8]
  beta: [0.97] # one row of the map per scheme and case
  schemes: [paper, stabilized]
  cases:
    hydrostatic:
      set: {d0: 0.02, t_end: 0.5, gauges.interval_s: 0.02}
    dam_break:
      set: {d0: 0.008, t_end: 0.25}
    landslide: # past the crest at the 1 m gauge
      set: {d0: 0.04, t_end: 1.0, output.snapshot_times_s: [0.0, 0.5, 1.0]}
  hydrostatic:
    measure_last_s: 0.2
animations:
  marker_size: 8.0
  width_px: 960
sensitivity:
  plot:
    t_range_s: [0.0, 2.8]
# the members at the middle convergence point (ensemble.set over multiphase.set)
ensemble:
  members: 3
  set: {d0: 0.03}
  plot:
    t_range_s: [0.0, 2.8]
convergence:
  d0: [0.04, 0.03, 0.025]
  members: 2 # each d0: its run and one perturbed member
# both gauge origins x both column placements, one height, on the main chain (4 readings, 6
# single-phase runs more than the main chain); the crest-to-trough reading is the full config's,
# readings over ensemble members: tests/pipeline/test_ensemble.py
readings:
  heights: [crest]
  members: 0
