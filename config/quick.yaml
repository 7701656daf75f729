# Quick pipeline (tests/pipeline/test_pipeline.py): `snakemake -c2 --configfile config/quick.yaml`.
# Merged over config/config.yaml. Coarse particles (d0 = 0.025 m) and t_end = 2.8 s, long
# enough for the main crests to pass the 3 m gauge; the 1.7 s snapshot of extract is kept.
multiphase:
  set:
    d0: 0.025
    t_end: 2.8
compare:
  plot:
    t_range_s: [0.0, 2.8]
    marker_size: 4.0
threads:
  multiphase: 1
  single: 1
