# The paper: Nguyen, Azéma, Sornay & Radjai, PRE 91, 022203 (2015), Figs 1, 4-9.
# Every value below is the paper's where it gives one; where it leaves a value open the choice
# is made here and the reason given. SI units (m, Pa). Validated against
# workflow/schemas/config.schema.yaml before any job runs.

# Disk diameter (m) unless a sweep sets it (Fig 9). With rigid cells and no gravity sigma_p/sigma_c
# is scale-free; d only sets the physical time and force scales. 1 cm as for a pellet.
d: 0.01
# Disk polygon: a flat side against each platen (blocks the mu_s = 0 spin mechanism; docs/model.md, "Tessellation");
# boundary_sides null = side ~ d0/2.
pole: flat
boundary_sides: null

# Defaults of every crush (fields of bcm.brazilian.CrushParams; a figure's `crush:` block overrides).
crush:
  sigma_c: 1.0e+7          # Pa: the paper's 10 MPa
  mu_s: 0.3                # the paper's value for Figs 5, 7, 9
  # The reading of the bond law (bcm.simulation, "Bond laws"). side-plastic: a side at a
  # threshold holds its threshold force until it opens or slides (Sec. V: "the force at such a
  # critical contact cannot exceed its tensile threshold"), with Sec. II's shear bound on the
  # side's total tangential force. Of the laws, only the plastic ones (side-plastic and
  # point-plastic, which agree to 0.1 % at mu_s = 0) give a sigma_p converged in the load step:
  # the laws that break a point in the step it reaches -f_c (side-brittle, point: LMGC90's
  # IQS_MOHR_DS_CLB) lose half their sigma_p each time the step is quartered, with no limit in
  # sight (benchmarks/bench_load_step.py; docs/model.md, "Bond laws and the load step"), so
  # their agreement with the paper at one load step (results/readings.md) is not a property of
  # the model. The paper gives no load step.
  bond_law: side-plastic
  platen_friction: 0.3     # not given by the paper; equal to mu_s so the platen neither locks nor slips first
  density: 2500.0          # kg/m^3, not given; a ceramic/mineral value. Quasi-static: sigma_p does not depend on it
  loading: spring          # determinate peak (pitfalls §1); the paper's imposed velocity is solver-dependent
  load_step: 2.0e-3        # Delta(F/d)/sigma_c per step: sigma_p within 0.5 % of a tight reference at this step (docs/model.md, "Bond laws and the load step")
  tol: 1.0e-7              # Quad norm; <= 0.28 % on sigma_p on the reduced work-precision set, 3e-7 up to 1.4 % (docs/performance.md, "Levers of the full run"); 1e-6 is 7.5 % low at n_v = 200 (docs/accuracy.md)
  max_sweeps: 100000
  accel: nncg              # conjugate-gradient-accelerated NLGS: same tolerance, 2.0-3.5x less wall time (docs/performance.md, "What pays")
  # Past the peak, cap the sweeps per step at post_peak_sweeps: the remaining steps only carry
  # the run to the failure test. The cap starts once a bond has broken and sigma_F has dropped
  # post_peak_drop below the running peak (below_peak); a capped step that comes back within
  # post_peak_drop of the peak rewinds and is redone uncapped, so sigma_p is never computed
  # capped. Not on a break alone ("break"): under the point law points break all along the
  # loading, and capped steps there break points that a converged step would not, which lowers
  # sigma_p by up to 3 % (benchmarks/bench_levers.py, docs/performance.md "Levers").
  # Off (null) where a figure shows the post-peak state (Figs 4, 5, 8).
  post_peak_sweeps: 2000
  post_peak_start: below_peak
  # Stop as "no_failure" (right-censored) once the spring force reaches max_stress_ratio sigma_c d.
  # From the measured peaks, not the paper: the highest peak of a disk that failed under this
  # law in the readings study, 23.5 sigma_c (n_v = 200, mu_s = 1; results/readings.md), rounded
  # up. Censored runs are kept and reported as
  # right-censored at this stress.
  max_stress_ratio: 24.0

