$schema: "https://json-schema.org/draft/2020-12/schema"
title: pipeline configuration (config/config.yaml, config/quick.yaml)
description: >
  Settings of the landslide-wave pipeline, one section per stage (docs/pipeline.md).
  Unknown keys are rejected at every level.
type: object
additionalProperties: false
required: [multiphase, extract, single, compare, threads]
$defs:
  overrides:
    description: dotted scene keys -> values, passed to the scene as `--set key=value`
    type: object
    propertyNames: {pattern: "^[A-Za-z_][A-Za-z0-9_]*(\\.[A-Za-z0-9_]+)*$"}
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
  compare:
    type: object
    additionalProperties: false
    properties:
      gauges_m:
        description: the two gauges of the figure and tables (travel time from the first to the second)
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [1.0, 3.0]
      crest:
        type: object
        additionalProperties: false
        default: {}
        properties:
          hump_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5}
          prominence_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      findings:
        description: paper values (SPEC section 4) and tolerances of the findings table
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
