# JSON Schema (draft 2020-12, written as YAML) of the workflow configuration.
# This file is the ONE place where defaults live: snakemake.utils.validate(config, ..., set_default=True)
# fills every missing key from the "default" below. config.yaml / configs/*.yaml / tests/smoke.yaml only
# override. Each "description" states the allowed range; it is quoted in the error message.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: granular-shear workflow configuration
type: object
additionalProperties: false
properties:
  results:
    type: string
    minLength: 1
    default: results
    description: "output folder (relative to the working directory)"
  ship_dir:
    type: string
    minLength: 1
    default: docs/results/thesis
    description: "folder the 'ship' target writes the Chapter 6 results to (chapter6.h5, figures, summary.csv, fit, provenance)"
  chapter6_extra_cases:
    type: array
    items: {type: string, minLength: 1}
    default: []
    description: "case folders of other runs added to chapter6.h5 (e.g. a scene.wall = disordered run at e = 0.7, pi/3 for Fig. 6.11); each needs profiles.h5 and run/"
  chapter6_homogeneous:
    type: string
    pattern: "^$|[.]csv$"
    default: ""
    description: "a homogeneous-shear summary.csv of another run drawn in Fig. 6.5 (e.g. benchmarks/results/homogeneous_summary.csv); empty: this run's own homogeneous points, if any"
  chapter6_linear_start:
    type: string
    default: ""
    description: "results folder of a linear-start run of the thesis scenes (configs/thesis_linear.yaml): the status and time series of its case folders (finished or still running) -> chapter6_linear.h5 -> fig6_3_linear.png and linear_start.csv in chapter6 / ship (Fig. 6.3 from the thesis's start); empty: not drawn"
  chapter6_parts:
    type: array
    items: {type: string, pattern: "[.]h5$"}
    default: []
    description: "chapter6.h5 files of earlier sweeps (e.g. docs/results/thesis/parts/thesis.h5) merged with this run's collection (its groups win; the calibrated theory re-solved with the fit over the union) before chapter6 / ship draw them"
  chapter6_part:
    type: string
    pattern: "^$|^[A-Za-z0-9_.-]+$"
    default: ""
    description: "name of this run's own collection in the ship folder (parts/<name>.h5); empty: the results folder's name"
  chapter6_finished_only:
    type: boolean
    default: false
    description: "Chapter 6 / ship from the cases whose LAMMPS run has finished when the DAG is built (a sweep cut short, or with a case that cannot start); the others are shown absent with their status, a group with one finished seed uses it alone"
  theory_figures:
    type: boolean
    default: true
    description: "also draw the chapter-5 theory-only figures (rule theory_figures) as part of 'all'"
  e:
    description: "list of restitution coefficients, each 0 < e < 1 (e = 1 has no steady Couette state); cases are the product e x psi x seeds"
    type: array
    minItems: 1
    uniqueItems: true
    items:
      type: number
      exclusiveMinimum: 0
      exclusiveMaximum: 1
    default: [0.7, 0.8, 0.92]
  psi:
    description: >-
      list of wall bumpiness angles psi (sin psi = (1 + l)/2), each in [pi/6, pi/3] (below pi/6 glued spheres overlap, above pi/3 flowing spheres fall through the hexagonal array), given either as a
      number in radians or as a string "pi", "pi/N", "M*pi/N" or "M pi/N" (e.g. "pi/5", "2*pi/7")
    type: array
    minItems: 1
    items:
      anyOf:
        - type: number
          minimum: 0.5235987755982988   # pi/6: s = 2 sin psi >= 1, glued spheres may not overlap
          maximum: 1.0471975511965979   # pi/3
        - type: string
          pattern: "^\\s*([0-9]+(\\.[0-9]*)?\\s*\\*?\\s*)?pi\\s*(/\\s*[0-9]+(\\.[0-9]*)?)?\\s*$"
    default: ["pi/5"]
  scene:
    type: object
    additionalProperties: false
    default: {}
    properties:
      H:
        type: number
        minimum: 2
        maximum: 200
        default: 18
        description: "gap between the glued-sphere planes y=0 and y=H, in d; 2 <= H <= 200"
      Lx:
        type: number
        minimum: 2
        default: 20
        description: "box length along x (flow), in d, >= 2 (fitted to the hexagonal lattice by the scene generator)"
      Lz:
        type: number
        minimum: 2
        default: 10
        description: "box width along z, in d, >= 2 (fitted to the lattice)"
      nu_bar:
        description: >-
          mean concentration of the flow, 0 < nu_bar <= 0.6: one number for every psi, or a mapping psi -> nu_bar
          with one entry per psi (e.g. {"pi/5": 0.45, "pi/3": 0.44}); give exactly one of nu_bar and N (set the other to null)
        anyOf:
          - type: "null"
          - type: number
            exclusiveMinimum: 0
            maximum: 0.6
          - type: object
            minProperties: 1
            additionalProperties:
              type: number
              exclusiveMinimum: 0
              maximum: 0.6
        default: null
      N:
        type: [integer, "null"]
        minimum: 1
        default: 3132
        description: "number of flowing spheres, >= 1; give exactly one of nu_bar and N (set the other to null)"
      wall:
        enum: [hex, disordered]
        default: hex
        description: "bumpy wall: 'hex' (regular hexagonal glued array) or 'disordered'"
      init:
        enum: [rest, linear, theory]
        default: linear
        description: "initial state: 'rest', 'linear' (u from 0 to 1) or 'theory' (default 'linear', the thesis's second state: a rest start first forms an asymmetric state and relaxes to the same steady state several times more slowly, see docs/CONTRACTS.md)"
      theory_wall:
        enum: [richman, corrected, neutral]
        default: richman
        description: "wall model of the Couette theory whose profile sets the stiffness (f_r tolerance) and, with init 'theory', the initial state: 'richman', 'corrected' or 'neutral'"
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1}
        default: [1]
        description: "random seeds (positive integers); each seed is a separate replica case"
  dem:
    type: object
    additionalProperties: false
    default: {}
    properties:
      kn:
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
        description: "normal stiffness k_n in rho_p d V^2 (> 0), or null: chosen from fr_tol and kn_over_sigma_min"
      fr_tol:
        type: number
        exclusiveMinimum: 0
        maximum: 0.5
        default: 0.01
        description: "tolerance on the stiffness function f_r (0 < fr_tol <= 0.5)"
      kn_over_sigma_min:
        type: number
        minimum: 1
        default: 1.0e+5
        description: "minimum k_n/sigma (>= 1; thesis 1e5)"
      nc:
        type: number
        minimum: 10
        maximum: 1000
        default: 50
        description: "time steps per contact time t_c/dt, 10 <= nc <= 1000 (thesis ~50)"
      t_max:
        type: number
        exclusiveMinimum: 0
        default: 3000
        description: "maximum simulated time in d/V (> 0), including the production window; run control: a change resumes the LAMMPS run (never rebuilds the scene)"
      t_production:
        type: number
        exclusiveMinimum: 0
        default: 500
        description: "length of the averaging (production) window in d/V, 0 < t_production < t_max"
      dump_every:
        type: [integer, "null"]
        minimum: 1
        default: null
        description: "steps between dumps (>= 1) or null: from the decorrelation time"
      steady_tol:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.1
        description: "steady when the mean temperature fluctuates less than steady_tol (relative, 0 < tol <= 1; thesis 0.1) about its window average"
      steady_window:
        type: number
        exclusiveMinimum: 0
        default: 200
        description: "length (d/V, > 0) of the window on which the steady criterion is tested, steady_window <= t_max - t_production; run control"
      steady_relaxation:
        type: string
        enum: ["upper", "point", "none"]
        default: "upper"
        description: "relaxation bound of the steady criterion (lammps_inputs.steady.relaxation_bound): 'upper' (remaining change of an exponential approach fitted to the history, plus its fit error, below the production's error), 'point' (its point estimate and its error each below it) or 'none' (the two-window drift test alone); run control"
      ranks:
        type: integer
        minimum: 1
        maximum: 4096
        default: 1
        description: "MPI ranks per LAMMPS run, 1..4096 (SLURM: tasks; launched through the mpi resource with srun)"
      threads:
        type: integer
        minimum: 1
        maximum: 256
        default: 1
        description: "OpenMP threads per rank, 1..256 (SLURM: cpus_per_task)"
  cg:
    type: object
    additionalProperties: false
    default: {}
    properties:
      slices:
        type: integer
        minimum: 2
        maximum: 1000
        default: 20
        description: "number of slices over the gap for coarse-graining, 2..1000 (thesis 20, checked against 40)"
  theory:
    type: object
    additionalProperties: false
    default: {}
    properties:
      walls:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [richman, corrected, neutral]}
        default: [richman, corrected, neutral]
        description: "wall models to solve, any of 'richman', 'corrected', 'neutral'"
      slip_a:
        type: number
        minimum: -50
        maximum: 50
        default: 7.3
        description: "coefficient a of the corrected slip h exp(a - b e), -50..50 (thesis 7.3)"
      slip_b:
        type: number
        minimum: -50
        maximum: 50
        default: 8.6
        description: "coefficient b of the corrected slip h exp(a - b e), -50..50 (thesis 8.6)"
      h_layout:
        enum: [printed]
        default: printed
        description: >-
          bracket layout of Richman's h (6.16): only 'printed' is implemented (theory/walls.py: 2(1 - cos psi)
          divides the whole first numerator, so h ~ (2/3)/psi^2 grows without bound as psi -> 0); the other
          reading stays bounded as psi -> 0 (a flat frictionless wall would shear the flow) and is rejected
      dissipation_prefactor:
        description: "prefactor of the wall dissipation in (6.19): 'sqrt(pi/2)' (as printed), 'sqrt(2/pi)', or a number in (0, 10]"
        anyOf:
          - enum: ["sqrt(pi/2)", "sqrt(2/pi)"]
          - type: number
            exclusiveMinimum: 0
            maximum: 10
        default: "sqrt(pi/2)"
      g0:
        enum: [thesis, carnahan_starling, torquato]
        default: thesis
        description: "radial distribution function: 'thesis' (4.28), 'carnahan_starling' or 'torquato'"
      nu_bar_sources:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [scene, dem]}
        default: [scene, dem]
        description: "solve the theory at the scene's nu_bar ('scene') and/or at the mean concentration of the DEM profile ('dem')"
  # ---- homogeneous simple shear (Lees-Edwards; lammps_inputs/homogeneous.py, workflow/rules/homogeneous.smk) ----
  homogeneous:
    type: object
    additionalProperties: false
    default: {}
    description: "homogeneous simple shear points (target 'homogeneous'; part of 'all' when 'nu' or 'sigma_dK' is non-empty)"
    properties:
      mode:
        enum: [nu, pressure]
        default: nu
        description: "'nu' (fixed concentration: points e x mu x nu x seeds) or 'pressure' (fixed sigma_yy d/K: e x mu x sigma_dK x seeds)"
      e:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        default: [0.7]
        description: "normal restitution coefficients, each 0 < e < 1"
      mu:
        type: array
        minItems: 1
        items: {enum: [0.0, 0.1, 0.3, 0.5, 1.0]}
        default: [0.0]
        description: "Coulomb friction: 0 (gran/hooke) or a column of Table 4.1 with nu_s and tan(phi): 0.1, 0.3, 0.5, 1.0 (gran/hooke/history, k_t = 2/7 k_n)"
      nu:
        type: array
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.66}
        default: []
        description: "imposed concentrations (mode 'nu'), each 0 < nu < 0.66; empty: no points"
      sigma_dK:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: []
        description: "imposed sigma_yy d/K (mode 'pressure'), each > 0"
      nu_start:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 0.66
        default: 0.5
        description: "initial concentration of pressure-mode points, 0 < nu_start < 0.66"
      seeds:
        type: array
        minItems: 1
        items: {type: integer, minimum: 1}
        default: [1]
        description: "seeds (replicas) per point, each >= 1"
      N_min: {type: integer, minimum: 50, default: 1000, description: "minimum number of spheres (>= 50)"}
      L_min: {type: number, minimum: 3, default: 10, description: "minimum box side in d (>= 3)"}
      kn:
        anyOf: [{type: "null"}, {type: number, exclusiveMinimum: 0}]
        default: null
        description: "normal stiffness k_n / (rho_p d^3 gamma_dot^2) (> 0); null = softest with 1 - f_r <= fr_tol at the theory's state, capped at kn_max"
      fr_tol: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.04, description: "tolerance on 1 - f_r (Eq. 5.6), 0 < fr_tol < 1"}
      kn_max: {type: number, exclusiveMinimum: 0, default: 2000000.0, description: "cap on the chosen k_n (> 0): CPU grows as k_n^(1/2)"}
      nc: {type: number, minimum: 10, default: 50, description: "t_c / dt, >= 10"}
      strain_transient: {type: number, exclusiveMinimum: 0, default: 10, description: "transient strain (gamma_dot t) before production, > 0"}
      strain_production: {type: number, exclusiveMinimum: 0, default: 20, description: "production strain, > 0"}
      sample_strain: {type: number, exclusiveMinimum: 0, default: 0.05, description: "strain per averaged sample, > 0"}
      frame_strain: {type: number, exclusiveMinimum: 0, default: 0.5, description: "strain between frames (Q6, contacts, profile), > 0"}
      chunk_strain: {type: number, exclusiveMinimum: 0, default: 10, description: "strain per checkpointed chunk, > 0"}
