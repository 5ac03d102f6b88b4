$schema: "https://json-schema.org/draft/2020-12/schema"
title: bcm workflow configuration (see config/config.yaml for the meaning of every key)
type: object
additionalProperties: false
required: [d, pole, crush, stats, fig1, fig4, fig5, fig6, fig7, fig8, fig9, readings, accuracy, benchmarks]
$defs:
  pos: {type: number, exclusiveMinimum: 0}
  lam: {type: number, minimum: 0, exclusiveMaximum: 0.83}
  seed: {type: integer, minimum: 0}
  samples: {type: integer, minimum: 1}
  nv: {type: integer, minimum: 2}
  lamlist:
    type: array
    minItems: 1
    uniqueItems: true
    items: {$ref: "#/$defs/lam"}
  reading:
    type: object
    additionalProperties: false
    properties:
      bond_law: {enum: [side-plastic, side-brittle, point, point-plastic, lmgc90]}
      pole: {enum: [flat, vertex]}
      platen_friction: {type: number, minimum: 0}
      regime: {type: string}
  reading_set:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed, samples, mu_s]
    properties:
      n_v: {oneOf: [{$ref: "#/$defs/nv"}, {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/nv"}}]}
      lam: {oneOf: [{$ref: "#/$defs/lam"}, {$ref: "#/$defs/lamlist"}]}
      seed: {$ref: "#/$defs/seed"}
      samples: {$ref: "#/$defs/samples"}
      mu_s: {oneOf: [{type: number, minimum: 0}, {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0}}]}
  acc_disk:
    type: object
    additionalProperties: false
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {type: number, minimum: 0, exclusiveMaximum: 1}
      seed: {$ref: "#/$defs/seed"}
  acc_disks: {type: array, minItems: 1, items: {$ref: "#/$defs/acc_disk"}}
  acc_case:
    type: object
    additionalProperties: false
    required: [name, disk]
    not: {required: [sweep, disk_sweep]}  # one sweep per case
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
      disk: {$ref: "#/$defs/acc_disk"}
      params: {type: object}
      pre_broken: {type: integer, minimum: 0}
      sweep: {type: object, minProperties: 1, maxProperties: 1, additionalProperties: {type: array, minItems: 1}}
      disk_sweep: {type: object, minProperties: 1, maxProperties: 1, additionalProperties: {type: array, minItems: 1}}
      limit: {type: boolean}
      timeout: {type: number, exclusiveMinimum: 0}
  lever:
    # a speed lever of a figure (bcm.plan.Plan, LEVER_FIELDS) and its validation
    # (`snakemake -c2 levers`; docs/accuracy.md, "Speed levers")
    type: object
    additionalProperties: false
    required: [crush, adopted]
    properties:
      crush: {$ref: "#/$defs/crush"}
      adopted: {type: boolean}
      validate_samples: {type: integer, minimum: 1}   # default min(20, samples)
      mu_s:
        type: array
        uniqueItems: true
        items: {type: number, minimum: 0}
  crush:
    # bcm.params.crush_schema(), the ranges of bcm.params.CRUSH (tests/test_params_one_source.py)
    description: fields of bcm.brazilian.CrushParams (snapshots is set by the workflow)
    type: object
    additionalProperties: false
    properties:
      sigma_c: {type: number, exclusiveMinimum: 0}
      mu_s: {type: number, minimum: 0}
      bond_law: {enum: [side-plastic, side-brittle, point, point-plastic, lmgc90]}
      platen_friction: {type: number, minimum: 0}
      density: {type: number, exclusiveMinimum: 0}
      loading: {enum: [spring, velocity]}
      load_step: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      strain_step: {type: number, exclusiveMinimum: 0, maximum: 0.01}
      spring_period: {type: number, minimum: 2}
      platen_mass_ratio: {type: number, exclusiveMinimum: 0}
      dt: {oneOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]}
      dt_factor: {type: number, exclusiveMinimum: 0}
      break_velocity_factor: {type: number, exclusiveMinimum: 0, maximum: 1}
      tol: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      norm: {enum: [bound, quad]}
      relax: {type: number, exclusiveMinimum: 0, maximum: 1.99}
      order: {enum: [interleaved, storage]}
      accel: {enum: [none, nncg]}
      max_sweeps: {type: integer, minimum: 1}
      check_every: {type: integer, minimum: 1}
      strict: {type: boolean}
      alert_factor: {type: number, exclusiveMinimum: 0}
      stop_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      fracture_fraction: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      post_peak_sweeps: {oneOf: [{type: "null"}, {type: integer, minimum: 1}]}
      post_peak_drop: {type: number, minimum: 0, maximum: 0.5}
      post_peak_start: {enum: [below_peak, break]}
      full_curve: {type: boolean}
      max_strain: {type: number, exclusiveMinimum: 0}
      max_stress_ratio: {type: number, exclusiveMinimum: 0}
      max_steps: {type: integer, minimum: 1}
properties:
  benchmarks:
    type: object
    additionalProperties: false
    required: [nv, lam, other_lam_max_nv, baseline_max_nv, reference_nv, kernel_nv, kernel_sweeps]
    properties:
      nv: {type: array, minItems: 1, items: {type: integer, minimum: 2}}
      lam: {type: array, minItems: 1, items: {type: number, minimum: 0.0, maximum: 0.85}}
      other_lam_max_nv: {type: integer, minimum: 2}
      baseline_max_nv: {type: integer, minimum: 0}
      reference_nv: {type: array, items: {type: integer, minimum: 2}}
      kernel_nv: {type: integer, minimum: 2}
      kernel_sweeps: {type: integer, minimum: 1}
  readings:
    type: object
    additionalProperties: false
    required: [base, levels, regimes, crush, screen, headline]
    properties:
      base:
        allOf: [{$ref: "#/$defs/reading"}, {required: [bond_law, pole, platen_friction, regime]}]
      levels:
        type: object
        additionalProperties: false
        required: [bond_law, pole, platen_friction, regime]
        properties:
          bond_law: {type: array, minItems: 1, uniqueItems: true, items: {enum: [side-plastic, side-brittle, point, point-plastic, lmgc90]}}
          pole: {type: array, minItems: 1, uniqueItems: true, items: {enum: [flat, vertex]}}
          platen_friction: {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0}}
          regime: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}
      regimes: {type: object, minProperties: 1, additionalProperties: {$ref: "#/$defs/crush"}}
      crush: {$ref: "#/$defs/crush"}
      screen: {$ref: "#/$defs/reading_set"}
      caveats:
        # "<factor>=<level>": one line on why that level is not the config's reading
        type: object
        propertyNames: {pattern: "^(bond_law|pole|platen_friction|regime)=.+$"}
        additionalProperties: {type: string, minLength: 1}
      headline:
        type: object
        additionalProperties: false
        required: [readings, fig6, fig7, fig9]
        properties:
          readings: {type: array, items: {$ref: "#/$defs/reading"}}
          fig6: {$ref: "#/$defs/reading_set"}
          fig7: {$ref: "#/$defs/reading_set"}
          fig9: {$ref: "#/$defs/reading_set"}
  accuracy:
    type: object
    additionalProperties: false
    required: [workprecision, stability]
    properties:
      workprecision:
        type: object
        additionalProperties: false
        required: [disk_set, disk_sets, repeats, base, reference, refinement, default, paper, knobs, joint, scatter_fraction]
        properties:
          disk_set: {enum: [smoke, reduced, full]}
          disk_sets:
            type: object
            additionalProperties: false
            properties:
              smoke: {$ref: "#/$defs/acc_disks"}
              reduced: {$ref: "#/$defs/acc_disks"}
              full: {$ref: "#/$defs/acc_disks"}
          repeats: {type: integer, minimum: 1}
          base: {type: object}
          reference: {type: object}
          refinement: {type: object}
          default: {type: object}
          paper: {type: object, additionalProperties: {type: object}}
          knobs: {type: object, additionalProperties: {type: array, minItems: 1}}
          joint: {type: array, items: {type: object}}
          scatter_fraction: {type: number, exclusiveMinimum: 0}
          large:
            type: object
            additionalProperties: false
            required: [min_n_v]
            properties:
              min_n_v: {type: integer, minimum: 1}
              reference: {type: object}
              refinement: {type: object}
              default: {type: object}
              paper: {type: object, additionalProperties: {type: object}}
              knobs: {type: object, additionalProperties: {type: array, minItems: 1}}
              joint: {type: array, items: {type: object}}
      stability:
        type: object
        additionalProperties: false
        required: [case_set, timeout, base, energy_tol, overlap_tol, lp_tol, cases]
        properties:
          case_set: {enum: [default, full]}
          timeout: {type: number, exclusiveMinimum: 0}
          base: {type: object}
          energy_tol: {type: number, exclusiveMinimum: 0}
          overlap_tol: {type: number, exclusiveMinimum: 0}
          lp_tol: {type: number, minimum: 0}
          cases: {type: array, items: {$ref: "#/$defs/acc_case"}}
          full_extra: {type: array, items: {$ref: "#/$defs/acc_case"}}
  d: {$ref: "#/$defs/pos"}
  pole: {enum: [flat, vertex]}
  boundary_sides: {oneOf: [{type: "null"}, {type: integer, minimum: 8, multipleOf: 2}]}
  crush: {$ref: "#/$defs/crush"}
  stats:
    type: object
    additionalProperties: false
    required: [ci, n_boot, seed]
    properties:
      ci: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      n_boot: {type: integer, minimum: 50}
      seed: {$ref: "#/$defs/seed"}
  fig1:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lamlist"}
      seed: {$ref: "#/$defs/seed"}
  fig4:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lamlist"}
      seed: {$ref: "#/$defs/seed"}
      crush: {$ref: "#/$defs/crush"}
  fig5:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed, samples, sigma_c]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lam"}
      seed: {$ref: "#/$defs/seed"}
      samples: {$ref: "#/$defs/samples"}
      sigma_c:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/pos"}
      crush: {$ref: "#/$defs/crush"}
  fig6:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed, samples, mu_s]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lam"}
      seed: {$ref: "#/$defs/seed"}
      samples: {$ref: "#/$defs/samples"}
      mu_s:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 0}
      crush: {$ref: "#/$defs/crush"}
      lever: {$ref: "#/$defs/lever"}
  fig7:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed, samples]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lamlist"}
      seed: {$ref: "#/$defs/seed"}
      samples: {type: integer, minimum: 3}
      crush: {$ref: "#/$defs/crush"}
      lever: {$ref: "#/$defs/lever"}
  fig8:
    type: object
    additionalProperties: false
    required: [n_v, lam, seed]
    properties:
      n_v: {$ref: "#/$defs/nv"}
      lam: {$ref: "#/$defs/lam"}
      seed: {$ref: "#/$defs/seed"}
      crush: {$ref: "#/$defs/crush"}
  fig9:
    type: object
    additionalProperties: false
    required: [seed, samples, const_d, const_d0]
    properties:
      seed: {$ref: "#/$defs/seed"}
      samples: {type: integer, minimum: 2}
      const_d:
        type: object
        additionalProperties: false
        required: [d, d0, lam]
        properties:
          d: {$ref: "#/$defs/pos"}
          d0: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/pos"}}
          lam: {$ref: "#/$defs/lamlist"}
      const_d0:
        type: object
        additionalProperties: false
        required: [d0, d, lam]
        properties:
          d0: {$ref: "#/$defs/pos"}
          d: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/$defs/pos"}}
          lam: {$ref: "#/$defs/lamlist"}
      crush: {$ref: "#/$defs/crush"}
      lever: {$ref: "#/$defs/lever"}
