# Reduced run of the whole chain (every figure and table) in < 5 min on 2 cores:
#   snakemake -c2 --configfile config/smoke.yaml
# Overlays config/config.yaml (nested keys merge, lists replace). Tiny disks, a coarse load step
# (0.01 sigma_c per step), a looser tolerance (1e-6) and max_stress_ratio 6, so a disk that does not
# fail stops after ~600 steps.
# The numbers are NOT the paper's: this checks the machinery, not the physics.
crush:
  load_step: 0.01
  tol: 1.0e-6
  max_stress_ratio: 6.0
stats:
  n_boot: 300
fig1: {n_v: 40}
fig4: {n_v: 30, crush: {mu_s: 0.0}}
fig5:
  n_v: 20
  sigma_c: [1.0e+6, 1.0e+7]
fig6:
  n_v: 25
  samples: 3
  mu_s: [0.0, 0.5, 1.0]
  lever: {crush: {max_sweeps: 2000}, mu_s: [0.0], adopted: false}
fig7:
  n_v: 30
  lam: [0.0, 0.8]
  samples: 4
  lever: {crush: {max_sweeps: 2000}, adopted: true}
fig8: {n_v: 30, crush: {mu_s: 0.0}}
fig9:
  samples: 3
  const_d:
    d: 0.01
    d0: [1.9e-3, 1.5e-3]
    lam: [0.8, 0.0]
  const_d0:
    d0: 1.5e-3
    d: [0.008, 0.012]
    lam: [0.8]
  crush: {mu_s: 0.0}
  lever: {crush: {max_sweeps: 2000}, adopted: true}

benchmarks: {nv: [20, 40], lam: [0.8, 0.0], other_lam_max_nv: 20, baseline_max_nv: 40, reference_nv: [40], kernel_nv: 100, kernel_sweeps: 100}
# A tiny readings study: every bond law, both poles, the spring and one paper-regime loading.
readings:
  levels:
    bond_law: [side-plastic, side-brittle, point]
    pole: [flat, vertex]
    platen_friction: [0.3]
    regime: [spring, lmgc90_v2e-5]
  regimes:
    lmgc90_v2e-5: {max_steps: 400}
  crush: {max_stress_ratio: 3.0}
  screen: {n_v: 20, samples: 2, mu_s: [0.0, 1.0]}
  headline:
    readings: [{}, {bond_law: side-brittle}]
    fig6: {n_v: 20, samples: 2, mu_s: [0.0, 1.0]}
    fig7: {n_v: 20, samples: 3}
    fig9: {n_v: [15, 25], samples: 2}
