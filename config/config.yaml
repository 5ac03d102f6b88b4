# The paper: Nguyen, Azéma, Sornay & Radjai, PRE 91, 022203 (2015), Figs 1, 4-9.
# Every value below is the paper's where it gives one; where it leaves a value open the choice
# is made here and the reason given. SI units (m, Pa). Validated against
# workflow/schemas/config.schema.yaml before any job runs.

# Disk diameter (m) unless a sweep sets it (Fig 9). With rigid cells and no gravity sigma_p/sigma_c
# is scale-free; d only sets the physical time and force scales. 1 cm as for a pellet.
d: 0.01
# Disk polygon: a flat side against each platen (blocks the mu_s = 0 spin mechanism; README);
# boundary_sides null = side ~ d0/2.
pole: flat
boundary_sides: null

# Defaults of every crush (fields of bcm.brazilian.CrushParams; a figure's `crush:` block overrides).
crush:
  sigma_c: 1.0e+7          # Pa: the paper's 10 MPa
  mu_s: 0.3                # the paper's value for Figs 5, 7, 9
  platen_friction: 0.3     # not given by the paper; equal to mu_s so the platen neither locks nor slips first
  density: 2500.0          # kg/m^3, not given; a ceramic/mineral value. Quasi-static: sigma_p does not depend on it
  loading: spring          # determinate peak (pitfalls §1); the paper's imposed velocity is solver-dependent
  load_step: 2.0e-3        # Delta(F/d)/sigma_c per step: sigma_p converged to <0.5 % at this step (README, tests)
  tol: 1.0e-6              # Quad norm; ~1 % on sigma_p (pitfalls §9); 1e-5 would be ~5 % low
  max_sweeps: 100000
  # Stop as "no_failure" once the spring force reaches 30 sigma_c d: 25x the paper's largest
  # strength (1.2 sigma_c), far above any peak we measured on disks that do fail (<= ~12), so a
  # censored run is genuinely unbreakable at this load (frictional struts, LP bound unbounded).
  # Censored runs are kept and reported as right-censored at this stress, never dropped.
  max_stress_ratio: 30.0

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
  crush: {mu_s: 0.3}

# Fig 5: sigma_a vs eps_a for several sigma_c on one tessellation; mu_s = 0.3, lambda = 0.8, n_v = 50.
fig5:
  n_v: 50
  lam: 0.8
  seed: 1
  samples: 1               # the paper shows one curve per sigma_c
  sigma_c: [1.0e+5, 3.0e+5, 1.0e+6, 3.0e+6, 1.0e+7, 3.0e+7]   # Pa, down to low cohesion
  crush: {mu_s: 0.3}

# Fig 6: <sigma_p>/sigma_c vs mu_s: 11 values in [0, 1], 9 tessellations each, n_v = 500.
fig6:
  n_v: 500
  lam: 0.8
  seed: 101                # tessellation k uses seed + k; the same 9 disks for every mu_s (paired)
  samples: 9
  mu_s: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  crush: {sigma_c: 1.0e+7}

# Fig 7: Weibull statistics vs lambda: five lambda in [0, 0.8], 30 tessellations each.
# n_v = 1000 as the paper's text says (the caption says 500); mu_s = 0.3, sigma_c = 10 MPa.
fig7:
  n_v: 1000
  lam: [0.0, 0.2, 0.4, 0.6, 0.8]
  seed: 1001
  samples: 30
  crush: {mu_s: 0.3, sigma_c: 1.0e+7}

# Fig 8: normal-force network just before rupture.
fig8:
  n_v: 500
  lam: 0.8
  seed: 1
  crush: {mu_s: 0.3}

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
