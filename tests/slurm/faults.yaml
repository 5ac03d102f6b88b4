# Overlay on config/smoke.yaml for the SLURM fault test (tests/test_slurm_cluster.py), with the target
# `fig4 fig5 fig8 --until crush`: three crushes, each on its own tessellation.
#   fig4 (n_v 300): the crush cancelled with scancel while it runs (~10 s of compute)
#   fig8 (n_v 2000): the crush killed at its 1-minute SLURM time limit, which Slurm enforces every
#     30 s, so 60-95 s in (the crush computes for ~2.5 min on an idle core)
#   fig5 (n_v 20, one sigma_c): a crush that completes beside them and is not rerun
fig4: {n_v: 300, lam: [0.8]}
fig5: {sigma_c: [2.0e+6]}
fig8: {n_v: 2000}