# Statistics of the figures and of results/summary.md.
stats:
  ci: 0.95                 # confidence level of every interval
  n_boot: 2000             # bootstrap / Monte Carlo replicates (Weibull m, sigma_w; power-law b)
  seed: 20150209           # of the bootstrap, so figures are reproducible

# Fig 1: meshes at lambda = 0 and 0.8 (no crush).
fig1:
  n_v: 200
  lam: [0.0, 0.8]
  seed: 1

# Fig 4: incipient cracking (network just before rupture), compressive/tensile contacts coloured.
fig4:
  n_v: 200
  lam: [0.0, 0.8]
  seed: 1
  crush: {mu_s: 0.3, post_peak_sweeps: null}

# Fig 5: sigma_a vs eps_a for several sigma_c on one tessellation; mu_s = 0.3, lambda = 0.8, n_v = 50.
fig5:
  n_v: 50
  lam: 0.8
  seed: 1
  samples: 1               # the paper shows one curve per sigma_c
  sigma_c: [1.0e+5, 3.0e+5, 1.0e+6, 3.0e+6, 1.0e+7, 3.0e+7]   # Pa, down to low cohesion
  crush: {mu_s: 0.3, post_peak_sweeps: null}

# Fig 6: <sigma_p>/sigma_c vs mu_s: 11 values in [0, 1], 9 tessellations each, n_v = 500.
fig6:
  n_v: 500
  lam: 0.8
  seed: 101                # tessellation k uses seed + k; the same 9 disks for every mu_s (paired)
  samples: 9
  mu_s: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  crush: {sigma_c: 1.0e+7}
  # A speed lever of a figure: numerics laid over its crush settings, used by the figure once
  # `adopted`, after `snakemake -c2 levers` has shown on the figure's first `validate_samples`
  # disks of every set (default and least: 20, or all of a smaller set) that it moves each statistic the figure
  # reports by <= 0.2 of its 95 % half-interval and each mean sigma_p by <= 1 % (docs/accuracy.md,
  # "Speed levers"; results/tables/lever_<fig>.csv, results/levers.md). Here only at mu_s <= 0.3:
  # at 0.6 the same lever moved the mean by -12 % [-19, -5] on these 9 disks (the peaks there
  # depend on the load path; results/tables/bench_lever_stats_fig6_mu0.6_summary.csv).
  # Not adopted: on the 9 disks it moves the mean at mu_s = 0.3 by -1.18 % (-0.05 of its
  # half-interval; worst disk 2.96 %), past the 1 % of the contract; at 0, 0.1 and 0.2 it passes
  # (results/tables/lever_fig6.csv). Fig 6 keeps the crush settings above at every mu_s.
  lever:
    crush: {tol: 3.0e-7, max_sweeps: 10000}
    mu_s: [0.0, 0.1, 0.2, 0.3]
    adopted: false

# Fig 7: Weibull statistics vs lambda: five lambda in [0, 0.8], 30 tessellations each.
# n_v = 1000 as the paper's text says (the caption says 500); mu_s = 0.3, sigma_c = 10 MPa.
fig7:
  n_v: 1000
  lam: [0.0, 0.2, 0.4, 0.6, 0.8]
  seed: 1001
  samples: 30
  crush: {mu_s: 0.3, sigma_c: 1.0e+7}
  # Adopted: on the first 20 disks of each lambda it moves every statistic by <= 0.18 of its
  # half-interval and each mean by -0.41 ... -0.58 %, worst disk 4.36 %, at 0.39x the CPU
  # (results/tables/lever_fig7.csv, results/levers.md). Fig 7 is drawn from the lever's crushes.
  lever:
    crush: {tol: 3.0e-7, max_sweeps: 10000}
    adopted: true

# Fig 8: normal-force network just before rupture.
fig8:
  n_v: 500
  lam: 0.8
  seed: 1
  crush: {mu_s: 0.3, post_peak_sweeps: null}

