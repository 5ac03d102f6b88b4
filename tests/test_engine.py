"""Engine safeguards: non-finite state, solver records."""

import numpy as np
import pytest

from bcm.scenes import Control, Material, Scene, SolverSettings, Wall
from bcm.simulation import SimulationError

SQ = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)


def stack():
    return Scene(
        polygons=[SQ, SQ + [0, 1]], material=Material(100.0, 0.5), solver=SolverSettings(dt=1e-3, tol=1e-10),
        walls=[Wall((0, 0), (0, 1), 0.5)], gravity=(0.0, -9.81),
    )


def test_nan_state_stops_with_step_and_contact_named():
    sim = stack().compile()
    sim.step()
    sim.vel[1, 0] = np.nan  # corrupt the upper block
    with pytest.raises(SimulationError, match=r"non-finite impulse at step 1, contact element \d+ \(bodies"):
        sim.step()


def test_every_step_records_solver_state():
    sim = stack().compile()
    for _ in range(5):
        info = sim.step()
        assert info.converged and info.sweeps >= 1 and 0.0 <= info.last_change <= 1e-10
        assert info.n_elements == 3  # one bonded side + two floor points


def test_detection_skipped_while_one_intact_body_and_on_after_a_break():
    """No polygon-polygon detection while all polygons form one intact bonded body."""
    sc = Scene(
        polygons=[SQ, SQ + [1, 0]], material=Material(100.0, 0.5),
        solver=SolverSettings(dt=1e-3, tol=1e-10, break_velocity=1e-6),
        controls={0: Control("fixed"), 1: Control("force", force=(150.0, 0.0, 0.0))},
    )
    sim = sc.compile()
    assert not sim.detect_polygons
    for _ in range(3):
        sim.step()
    assert not sim.bond_intact[0] and sim.detect_polygons


def test_unbonded_neighbours_in_one_bonded_body_are_detected():
    """Two blocks side by side, both bonded to a block on top but not to each other: one bonded
    body, yet the pair's contact must be detected from the first step."""
    top = np.array([[0, 1], [2, 1], [2, 2], [0, 2]], float)
    sc = Scene(polygons=[SQ, SQ + [1, 0], top], material=Material(100.0, 0.5), bonds=[[0, 2], [1, 2]],
               solver=SolverSettings(dt=1e-3, tol=1e-10))
    sim = sc.compile()
    assert sim.n_components == 1 and sim.detect_polygons
    sim.step()
    ne = sim.ne
    pairs = {(int(a), int(b)) for a, b, bo in zip(sim.ea[:ne], sim.eb[:ne], sim.bond_of[:ne]) if bo < 0}
    assert (0, 1) in pairs or (1, 0) in pairs
