# Pipeline settings (docs/pipeline.md; schema: workflow/schemas/config.schema.yaml).
# Each stage's rule carries only its own section as params: an edit reruns just the stages
# that read the edited section and everything downstream of them. Facts of the scenes (gauge
# positions, the dam break's column width, the hydrostatic water depth) are read from the
# scenes, not repeated here.

# stage 1, run_multiphase: the two-phase landslide run
multiphase:
  scene: config/scenes/landslide.yaml
  set: {} # dotted scene overrides passed as `--set key=value`, e.g. {d0: 0.02}

# stage 2, extract: inflow volume V, column height H, width W = V / H (docs/model.md §7.1)
extract:
  time_s: 1.7 # sediment below z = 0 at this snapshot time gives V; its positions the frozen bed
  gauge_m: 1.0 # gauge whose record gives H
  height: crest # crest (highest level above z = 0) or crest_to_trough

# stages 3-4, setup_single and run_single: the single-phase variants flat and bed
single:
  set: {} # dotted overrides of the single-phase scenes (after the solid is removed)
  overlap_d0: auto # water closer than this (x d0) to frozen sediment is removed; auto = PND scan
  overlap_candidates_d0: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
  wall_pnd_ratio: 1.5 # frozen particles with ground PND below this x n0 carry pressure; 1.5 = all (see docs/pipeline.md)
  # placement: still_water # the column's place (docs/model.md §7.4): still_water (shoreline) or still_water_toe

# stage 5, compare: tables, findings, figures
compare: # at the two gauges of the multiphase scene (paper Fig. 5: travel time from the first to the second)
  crest:
    hump_fraction: 0.5 # the main hump: where eta > this x crest around the highest level
    prominence_fraction: 0.05 # a hump peak needs this prominence (x crest)
  findings: # docs/model.md §8: paper values and how close ours must be for "holds"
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
  ensemble: 1 # a member's multiphase run: with -c2 two members run side by side

# target speed_accuracy (docs/studies.md): wall time against error, one cached run per point
# (scheme, d0, rtol). A case's points are the product of its grid plus `points`; its `run`
# subsection is the only params of its run jobs, so adding a point reruns just that point
# and the chart.
speed_accuracy:
  dam_break:
    run:
      scene: config/scenes/dam_break.yaml
      # T = t sqrt(2 g / L) = 2.5 at t = 0.216 s; snapshot times must not pass t_end
      set: {t_end: 0.25, output.snapshot_times_s: [0.0, 0.1, 0.2]}
    grid:
      schemes: [paper, stabilized, enhanced]
      d0: [0.008, 0.006, 0.004, 0.003]
      rtol: [1.0e-8, 1.0e-5]
    points: [] # extra points, e.g. [{scheme: paper, d0: 0.005, rtol: 1.0e-8}]
    # L of Martin & Moyce (Z = x_front / L, T = t sqrt(2 g / L)): the width of the scene's column
    t_range: [0.5, 2.5] # the RMS of dZ is taken over these T
  landslide:
    run:
      scene: config/scenes/landslide.yaml
      set: {} # the scene's t_end = 3 s: the main crests have passed the 3 m gauge
    grid:
      schemes: [paper]
      d0: [0.02, 0.014, 0.01]
      rtol: [1.0e-8]
    # stabilized and enhanced at the same three d0; a failed point (a particle thrown out of the
    # tank) is a row of the table, not a point of the chart (docs/studies.md)
    points:
      - {scheme: stabilized, d0: 0.02, rtol: 1.0e-8}
      - {scheme: stabilized, d0: 0.014, rtol: 1.0e-8}
      - {scheme: stabilized, d0: 0.01, rtol: 1.0e-8}
      - {scheme: enhanced, d0: 0.02, rtol: 1.0e-8}
      - {scheme: enhanced, d0: 0.014, rtol: 1.0e-8}
      - {scheme: enhanced, d0: 0.01, rtol: 1.0e-8}
    # crests at the gauges of the scene (gauges.x_m)
    reference_scheme: paper # errors relative to this scheme's finest run (smallest d0, then rtol)
    crest: {hump_fraction: 0.5, prominence_fraction: 0.05} # mps.analysis.main_crest
  plot:
    dpi: 150

