$schema: "https://json-schema.org/draft/2020-12/schema"
title: pipeline configuration (config/config.yaml, config/quick.yaml)
description: >
  Settings of the landslide-wave pipeline, one section per stage (docs/pipeline.md).
  Unknown keys are rejected at every level.
type: object
additionalProperties: false
required: [multiphase, extract, single, compare, threads, speed_accuracy, stability, animations, sensitivity, ensemble, convergence]
$defs:
  overrides:
    description: dotted scene keys -> values, passed to the scene as `--set key=value`
    type: object
    propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z0-9_]+)*$"}
  scheme: {enum: [paper, stabilized, enhanced]} # mps.schemes.SCHEMES
  run:
    description: the scene of a study case and its dotted overrides (the params of its run jobs)
    type: object
    additionalProperties: false
    required: [scene]
    properties:
      scene: {type: string, minLength: 1}
      set: {$ref: "#/$defs/overrides", default: {}}
  grid:
    description: the points of a case are the product schemes x d0 x rtol (plus its extra points)
    type: object
    additionalProperties: false
    required: [schemes, d0, rtol]
    properties:
      schemes: {type: array, items: {$ref: "#/$defs/scheme"}, minItems: 1, uniqueItems: true}
      d0: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, uniqueItems: true}
      rtol: {description: solver.rtol of the PPE, type: array, items: {type: number, exclusiveMinimum: 0, maximum: 0.1}, minItems: 1, uniqueItems: true}
  points:
    description: extra points of a case, each its own run job
    type: array
    default: []
    items:
      type: object
      additionalProperties: false
      required: [scheme, d0, rtol]
      properties:
        scheme: {$ref: "#/$defs/scheme"}
        d0: {type: number, exclusiveMinimum: 0}
        rtol: {type: number, exclusiveMinimum: 0, maximum: 0.1}
  plot:
    type: object
    additionalProperties: false
    default: {}
    properties:
      dpi: {type: integer, minimum: 50, maximum: 600, default: 150}
  stability_case:
    type: object
    additionalProperties: false
    required: [scene]
    properties:
      scene: {type: string, minLength: 1}
      set: {$ref: "#/$defs/overrides", default: {}}
      snapshot_interval_s: {description: "if set, snapshots every this many seconds (output.snapshot_times_s)", type: number, exclusiveMinimum: 0}
      beta: {description: "this case's surface thresholds (free_surface.beta) in place of stability.beta", type: array, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}, minItems: 1, uniqueItems: true}
  range:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
