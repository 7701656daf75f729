$schema: "https://json-schema.org/draft/2020-12/schema"
title: MPS scene
description: >
  One simulation case as data. Lengths in metres, times in seconds; units are in key names
  where a key is not a bare symbol of docs/model.md (d0, t_end). Unknown keys are rejected.
type: object
additionalProperties: false
required: [name, d0, t_end, layout, fluid]
properties:
  name: {type: string, minLength: 1}
  description: {type: string}
  d0:
    description: particle spacing (diameter) of both phases [m]
    type: number
    exclusiveMinimum: 0.0005
    maximum: 0.1
  t_end:
    description: end time of the run [s]
    type: number
    exclusiveMinimum: 0
    maximum: 100
  scheme:
    description: named scheme from mps.schemes (paper = Gotoh et al. as docs/model.md sections 3-4 state it)
    type: string
    default: paper
  scheme_options:
    description: overrides of single choices of the scheme (see mps.schemes.Scheme fields)
    type: object
    default: {}
  layout:
    oneOf:
      - type: object
        additionalProperties: false
        required: [type, width_m, height_m]
        properties:
          type: {const: box}
          width_m: {type: number, exclusiveMinimum: 0}
          height_m: {description: wall height above the floor, type: number, exclusiveMinimum: 0}
      - type: object
        additionalProperties: false
        required: [type]
        properties:
          type: {const: sloped_beach}
          depth_m: {description: still-water depth over the flat bottom, type: number, exclusiveMinimum: 0, default: 0.2}
          slope_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90, default: 10.0}
          flat_length_m: {description: flat bottom from the toe to the far wall, type: number, exclusiveMinimum: 0, default: 5.0}
          shore_extent_m: {description: horizontal extent of the slope landward of the shoreline, type: number, exclusiveMinimum: 0, default: 1.5}
          wall_top_m: {description: z of the top of the landward and far end walls, type: number, exclusiveMinimum: 0, default: 0.6}
  fluid:
    description: fluid regions, filled on the lattice in order (an earlier region wins a shared site)
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [phase]
      properties:
        phase: {enum: [liquid, solid]}
        rectangle:
          type: object
          additionalProperties: false
          required: [x_m, z_m]
          properties:
            x_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
            z_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        below_level:
          description: every wet site below z = level_m (still water)
          type: object
          additionalProperties: false
          required: [level_m]
          properties:
            level_m: {type: number}
        above_bed:
          description: a block standing on the bed, x in x_m, from the bed up to height_m above it
          type: object
          additionalProperties: false
          required: [x_m, height_m]
          properties:
            x_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
            height_m: {type: number, exclusiveMinimum: 0}
      oneOf:
        - required: [rectangle]
        - required: [below_level]
        - required: [above_bed]
  start:
    description: >
      the initial particle set. jitter_d0 > 0 moves every fluid (liquid and solid) particle once,
      before the first step, by a uniform offset in [-jitter_d0, jitter_d0] d0 on each axis drawn
      from numpy's default_rng(seed): a start without lattice order, through which a pressure wave
      cannot run ahead as a lattice mode (docs/notes/long_wave.md). 0 = the lattice.
    type: object
    additionalProperties: false
    default: {}
    properties:
      jitter_d0: {type: number, minimum: 0, maximum: 0.2, default: 0.0}
      seed: {type: integer, minimum: 0, default: 0}
  physics:
    type: object
    additionalProperties: false
    default: {}
    properties:
      gravity_m_s2: {type: number, minimum: 0, maximum: 100, default: 9.81}
      liquid:
        type: object
        additionalProperties: false
        default: {}
        properties:
          density_kg_m3: {type: number, exclusiveMinimum: 0, default: 1000.0}
          kinematic_viscosity_m2_s: {type: number, minimum: 0, maximum: 1.0, default: 1.0e-6}
      solid:
        type: object
        additionalProperties: false
        default: {}
        properties:
          density_kg_m3: {type: number, exclusiveMinimum: 0, default: 2650.0}
  kernel:
    description: interaction radii in units of d0 (docs/model.md section 3.1)
    type: object
    additionalProperties: false
    default: {}
    properties:
      re_pnd: {description: PND, pressure gradient and PPE, type: number, minimum: 1.1, maximum: 5.0, default: 2.1}
      re_lap: {description: viscosity Laplacian and concentration eq. 13, type: number, minimum: 1.1, maximum: 5.0, default: 3.1}
  time:
    type: object
    additionalProperties: false
    default: {}
    properties:
      alpha_dt: {description: Courant number of eq. 4, type: number, exclusiveMinimum: 0, maximum: 2.0, default: 0.1}
      dt_max_s: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-3}
      steps_to_output:
        description: "how a step lands on the next output time (gauge, snapshot, frame, t_end): halve (the eq. 4 step, the last one or two shortened to fit) or even (the time left split into equal steps no longer than the eq. 4 step); mps.model.step_to_output"
        enum: [halve, even]
        default: halve
  free_surface:
    type: object
    additionalProperties: false
    default: {}
    properties:
      beta: {description: surface threshold of eq. 15, type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.97}
  solver:
    type: object
    additionalProperties: false
    default: {}
    properties:
      method: {description: "PPE solver from mps.ppe.SOLVERS", type: string, default: sa_cg}
      rtol: {description: "relative residual |b - A p| / |b|", type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-8}
      max_iterations: {type: integer, minimum: 1, default: 5000}
      amg_reuse_steps: {description: "sa_cg only: consecutive steps that share one AMG hierarchy (1 = rebuilt every step; default 8: every solve still meets rtol on its own matrix, the results move at solver-tolerance level against 1 and depend on the checkpoint times, where the hierarchy is rebuilt)", type: integer, minimum: 1, maximum: 10, default: 8}
      amg_refresh: {description: "sa_cg with amg_reuse_steps > 1: where the free surface (the Dirichlet set) changed since a kept hierarchy was last refreshed, smooth its prolongator rows again there and recompute the coarse rows they reach, level by level, aggregates kept (false: use the kept hierarchy as it is); every solve meets rtol either way", type: boolean, default: true}
  gauges:
    type: object
    additionalProperties: false
    default: {}
    properties:
      x_m: {description: gauge positions measured from origin, type: array, items: {type: number}, default: []}
      origin: {description: "reference point of the layout that x_m is measured from", type: string}
      band_halfwidth_d0: {description: particles with |x - x_gauge| <= this * d0 are sampled, type: number, exclusiveMinimum: 0, maximum: 5, default: 1.0}
      gap_d0: {description: a vertical gap wider than this * d0 ends the connected column, type: number, minimum: 1.0, maximum: 10, default: 2.0}
      rule:
        description: >
          top_edge = upper edge of the top particle of the connected column (docs/model.md section 6.1);
          volume = flat bed + d0^2 * sum of a hat weight of half-width volume_halfwidth_d0 * d0 over
          the fluid particles of the connected column (the level their volume gives; needs a flat
          wall bed under each gauge)
        enum: [top_edge, volume]
        default: top_edge
      volume_halfwidth_d0: {description: half-width of the volume rule's hat weight, in d0, type: integer, minimum: 1, maximum: 10, default: 8}
      interval_s: {type: number, exclusiveMinimum: 0, maximum: 1.0, default: 0.01}
      front_below_z_m:
        description: if set, also record the surge front x_front(time) = max x of fluid particles with z below this
        type: number
  output:
    type: object
    additionalProperties: false
    default: {}
    properties:
      snapshot_times_s: {description: "times of particle snapshots, each in [0, t_end] (a later one is an error)", type: array, items: {type: number, minimum: 0}, default: []}
      progress_interval_s: {description: wall-clock seconds between progress lines on stderr, type: number, minimum: 0, default: 10.0}
      checkpoint_interval_s: {description: "simulated seconds between restart checkpoints (beside the store, STORE.checkpoint/); 0 = none", type: number, minimum: 0, default: 0.5}
      frame_interval_s: {description: "simulated seconds between frames (store group frames: x, z as float32 and kind as int8 of every particle, for videos); output times like snapshots; 0 = none", type: number, minimum: 0, default: 0.02}
  checks:
    description: "blow-up watches (mps.checks); a tripped watch stops the run and the store is not marked complete. Fluid that leaves the open tank is excluded (store group excluded) and counted, not a blow-up: the run stops only past max_lost_fraction"
    type: object
    additionalProperties: false
    default: {}
    properties:
      max_speed_m_s: {description: "bound on v_max; null = 4 sqrt(2 g (z_top - z_bottom)) of the scene", type: [number, "null"], default: null}
      max_pnd_ratio: {description: bound on max n*/n0 over fluid particles, type: number, exclusiveMinimum: 1, default: 2.0}
      headroom_m: {description: fluid may rise this far above the highest wall before it counts as outside the tank (and is excluded), type: number, minimum: 0, default: 1.0}
      max_lost_fraction: {description: "the run stops (cause lost_fraction) once the excluded fluid, liquid and solid together, is more than this fraction of the initial fluid volume; 0 = at the first particle out of the tank", type: number, minimum: 0, maximum: 1, default: 0.001}
