"""The engine still gives the committed figures' crushes bit for bit.

results/PROVENANCE.md names the commit whose engine made the committed figures. A later engine
change keeps them valid only if the paper config's crushes are unchanged: this test crushes the
work-precision disks at μs = 0 and 0.3 with the config's ``side-plastic`` settings as stored in
tests/data/run_engine_reference.json (made by tests/data/make_run_engine_reference.py with that
engine) and requires σp to the last bit, the status, the steps and the sweeps.
"""
import json
from pathlib import Path

import pytest

from bcm.brazilian import CrushParams

REFERENCE = json.loads((Path(__file__).parent / "data" / "run_engine_reference.json").read_text())


def test_the_reference_is_the_configs_side_plastic_crushes():
    from bcm.plan import crush_defaults, load_config

    config = load_config(Path(__file__).resolve().parents[1] / "config" / "config.yaml")
    base = {**crush_defaults(), **config["crush"]}
    assert len(REFERENCE["cases"]) == 10
    for case in REFERENCE["cases"]:
        assert case["params"]["bond_law"] == "side-plastic"
        assert {k: v for k, v in case["params"].items() if k != "mu_s"} == {k: v for k, v in base.items() if k != "mu_s"}
        CrushParams(**case["params"]).validate()


@pytest.mark.parametrize("case", REFERENCE["cases"], ids=lambda c: "nv{n_v}-lam{lam}-s{seed}".format(**c["tessellation"])
                         + f"-mu{c['params']['mu_s']}")
def test_sigma_p_is_bit_identical_to_the_run_engine(case):
    import sys

    sys.path.insert(0, str(Path(__file__).parent / "data"))
    from make_run_engine_reference import outcome

    got = outcome(case["tessellation"], case["params"])
    want = {k: case[k] for k in got}
    assert got == want, f"made at {REFERENCE['made_at_commit']}"
