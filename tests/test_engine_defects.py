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
    r, coh, npts, mu = sim.r[:ne], sim.coh_impulse[:ne], sim.npts[:ne], sim.mu[:ne]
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
    capped.s = capped.s.replace(max_sweeps=cap)
    info = capped.step()
    assert not info.converged  # the cap, not the tolerance, ended the solve
    assert _cone_violation(capped) <= 1e-14


def test_broken_bonds_at_peak_are_those_broken_before_the_peak_load():
    """The breaks of a step come from its end velocities, after its load was carried: the bonds
    broken at the peak are those the bond table says broke before the peak step. On this disk
    (n_v = 30, μs = 0) six sides break at the end of the peak step itself."""
    from bcm.brazilian import crush

    res = crush(generate(0.01, n_v=30, lam=0.8, seed=1), CrushParams(mu_s=0.0))
    s = res.summary
    peak = res.series.loc[res.series.step == s["peak_step"]].iloc[0]
    assert peak.broken_now > 0  # the case the count is about
    assert s["broken_bonds_at_peak"] == int(((res.bonds.break_step >= 0) & (res.bonds.break_step < s["peak_step"])).sum())


def test_pre_rupture_snapshot_is_the_state_before_the_fracture_not_before_a_chip():
    """Fig 4's "just before rupture" network is the step before the disk fractures (two large
    fragments). On this disk (point law, n_v = 30, μs = 0.3) a rim chip comes off five steps
    before the fracture: the snapshot is not the state before that chip."""
    from bcm.brazilian import crush

    res = crush(generate(0.01, n_v=30, lam=0.8, seed=1), CrushParams(mu_s=0.3, bond_law="point", snapshots=True))
    s, ser = res.summary, res.series
    first_split = int(ser.step[ser.components > 1].min())
    assert s["fractured"] and first_split < s["fracture_step"]
    pre = res.network[res.network.snapshot == "pre_rupture"]
    assert set(pre.step) == {s["fracture_step"] - 1}


class _Counter:
    """Observer counting the sweeps of every step the crush solves."""

    def __init__(self):
        self.sweeps = 0
        self.steps = 0

    def after_step(self, sim, info):
        self.sweeps += info.sweeps
        self.steps += 1


def test_total_sweeps_counts_the_rewound_steps():
    """A rewind throws away capped steps that were solved: their sweeps are work done, and
    total_sweeps counts every step solved. This disk (point law, n_v = 60, seed 3, μs = 0.3)
    rewinds once."""
    from bcm.brazilian import crush

    count = _Counter()
    res = crush(generate(0.01, n_v=60, lam=0.8, seed=3),
                CrushParams(mu_s=0.3, bond_law="point", post_peak_sweeps=2000, post_peak_start="below_peak",
                            max_stress_ratio=24.0), observer=count)
    s = res.summary
    assert s["post_peak_rewinds"] >= 1 and count.steps > len(res.series)
    assert s["total_sweeps"] == count.sweeps
    assert s["rewound_sweeps"] == count.sweeps - int(res.series.sweeps.sum()) > 0


def test_break_bonds_is_the_one_way_a_bond_breaks():
    """Study code breaking a bond between steps through the engine hook gets the state the step's
    own breaking gives: cohesion gone for good, warm start cleared, components and detection
    updated; the bond table records the imposed break."""
    tess = generate(0.01, n_v=30, lam=0.8, seed=1)
    scene, _ = build(tess, CrushParams(mu_s=0.3))
    sim = scene.compile()
    for _ in range(5):
        sim.step()
    cell = int(sim.bond_a[0])
    around = np.flatnonzero((sim.bond_a == cell) | (sim.bond_b == cell))
    assert sim.n_components == 1 and np.any(sim.bond_r[around] != 0.0)
    sim.break_bonds(around)
    assert sim.n_components == 2 and sim.detect_polygons
    assert not sim.bond_intact[around].any() and np.all(sim.bond_r[around] == 0.0)
    table = sim.bond_table()
    assert set(table.break_mode[around]) == {"imposed"} and set(table.break_step[around]) == {5}
    sim.step()
    assert np.all(sim.bond_of[: sim.ne][sim.bond_of[: sim.ne] >= 0] != around[:, None])  # no bond element left


def test_the_compiled_scene_is_declared_and_its_settings_read_only():
    """Simulation takes exactly the declared scene fields, has every per-step attribute before the
    first step, and its resolved settings change only by replacement."""
    from bcm.simulation import SCENE_FIELDS, Simulation

    tess = generate(0.01, n_v=30, lam=0.8, seed=1)
    scene, _ = build(tess, CrushParams())
    sim = scene.compile()
    for name in list(SCENE_FIELDS) + ["pos_m", "ang_m", "labels", "n_bond_elements", "ne", "bond_intact"]:
        assert hasattr(sim, name), name
    with pytest.raises(AttributeError, match="read-only"):
        sim.s.max_sweeps = 5
    s2 = sim.s.replace(max_sweeps=5)
    assert s2.max_sweeps == 5 and sim.s.max_sweeps == CrushParams().max_sweeps
    arrays = {k: getattr(sim, k) for k in SCENE_FIELDS}
    with pytest.raises(TypeError, match="missing fields \\['pos'\\]"):
        Simulation({k: v for k, v in arrays.items() if k != "pos"}, sim.s)
    with pytest.raises(TypeError, match="unknown fields \\['labels'\\]"):
        Simulation({**arrays, "labels": None}, sim.s)
