"""The worked scene of docs/scenes.md does what the page says: the bonded stack rests under its
30 N/m pull, and its bond breaks in shear at μs (N + σc L), the closed form the page gives.

N = ρ g (the upper unit block's weight per unit depth), L = 1 m. The pull acts at the upper
block's centroid, so the side's two normal forces differ but their sum stays N, and the side's
shear bound is μs (f1n + f2n + σc L). Tipping needs a pull of at least N (the block's half width
times N over its half height), and the lower block slides on the floor only above μ·2N: both far above
the bond's bound, so the bond's shear failure is the first event. 3 % either side of the bound.
"""
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from bcm.scenes import Scene, load_scene
from bcm.simulation import run_scene

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenes.md"


def doc_yaml():
    blocks = re.findall(r"```yaml\n(.*?)```", DOC.read_text(), flags=re.S)
    assert len(blocks) == 1, "docs/scenes.md holds one YAML scene"
    return blocks[0]


def doc_scene():
    return yaml.safe_load(doc_yaml())


def bound(d):
    weight = d["density"] * 1.0 * -d["gravity"][1]  # unit square, N/m
    return d["material"]["mu_s"] * (weight + d["material"]["sigma_c"] * 1.0), weight


def test_doc_scene_file_loads_and_rests(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(doc_yaml())
    scene = load_scene(path)
    sim = scene.compile()
    _, bodies, bonds, _ = run_scene(sim, scene.steps)
    assert len(bonds) == 1 and bool(bonds.intact.iloc[0])
    v = bodies.loc[bodies.kind == "polygon", ["vx", "vy", "omega"]].to_numpy()
    assert np.max(np.abs(v)) < 1e-9, v
    # at rest: the bond carries the whole pull in shear, the floor the whole weight of both
    fx, fy = sim.wall_force(2)[:2]
    d = doc_scene()
    assert abs(fx) == pytest.approx(30.0, rel=1e-6) and fy == pytest.approx(2 * bound(d)[1], rel=1e-6)


@pytest.mark.parametrize("factor, breaks", [(0.97, False), (1.03, True)])
def test_doc_scene_bond_breaks_at_its_shear_bound(factor, breaks):
    d = doc_scene()
    threshold, _ = bound(d)
    d["controls"] = {1: {"kind": "force", "force": [factor * threshold, 0.0, 0.0]}}
    d["steps"] = 30
    scene = Scene.from_dict(d)
    sim = scene.compile()
    _, bodies, bonds, _ = run_scene(sim, scene.steps)
    assert bool(bonds.intact.iloc[0]) is not breaks, (factor, bonds)
    if breaks:
        assert bonds.break_mode.iloc[0] == "shear"
        assert bodies.vx.iloc[1] > 0 and abs(bodies.vx.iloc[0]) < 1e-9  # the upper block slides off
    else:
        assert np.max(np.abs(bodies[["vx", "vy", "omega"]].to_numpy()[:2])) < 1e-9
