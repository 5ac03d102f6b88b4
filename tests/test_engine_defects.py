"""Defects of the engine and the crush loop, each pinned by a test that failed before its fix."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from bcm.brazilian import CrushParams, build
from bcm.tessellation import generate


def _cone_violation(sim):
    """Largest distance outside the shifted Coulomb cone over the last step's elements, relative to
    the largest normal impulse: normal impulse below -c, |tangential| above μs × the normal budget."""
    ne = sim.ne
    r, coh, npts, mu = sim.r[:ne], sim.coh[:ne], sim.npts[:ne], sim.mu[:ne]
    two = npts == 2
    normal = max(float((-(r[:, 0] + coh)).max()), float((-(r[two, 1] + coh[two])).max(initial=-np.inf)))
    budget = np.where(two, r[:, 0] + r[:, 1] + 2.0 * coh, r[:, 0] + coh)
    shear = float((np.abs(r[:, 2]) - mu * budget).max())
    return max(normal, shear) / float(np.abs(r[:, :2]).max())


@pytest.mark.parametrize("cap", [3, 4, 10, 11])
def test_nncg_returns_an_admissible_impulse_at_any_sweep_cap(cap):
    """NNCG stopped by its sweep cap returns a projected sweep output, inside the cone to round-off,
    whether the cap is odd or a multiple of its extrapolation period. Near the peak of an n_v = 100
    disk at μs = 0 (step 440 of ~453), an even cap gave an extrapolated iterate 1e-5 outside."""
    tess = generate(0.01, n_v=100, lam=0.8, seed=1)
    scene, _ = build(tess, CrushParams(mu_s=0.0, accel="nncg"))
    sim = scene.compile()
    for _ in range(440):
        sim.step()
    capped = copy.deepcopy(sim)
    capped.s.max_sweeps = cap
    info = capped.step()
    assert not info.converged  # the cap, not the tolerance, ended the solve
    assert _cone_violation(capped) <= 1e-14
