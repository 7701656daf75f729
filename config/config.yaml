# Pipeline settings (docs/pipeline.md; schema: workflow/schemas/config.schema.yaml).
# Each stage's rule carries only its own section (canonical JSON) as params: an edit reruns
# just the stages that read the edited section and everything downstream of them.

# stage 1, run_multiphase: the two-phase landslide run
multiphase:
  scene: config/scenes/landslide.yaml
  set: {} # dotted scene overrides passed as `--set key=value`, e.g. {d0: 0.02}

# stage 2, extract: inflow volume V, column height H, width W = V / H (SPEC section 3)
extract:
  time_s: 1.7 # sediment below z = 0 at this snapshot time gives V; its positions the frozen bed
  gauge_m: 1.0 # gauge whose record gives H
  height: crest # crest (highest level above z = 0) or crest_to_trough

# stages 3-4, setup_single and run_single: the single-phase variants flat and bed
single:
  set: {} # dotted overrides of the single-phase scenes (after the solid is removed)
  overlap_d0: auto # water closer than this (x d0) to frozen sediment is removed; auto = PND scan
  overlap_candidates_d0: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
  wall_pnd_ratio: 0.97 # frozen particles with ground PND below this x n0 carry pressure

# stage 5, compare: tables, findings, figures
compare:
  gauges_m: [1.0, 3.0] # the two gauges of paper Fig. 5 (travel time from the first to the second)
  crest:
    hump_fraction: 0.5 # the main hump: where eta > this x crest around the highest level
    prominence_fraction: 0.05 # a hump peak needs this prominence (x crest)
  findings: # SPEC section 4: paper values and how close ours must be for "holds"
    dip_fraction: 0.1 # two peaks are distinct when the dip between them is >= this x crest
    jet_peak_time_s: 0.85
    time_s: 0.1
    crest_ratio: 0.8
    crest_ratio_abs: 0.1
    travel_multi_s: 0.9
    travel_single_s: 1.4
    travel_abs_s: 0.2
    run_up_time_s: 0.8
    run_up_slightly_abs_m: 0.05
  plot:
    dpi: 150
    snapshot_times_s: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.7]
    x_range_m: [-1.2, 4.0]
    z_range_m: [-0.25, 0.45]
    marker_size: 1.0
    t_range_s: [0.0, 3.0]

# threads per run job (NUMBA_NUM_THREADS); not params, so a change reruns nothing
threads:
  multiphase: 2
  single: 1