# Fig 9: size effect, 16 (d, d0) combinations x 11 tessellations at lambda = 0.8, and lambda = 0.
# The paper does not give the n_v range: 50 ... ~1000 cells, the range of its other figures,
# log-spaced; constant d = 1 cm with d0 giving n_v ~ 50-1000, and constant d0 = 0.5 mm with
# d = 4-16 mm (n_v ~ 50-800). n_v = round(S / d0^2), S the disk polygon area.
fig9:
  seed: 2001
  samples: 11
  const_d:
    d: 0.01
    d0: [1.25e-3, 8.9e-4, 7.2e-4, 5.6e-4, 4.4e-4, 3.6e-4, 3.1e-4, 2.8e-4]
    lam: [0.8, 0.0]        # the lambda = 0 series of Fig 9(b) uses the constant-d combinations
  const_d0:
    d0: 5.0e-4
    d: [0.004, 0.005, 0.006, 0.008, 0.010, 0.012, 0.014, 0.016]
    lam: [0.8]
  crush: {mu_s: 0.3, sigma_c: 1.0e+7}
  # Not adopted: on all 11 disks of each (d, d0, lambda) it moves the exponents b by at most 0.04
  # of their half-intervals but four of the 24 means by more than 1 % (-2.77 % at lambda 0,
  # n_v 251; -1.01 to -1.18 % at three others; results/tables/lever_fig9.csv), at 0.28-0.68x
  # the CPU. Fig 9 keeps the crush settings above.
  lever:   # see fig6.lever; validated on all 11 disks of each (d, d0, lambda)
    crush: {tol: 3.0e-7, max_sweeps: 10000}
    adopted: false

# ---------------------------------------------------------------------------------------------
# Readings study (`snakemake -c2 readings` -> results/readings.md, results/tables/readings.csv,
# results/figures/readings.{png,pdf}): which reading of the model's open choices reproduces the
# paper's headline numbers, at reduced size. A reading is one level of each factor:
#   bond_law        side-plastic | side-brittle | point (bcm.simulation, "Bond laws")
#   pole            flat | vertex (the disk polygon at the platens)
#   platen_friction the config's 0.3, and frictionless platens
#   regime          a named loading/solver regime of `regimes` below
# The screen varies one factor at a time from `base` with each bond law (Fig 6's disks); the
# headline readings are measured on the reduced Fig 6, 7 and 9 sets.
readings:
  base: {bond_law: side-plastic, pole: flat, platen_friction: 0.3, regime: spring}
  levels:
    bond_law: [side-plastic, side-brittle, point]
    pole: [flat, vertex]
    platen_friction: [0.3, 0.0]
    regime: [spring, lmgc90_v2e-5, lmgc90_v2e-6, lmgc90_v2e-7, lmgc90_v2e-8]
  regimes:
    spring: {}   # the converged spring loading of the crush block above
    # the paper's code: imposed platen velocity, plain NLGS, Quad norm at 1.666e-4, 3000 sweeps
    # at most per step (LMGC90-like), over three decades of platen step; a run that has not
    # fractured by max_steps is right-censored there
    lmgc90_v2e-5: {loading: velocity, strain_step: 2.0e-5, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, max_steps: 20000}
    lmgc90_v2e-6: {loading: velocity, strain_step: 2.0e-6, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, max_steps: 20000}
    lmgc90_v2e-7: {loading: velocity, strain_step: 2.0e-7, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, max_steps: 20000}
    lmgc90_v2e-8: {loading: velocity, strain_step: 2.0e-8, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, max_steps: 20000}
  # Why a level other than the config's is not its reading, one line each, with the measurement
  # behind it; results/summary.md prints it beside the reading that comes closest to the paper.
  caveats:
    "bond_law=side-brittle": "its sigma_p is not converged in the load step: -27 to -29 % at the last halving (docs/model.md, Bond laws and the load step)"
    "bond_law=point": "its sigma_p is not converged in the load step: -19 to -25 % at the last halving (docs/model.md, Bond laws and the load step)"
    "bond_law=point-plastic": "converged in the load step at mu_s = 0 (-0.11 %), less at 0.3 (-0.40 %) (docs/model.md, Bond laws and the load step)"
    "pole=vertex": "one contact point per platen: at mu_s = 0 the pole cell spins at no cost and sigma_p falls to 0.006 sigma_c (results/readings.md, screen)"
    "platen_friction=0.0": "frictionless platens: 0.91-0.98 of the config's sigma_p under side-plastic (results/readings.md, factor effects)"
    "regime=lmgc90_v2e-5": "imposed platen velocity at the paper's tol 1.666e-4 and 3000-sweep cap: the peak is an early load step, some of them ended at the cap (results/readings.md, The peak step); sigma_p grows with the platen step (12-22x the spring loading's under side-plastic)"
    "regime=lmgc90_v2e-6": "imposed platen velocity at the paper's tol 1.666e-4 and 3000-sweep cap: the peak is an early load step, some of them ended at the cap (results/readings.md, The peak step); sigma_p moves with the platen step"
    "regime=lmgc90_v2e-7": "imposed platen velocity at the paper's tol 1.666e-4 and 3000-sweep cap: the peak is an early load step, some of them ended at the cap (results/readings.md, The peak step); sigma_p moves with the platen step"
    "regime=lmgc90_v2e-8": "imposed platen velocity at the paper's tol 1.666e-4 and 3000-sweep cap: the peak is an early load step (results/readings.md, The peak step; at tol 1e-6 every peak step of the peer disks ends at the cap, docs/peers.md); sigma_p moves with the platen step (0.09-0.52x the spring loading's under side-plastic)"
  # overrides of the crush block for every crush of the study: side-plastic peaks reach 17 sigma_c
  # (results/readings.md), far above the paper reading's censoring load
  crush: {max_stress_ratio: 30.0}
  screen: {n_v: 200, lam: 0.8, seed: 1, samples: 4, mu_s: [0.0, 0.3, 1.0]}
  headline:
    # factor levels over `base`, one reading each: the three laws under the converged spring
    # loading, and the two laws whose Fig 6 screen in the paper's solver regime at the smallest
    # platen step came closest to the paper's Fig 6 (results/readings.md), to test that regime on
    # Figs 7 and 9; its sigma_p moves with the platen step, which the paper does not give
    readings:
      - {}
      - {bond_law: side-brittle}
      - {bond_law: point}
      - {regime: lmgc90_v2e-8}
      - {bond_law: point, regime: lmgc90_v2e-8}
    # one seed base for the three sets, so their common disks are one crush
    fig6: {n_v: 200, lam: 0.8, seed: 1, samples: 9, mu_s: [0.0, 0.3, 1.0]}
    fig7: {n_v: 200, lam: [0.0, 0.8], seed: 1, samples: 20, mu_s: 0.3}
    fig9: {n_v: [50, 100, 200, 500], lam: 0.8, seed: 1, samples: 8, mu_s: 0.3}