properties:
  multiphase:
    type: object
    additionalProperties: false
    required: [scene]
    properties:
      scene: {description: scene file of the two-phase run, type: string, minLength: 1}
      set: {$ref: "#/$defs/overrides", default: {}}
  extract:
    type: object
    additionalProperties: false
    properties:
      time_s: {description: snapshot time of V and of the frozen bed, type: number, exclusiveMinimum: 0, default: 1.7}
      gauge_m: {description: gauge (from the origin) whose record gives H, type: number, default: 1.0}
      height: {description: how H is taken from the record, enum: [crest, crest_to_trough], default: crest}
  single:
    type: object
    additionalProperties: false
    properties:
      set: {$ref: "#/$defs/overrides", default: {}}
      overlap_d0:
        description: water particles closer than this x d0 to frozen sediment are removed; auto = the PND scan
        oneOf:
          - {type: number, exclusiveMinimum: 0, maximum: 3}
          - {const: auto}
        default: auto
      overlap_candidates_d0:
        description: distances tried by the PND scan (recorded for both settings)
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 3}
        minItems: 1
        default: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
      wall_pnd_ratio:
        description: frozen particles whose PND over the ground is below this x n0 carry pressure (wall), the rest are dummy
        type: number
        exclusiveMinimum: 0
        maximum: 1.5
        default: 0.97
      placement:
        description: "where the water column stands (docs/model.md §7.4); absent: still_water (no default is written, so the section of the main chain's jobs stays as it was)"
        enum: [still_water, still_water_toe]
  compare:
    description: tables and figures at the two gauges of the multiphase scene (travel time from the first to the second)
    type: object
    additionalProperties: false
    properties:
      crest:
        type: object
        additionalProperties: false
        default: {}
        properties:
          hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
          prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      findings:
        description: paper values (docs/model.md section 8) and tolerances of the findings table
        type: object
        additionalProperties: false
        default: {}
        properties:
          dip_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.1}
          jet_peak_time_s: {type: number, minimum: 0, default: 0.85}
          time_s: {type: number, exclusiveMinimum: 0, default: 0.1}
          crest_ratio: {type: number, exclusiveMinimum: 0, default: 0.8}
          crest_ratio_abs: {type: number, exclusiveMinimum: 0, default: 0.1}
          travel_multi_s: {type: number, exclusiveMinimum: 0, default: 0.9}
          travel_single_s: {type: number, exclusiveMinimum: 0, default: 1.4}
          travel_abs_s: {type: number, exclusiveMinimum: 0, default: 0.2}
          run_up_time_s: {type: number, minimum: 0, default: 0.8}
          run_up_slightly_abs_m: {type: number, exclusiveMinimum: 0, default: 0.05}
      plot:
        type: object
        additionalProperties: false
        default: {}
        properties:
          dpi: {type: integer, minimum: 50, maximum: 600, default: 150}
          snapshot_times_s:
            description: panels of the snapshot figures (times missing from a run are skipped)
            type: array
            items: {type: number, minimum: 0}
            minItems: 1
            default: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.7]
          x_range_m: {$ref: "#/$defs/range", default: [-1.2, 4.0]}
          z_range_m: {$ref: "#/$defs/range", default: [-0.25, 0.45]}
          t_range_s: {$ref: "#/$defs/range", default: [0.0, 3.0]}
          marker_size: {type: number, exclusiveMinimum: 0, default: 1.0}
  threads:
    description: threads of the run jobs (NUMBA_NUM_THREADS); not part of any params
    type: object
    additionalProperties: false
    properties:
      multiphase: {type: integer, minimum: 1, default: 2}
      single: {type: integer, minimum: 1, default: 1}
      ensemble: {description: "the ensemble members' multiphase runs (one thread each: two members run side by side with -c2)", type: integer, minimum: 1, default: 1}
  speed_accuracy:
    description: target speed_accuracy (docs/studies.md) - wall time against error per (scheme, d0, rtol)
    type: object
    additionalProperties: false
    required: [dam_break, landslide]
    properties:
      dam_break:
        description: surge front against Martin & Moyce (1952), RMS of dZ over t_range (mps.studies.surge_front_error)
        type: object
        additionalProperties: false
        required: [run, grid]
        properties:
          run: {$ref: "#/$defs/run"}
          grid: {$ref: "#/$defs/grid"}
          points: {$ref: "#/$defs/points"}
          t_range: {description: "range of T = t sqrt(2 g / L) of the RMS", $ref: "#/$defs/range", default: [0.5, 2.5]}
      landslide:
        description: crest heights and times at the gauges of the scene against the finest run of reference_scheme
        type: object
        additionalProperties: false
        required: [run, grid]
        properties:
          run: {$ref: "#/$defs/run"}
          grid: {$ref: "#/$defs/grid"}
          points: {$ref: "#/$defs/points"}
          reference_scheme: {$ref: "#/$defs/scheme", default: paper}
          crest:
            type: object
            additionalProperties: false
            default: {}
            properties:
              hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
              prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      plot: {$ref: "#/$defs/plot"}
  stability:
    description: target stability (docs/studies.md) - outcome of every alpha_dt x beta x scheme per case
    type: object
    additionalProperties: false
    required: [alpha_dt, beta, schemes, cases]
    properties:
      alpha_dt: {description: Courant numbers (time.alpha_dt), type: array, items: {type: number, exclusiveMinimum: 0, maximum: 2.0}, minItems: 1, uniqueItems: true}
      beta: {description: surface thresholds (free_surface.beta), type: array, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}, minItems: 1, uniqueItems: true}
      schemes: {type: array, items: {$ref: "#/$defs/scheme"}, minItems: 1, uniqueItems: true}
      dt_max_s: {description: "time.dt_max_s of every stability run (the 1 ms default would hide alpha_dt)", type: number, exclusiveMinimum: 0, maximum: 0.1, default: 0.002}
      cases:
        type: object
        additionalProperties: false
        required: [hydrostatic, dam_break]
        properties:
          hydrostatic: {$ref: "#/$defs/stability_case"}
          dam_break: {$ref: "#/$defs/stability_case"}
          landslide: {$ref: "#/$defs/stability_case"}
      hydrostatic:
        description: measures against the still water level of the scene (its liquid region below_level)
        type: object
        additionalProperties: false
        default: {}
        properties:
          measure_last_s: {description: noise and false surface over this last stretch of the run, type: number, exclusiveMinimum: 0, default: 1.0}
      dam_break:
        description: surge front against Martin & Moyce, L = the width of the scene's water column
        type: object
        additionalProperties: false
        default: {}
        properties:
          t_range: {$ref: "#/$defs/range", default: [0.5, 2.5]}
      landslide:
        description: crest height and time at each gauge of the scene (mps.analysis.main_crest)
        type: object
        additionalProperties: false
        default: {}
        properties:
          crest:
            type: object
            additionalProperties: false
            default: {}
            properties:
              hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
              prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      plot: {$ref: "#/$defs/plot"}
  animations:
    description: target animations - one video per run from its frames group (its snapshots if it has none), mps.animation
    type: object
    additionalProperties: false
    properties:
      format: {description: "mp4 (needs imageio-ffmpeg), gif, or auto (mp4 where an encoder is installed)", enum: [auto, mp4, gif], default: auto}
      speed: {description: simulated seconds per second of video, type: number, exclusiveMinimum: 0, maximum: 10, default: 0.25}
      fps:
        description: "video frames per second, or auto: speed / the run's frame interval (one video frame per stored frame, clipped to [1, 60])"
        oneOf: [{const: auto}, {type: number, exclusiveMinimum: 0, maximum: 60}]
        default: auto
      hold_last_s: {description: how long the last frame stays, type: number, minimum: 0, maximum: 30, default: 1.0}
      width_px: {description: "video width in pixels (the height follows the axis ranges at equal aspect)", type: integer, minimum: 320, maximum: 3840, multipleOf: 2, default: 1280}
      dpi: {type: integer, minimum: 50, maximum: 600, default: 100}
      marker_size: {description: particle marker area (points^2), type: number, exclusiveMinimum: 0, default: 1.0}
      x_range_m: {$ref: "#/$defs/range", default: [-1.2, 4.0]}
      z_range_m: {$ref: "#/$defs/range", default: [-0.25, 0.45]}
  sensitivity:
    description: target sensitivity - the landslide rerun for each sediment density, the gauges of its scene together
    type: object
    additionalProperties: false
    required: [rho_s_kg_m3]
    properties:
      rho_s_kg_m3:
        description: sediment densities (physics.solid.density_kg_m3 of the multiphase run)
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        uniqueItems: true
      crest:
        type: object
        additionalProperties: false
        default: {}
        properties:
          hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
          prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      plot:
        type: object
        additionalProperties: false
        default: {}
        properties:
          dpi: {type: integer, minimum: 50, maximum: 600, default: 150}
          t_range_s: {$ref: "#/$defs/range", default: [0.0, 3.0]}
  ensemble:
    description: target ensemble - members of the main chain that differ only by a seeded perturbation of the initial particles (scene key start)
    type: object
    additionalProperties: false
    properties:
      members: {description: "number of members N (member k runs with start.seed = k, k = 0 .. N-1)", type: integer, minimum: 2, maximum: 1000, default: 8}
      perturbation_d0: {description: "start.jitter_d0 of every member: each fluid particle moved once by a uniform offset in [-this, this] d0 (the scene's bound 0.2)", type: number, exclusiveMinimum: 0, maximum: 0.2, default: 1.0e-3}
      set: {$ref: "#/$defs/overrides", default: {}}
      share: {description: "a finding holds over the ensemble when it holds in more than this share of the members (exactly this share: undecided)", type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
      plot:
        type: object
        additionalProperties: false
        default: {}
        properties:
          dpi: {type: integer, minimum: 50, maximum: 600, default: 150}
          t_range_s: {$ref: "#/$defs/range", default: [0.0, 3.0]}
  convergence:
    description: target convergence - the landslide (speed_accuracy.landslide.run) at every d0 per scheme, observed order and Richardson estimate of the crests
    type: object
    additionalProperties: false
    properties:
      d0: {description: "particle spacings, at least 3 (the order needs three)", type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, uniqueItems: true, default: [0.02, 0.014, 0.01, 0.007]}
      schemes: {description: schemes of mps.schemes, type: array, items: {type: string, minLength: 1}, minItems: 1, uniqueItems: true, default: [paper]}
      rtol: {description: solver.rtol of the runs, type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-8}
      members: {description: "samples per point: its run and members - 1 runs started from particles moved by ensemble.perturbation_d0 (seeds 1 .. members - 1); 1 = the point alone", type: integer, minimum: 1, maximum: 64, default: 4}
      crest:
        type: object
        additionalProperties: false
        default: {}
        properties:
          hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
          prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      plot: {$ref: "#/$defs/plot"}
  readings:
    description: target readings - the findings under every reading of gauge origin x wave height x column placement (docs/model.md §7.4)
    type: object
    additionalProperties: false
    default: {}
    properties:
      origins: {description: gauge origins (layout reference points the gauges are recorded from), type: array, items: {type: string, minLength: 1}, minItems: 1, uniqueItems: true, default: [shoreline, toe]}
      heights: {description: wave heights of H and of the compared crests, type: array, items: {enum: [crest, crest_to_trough]}, minItems: 1, uniqueItems: true, default: [crest, crest_to_trough]}
      placements: {description: column placements (mps.variants.PLACEMENTS), type: array, items: {enum: [still_water, still_water_toe]}, minItems: 1, uniqueItems: true, default: [still_water, still_water_toe]}
      members: {description: "ensemble members 0 .. members - 1 the readings are evaluated on (k of N per finding), at most ensemble.members; 0 = the main chain alone", type: integer, minimum: 0, maximum: 64, default: 4}