# target stability (docs/studies.md): where each scheme fails, alpha_dt x beta x scheme per case.
# time.dt_max_s is raised from 1 ms (which would hide alpha_dt) so that the Courant number of
# eq. 4 sets dt in the flow; output times (gauges, snapshots) still cap a step at their interval.
# Not higher: at rest v_max = 0 and eq. 4 gives dt = dt_max, so with 0.02 s the first step was
# 10 ms (the gauge interval) and most runs failed in the first steps whatever alpha_dt.
stability:
  alpha_dt: [0.025, 0.05, 0.1, 0.2, 0.4, 0.8] # 0.025 and 0.05: the paper scheme's PND noise grows with the step count
  beta: [0.95, 0.97, 0.99]
  schemes: [paper, stabilized, enhanced]
  dt_max_s: 0.002
  cases:
    hydrostatic:
      scene: config/scenes/hydrostatic.yaml
      set: {gauges.interval_s: 0.02} # so that output times never cut a step below dt_max
      snapshot_interval_s: 0.02
    dam_break:
      scene: config/scenes/dam_break.yaml
      set: {t_end: 0.4} # past the impact on the far wall (t ~ 0.26 s)
      snapshot_interval_s: 0.1 # the scene's snapshots (every 0.1 s) up to t_end
    landslide: # the main chain's scene, where methods fail (spray thrown out of the tank), at a coarse d0
      scene: config/scenes/landslide.yaml
      set: {d0: 0.02}
      beta: [0.97] # alpha_dt x scheme only: the scene's beta
  hydrostatic: # against the still water level of the scene (its liquid region below_level)
    measure_last_s: 1.0 # pressure noise and false surface over the last second
  dam_break: # RMS of dZ (Martin & Moyce, L = the scene's column width) of the runs that reach T = 2.5
    t_range: [0.5, 2.5]
  plot:
    dpi: 150

# target animations (`snakemake -c2 animations`): one video per run from its frames group (every
# output.frame_interval_s of the scene, 0.02 s by default; a store without frames: its snapshots),
# played at `speed`
animations:
  format: auto # mp4 (H.264 through the ffmpeg of imageio-ffmpeg), gif (Pillow), or auto: mp4 if an encoder is installed
  speed: 0.25 # simulated seconds per second of video (the landslide's 3 s last 12 s)
  fps: auto # video frames per second; auto: speed / frame interval, one video frame per stored frame (12.5)
  hold_last_s: 1.0 # the last frame stays this long
  width_px: 1280
  dpi: 100
  marker_size: 1.0
  x_range_m: [-1.2, 4.0]
  z_range_m: [-0.25, 0.45]

# target sensitivity (`snakemake -c2 sensitivity`): the landslide (multiphase section) rerun for
# each sediment density, gauge records together; the paper gives no rho_s. The rho_s of the
# main run (the scene's 2650 unless multiphase.set overrides it) reuses that run.
sensitivity:
  rho_s_kg_m3: [1600, 2000, 2650] # at the gauges of the multiphase scene
  crest: {hump_fraction: 0.5, prominence_fraction: 0.05} # mps.analysis.main_crest
  plot:
    dpi: 150
    t_range_s: [0.0, 3.0]

# target ensemble (`snakemake -c2 ensemble`): `members` runs of the main chain (multiphase,
# extract, flat and bed) that differ only by a seeded perturbation of the initial particles:
# every fluid particle moved once by a uniform offset in [-perturbation_d0, perturbation_d0] d0
# (scene key start.jitter_d0; member k: start.seed = k). The landslide is chaotic at particle
# level, so the spread of the members is the uncertainty of one run. Adding a member runs only
# that member's jobs and the summary.
ensemble:
  members: 8
  perturbation_d0: 1.0e-3 # far below d0: a round-off-sized change of the start
  set: {} # dotted overrides on top of multiphase.set for the members, e.g. {d0: 0.014}
  share: 0.5 # a finding holds over the ensemble when it holds in more than this share of the members
  plot:
    dpi: 150
    t_range_s: [0.0, 3.0]

# target convergence (`snakemake -c2 convergence`): the landslide at every d0 for each scheme,
# through speed_accuracy's landslide run jobs (same paths: a point both targets name runs once);
# each point sampled `members` times (median and 10-90% band per d0); crest height and time at
# the gauges against d0, observed order and Richardson estimate of the medians with its GCI
# error bar (Celik et al. 2008) from the three finest d0 that ran to the end.
convergence:
  d0: [0.02, 0.014, 0.01, 0.007]
  schemes: [paper] # schemes of mps.schemes
  rtol: 1.0e-8 # solver.rtol of the runs (speed_accuracy's landslide grid uses 1.0e-8)
  members: 4 # samples per point: its run and 3 runs started from particles moved as the ensemble's (seeds 1-3)
  crest: {hump_fraction: 0.5, prominence_fraction: 0.05} # mps.analysis.main_crest
  plot:
    dpi: 150

# target readings (`snakemake -c2 readings`, docs/model.md §7.4): the findings of compare under
# every reading of the paper's open words, one extract per (origin, height) and two single-phase
# runs per (origin, height, placement), on each of `members` ensemble members (a chain's own
# reading reuses its stages). Each member costs 14 single-phase runs beyond the ensemble's.
readings:
  members: 4 # ensemble members 0-3 (at most ensemble.members; 0: the unperturbed main chain alone)
  origins: [shoreline, toe] # gauge origin ("斜面端部"): where the gauges and H are measured from
  heights: [crest, crest_to_trough] # wave height ("波高") of H and of the crests the findings compare
  placements: [still_water, still_water_toe] # where the column stands (mps.variants.PLACEMENTS)