# ---------------------------------------------------------------------------------------------
# Accuracy instruments (workflow/rules/accuracy.smk):
#   snakemake -c2 workprecision  -> results/tables/work_precision.csv, results/figures/work_precision.{png,pdf},
#                                   results/accuracy/work_precision_report.md
#   snakemake -c2 stability      -> results/tables/stability.csv, results/figures/stability.{png,pdf},
#                                   results/accuracy/stability_report.md
# disk_set / case_set select the size: reduced|default (minutes to an hour on 2 cores), full (the
# issue's set: n_v = 200 and 1000, several seeds; hours), smoke (tiny disks, for tests).
accuracy:
  workprecision:
    disk_set: reduced
    disk_sets:
      smoke:
        - {n_v: 30, lam: 0.8, seed: 1}
        - {n_v: 30, lam: 0.0, seed: 1}
      reduced:
        - {n_v: 200, lam: 0.8, seed: 1}
        - {n_v: 100, lam: 0.8, seed: 1}
        - {n_v: 100, lam: 0.8, seed: 2}
        - {n_v: 100, lam: 0.0, seed: 1}
        - {n_v: 100, lam: 0.0, seed: 2}
      # n_v = 200 with every setting; n_v = 1000 (Fig 7's size) with the lean `large` set below.
      # Its reference (tol 1e-8) alone takes over an hour per n_v = 1000 disk on one core, so the
      # set has one; add {n_v: 1000, lam: 0.8, seed: 1} (the benchmark disk) given the time.
      full:
        - {n_v: 200, lam: 0.8, seed: 1}
        - {n_v: 200, lam: 0.8, seed: 2}
        - {n_v: 200, lam: 0.0, seed: 1}
        - {n_v: 200, lam: 0.0, seed: 2}
        - {n_v: 1000, lam: 0.0, seed: 1}
    # wall time = median over `repeats` runs of each setting (runs are deterministic)
    repeats: 1
    # CrushParams common to every setting (mu_s = 0.3 as in the issue)
    base: {sigma_c: 1.0e+7, mu_s: 0.3, platen_friction: 0.3}
    # tightest setting = the reference of every error; `refinement` is the
    # next-tightest, shown to move sigma_p much less than the errors plotted
    # (plain NLGS, the paper's method, so the accelerated defaults are measured against it)
    reference: {tol: 1.0e-8, load_step: 5.0e-4, accel: none}
    refinement: {tol: 1.0e-7, load_step: 1.0e-3, accel: none}
    # the production defaults (CrushParams defaults unless overridden here)
    default: {}
    # the paper's own solver regime (LMGC90-like: plain NLGS, imposed platen velocity,
    # Quad norm, tol 1.666e-4, a few thousand sweeps), at several platen speeds,
    # and the same velocity loading converged (tol 1e-6, 1e5 sweeps)
    paper:
      lmgc90_v2e-5: {loading: velocity, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, strain_step: 2.0e-5, max_steps: 20000}
      lmgc90_v2e-6: {loading: velocity, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, strain_step: 2.0e-6, max_steps: 20000}
      lmgc90_v2e-7: {loading: velocity, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, strain_step: 2.0e-7, max_steps: 20000}
      lmgc90_v2e-8: {loading: velocity, accel: none, norm: quad, tol: 1.666e-4, max_sweeps: 3000, strain_step: 2.0e-8, max_steps: 20000}
      velocity_converged_v2e-7: {loading: velocity, norm: quad, tol: 1.0e-6, max_sweeps: 100000, strain_step: 2.0e-7, max_steps: 20000}
    # one knob at a time (on top of base + CrushParams defaults)
    knobs:
      tol: [1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7]
      load_step: [1.0e-2, 5.0e-3, 2.0e-3, 1.0e-3]
      max_sweeps: [100, 1000, 10000]
      spring_period: [20.0, 80.0]  # loading-frame compliance (stiffness ~ 1/period^2)
      accel: [none]                # plain NLGS at the default tolerance
    # knobs jointly (coarse ... fine)
    joint:
      - {tol: 1.0e-3, load_step: 1.0e-2}
      - {tol: 1.0e-4, load_step: 5.0e-3}
      - {tol: 1.0e-5, load_step: 2.0e-3}
      - {accel: none, tol: 1.0e-7}  # plain NLGS one decade tighter
    # a setting qualifies as a default when its worst |sigma_p error| over the
    # disks is below scatter_fraction x the sample-to-sample scatter (CV) of sigma_p
    scatter_fraction: 0.2
    # disks with n_v >= min_n_v: the plain-NLGS reference above (tol 1e-8, a quarter of the load
    # step) costs ~5 min at n_v = 200 and, at the measured n_v^1.7 cost of plain NLGS, well over an
    # hour per crush at n_v = 1000. There the reference is the accelerated solver one decade tighter
    # at half the load step; plain NLGS vs the accelerated solver at n_v = 1000 is in the
    # benchmarks (same tolerance, on the lambda = 0.8 benchmark disk). No paper-regime runs (they
    # are about n_v <= 200). Measured on the n_v = 1000, lambda = 0 disk: reference 60 min.
    large:
      min_n_v: 1000
      reference: {tol: 1.0e-8, load_step: 1.0e-3}
      refinement: {tol: 1.0e-7, load_step: 1.0e-3}
      paper: {}
      knobs:
        tol: [1.0e-5, 1.0e-6]
        load_step: [5.0e-3]
      joint: []
  stability:
    case_set: default
    # seconds; a case still running then is killed and reported as status "timeout"
    timeout: 900
    base: {sigma_c: 1.0e+7, mu_s: 0.3, platen_friction: 0.3}
    # energy balance tolerance (relative to the max work input), overlap limit (/ d0),
    # tolerance of sigma_p <= sigma_LP (1 + tol)
    energy_tol: 1.0e-2
    overlap_tol: 0.05
    lp_tol: 0.01
    cases:
      - {name: lam0_short_sides, disk: {n_v: 60, lam: 0.0, seed: 3}}
      - {name: lam0_short_sides_mu0, disk: {n_v: 60, lam: 0.0, seed: 3}, params: {mu_s: 0.0}}
      - {name: lam_near_jamming, disk: {n_v: 60, lam: 0.8, seed: 1}}
      - {name: lam_past_jamming, disk: {n_v: 60, lam: 0.95, seed: 1}}
      - {name: mu0, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {mu_s: 0.0}}
      - {name: mu1, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {mu_s: 1.0}}
      # sigma_c over six decades at a fixed loading rate: fixed dt (that of the
      # default at sigma_c = 1e7) and fixed load_step, so sigma/sigma_c rises at
      # the same rate per second; t*/dt changes over three decades
      # (max_strain raised: with a fixed dt the spring is fixed, its stretch at the peak grows with sigma_c)
      - {name: sigma_c, disk: {n_v: 30, lam: 0.8, seed: 1}, params: {dt_ref_sigma_c: 1.0e+7, max_strain: 1.0e+6},
         sweep: {sigma_c: [1.0e+4, 1.0e+5, 1.0e+6, 1.0e+7, 1.0e+8, 1.0e+9, 1.0e+10]}}
      - {name: n_v, disk: {lam: 0.8, seed: 1}, disk_sweep: {n_v: [10, 30, 100, 400]}}
      - {name: load_step_x10, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {load_step: 2.0e-2}}
      - {name: heavy_platen, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {platen_mass_ratio: 100.0}}
      - {name: light_platen, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {platen_mass_ratio: 0.01}}
      - {name: dense_cells, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {density: 2.5e+6, platen_mass_ratio: 0.001}}
      - {name: pre_broken_bond, disk: {n_v: 40, lam: 0.8, seed: 2}, pre_broken: 1}
      - {name: zero_platen_friction, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {platen_friction: 0.0}}
      - {name: zero_platen_friction_mu0, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {platen_friction: 0.0, mu_s: 0.0}}
      - {name: starved_solver, disk: {n_v: 40, lam: 0.8, seed: 2}, params: {max_sweeps: 5}}
      - {name: paper_regime, disk: {n_v: 40, lam: 0.8, seed: 2},
         params: {loading: velocity, tol: 1.666e-4, max_sweeps: 3000, max_steps: 20000}}
    # appended with case_set: full (n_v up to 4000: the biggest ones capped in steps)
    full_extra:
      - {name: n_v_large, disk: {lam: 0.8, seed: 1}, disk_sweep: {n_v: [1000]}}
      # n_v = 4000: the first 300 steps (to 0.6 sigma_c, linear range) - stability, not sigma_p;
      # a whole crush is ~1.5 h (cost n_v^1.9); the 300 steps took 34.5 min, hence its own timeout
      - {name: n_v_huge, disk: {lam: 0.8, seed: 1}, disk_sweep: {n_v: [4000]}, params: {max_steps: 300}, timeout: 3600}

# Speed report (`snakemake -c2 benchmarks` -> results/benchmarks.md, results/tables/benchmarks_cost.csv,
# results/figures/cost_vs_nv.{png,pdf}); one crush per n_v (lambda = 0.8, mu_s = 0.3, seed 1).
benchmarks:
  nv: [50, 100, 200, 500, 1000, 2000, 4000]   # one crush per n_v; 4000 is the slowest (764.5 s, docs/performance.md)
  lam: [0.8, 0.0]          # the benchmark disk's lambda first (baseline, reference); lambda = 0 costs more
  other_lam_max_nv: 1000   # largest n_v at the later lambdas (Fig 7's n_v)
  baseline_max_nv: 1000    # plain NLGS is run up to this n_v (it is the slow part)
  reference_nv: [200, 500]  # tol / 10 runs: the sigma_p error of the defaults (n_v = 1000: work-precision set)
  kernel_nv: 1000
  kernel_sweeps: 2000
