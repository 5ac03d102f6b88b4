"""Command-line interface (bcm.cli): outputs, determinism, input errors, entry points.

Crushes use a tiny disk (12 cells, lam 0.5, coarse load step and tolerance):
about half a second each once Numba's cache is warm.
"""

import argparse
import ast
import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import bcm
import bcm.brazilian
import bcm.tessellation
from bcm.brazilian import CrushParams
from bcm.cli import build_parser, flag_of, main
from bcm.io import load_tessellation
from bcm.params import CRUSH
from bcm.simulation import SimulationError

TESS = ["--nv", "12", "--lam", "0.5", "--seed", "3"]
FAST = ["--load-step", "0.02", "--tol", "1e-4"]
SERIES_COLUMNS = {"strain", "sigma_F", "sigma_contacts", "broken", "sweeps", "last_change", "wall_time"}

SCENE = """\
polygons:
  - [[0.0, 0.0], [0.01, 0.0], [0.01, 0.01], [0.0, 0.01]]
  - [[0.01, 0.0], [0.02, 0.0], [0.02, 0.01], [0.01, 0.01]]
material: {sigma_c: 1.0e+6, mu_s: 0.3}
solver: {dt: 1.0e-4, tol: 1.0e-6, max_sweeps: 1000}
walls:
  - {point: [0.0, 0.0], normal: [0.0, 1.0], friction: 0.5}
density: 2500.0
bonds: shared
gravity: [0.0, -9.81]
steps: 20
"""


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _deterministic(series: pd.DataFrame) -> pd.DataFrame:
    return series.drop(columns=["wall_time"])  # the only timing column


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """tessellate, then crush from flags, from the file, and with --plot --snapshots."""
    base = tmp_path_factory.mktemp("cli")
    d = {name: base / name for name in ("tess", "flags", "file", "extra")}
    assert main(["tessellate", *TESS, "--out", str(d["tess"])]) == 0
    assert main(["crush", *TESS, *FAST, "--quiet", "--out", str(d["flags"])]) == 0
    assert main(["crush", "--tessellation", str(d["tess"] / "tessellation.parquet"), *FAST,
                 "--quiet", "--out", str(d["file"])]) == 0
    assert main(["crush", *TESS, *FAST, "--quiet", "--plot", "--snapshots",
                 "--out", str(d["extra"])]) == 0
    return d


def test_tessellate_outputs(runs, capsys):
    out = runs["tess"]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "tessellation.parquet"]
    assert not list(out.parent.glob("*.tmp-*"))
    tess = load_tessellation(out / "tessellation.parquet")
    s = json.loads((out / "summary.json").read_text())
    assert s["n_cells"] == tess.n_cells == 12
    assert s["n_sides"] == len(tess.sides)
    assert s["n_short_sides"] == tess.params["n_short_sides"]
    assert s["min_side_over_d0"] == tess.params["min_side_over_d0"] > 0
    assert s["params"] == tess.params
    assert s["params"]["lam"] == 0.5 and s["params"]["seed"] == 3 and s["params"]["d"] == 0.01
    assert s["version"] == bcm.__version__


def test_tessellate_stdout_line(tmp_path, capsys):
    code, out, err = _run(capsys, "tessellate", "--d0", "0.004", "--lam", "0.3",
                          "--boundary-sides", "16", "--pole", "vertex", "--out", tmp_path / "t")
    assert code == 0, err
    assert out.startswith("tessellation: ") and out.count("\n") == 1
    assert "cells" in out and "sides" in out and out.rstrip().endswith(str(tmp_path / "t"))
    p = load_tessellation(tmp_path / "t" / "tessellation.parquet").params
    assert p["boundary_sides"] == 16 and p["pole"] == "vertex" and p["lam"] == 0.3


def test_crush_outputs_and_summary(runs):
    out = runs["flags"]
    assert sorted(p.name for p in out.iterdir()) == [
        "bonds.parquet", "series.parquet", "summary.json", "tessellation.parquet"]
    series = pd.read_parquet(out / "series.parquet")
    assert SERIES_COLUMNS <= set(series.columns)
    s = json.loads((out / "summary.json").read_text())
    assert math.isfinite(s["sigma_p"]) and s["sigma_p"] > 0
    assert s["sigma_p"] == series.sigma_F.max()
    assert s["version"] == bcm.__version__
    assert set(s["params"]) == {f.name for f in dataclasses.fields(CrushParams)}
    assert s["params"]["load_step"] == 0.02 and s["params"]["tol"] == 1e-4
    assert s["params"] == {**dataclasses.asdict(CrushParams()), "load_step": 0.02, "tol": 1e-4}
    bonds = pd.read_parquet(out / "bonds.parquet")
    assert len(bonds) == s["bonds"] and (~bonds.intact).sum() == s["broken_bonds"]
    tess = load_tessellation(out / "tessellation.parquet")
    assert tess.params == s["tessellation"]


def test_crush_is_deterministic_from_flags_and_from_file(runs):
    a = pd.read_parquet(runs["flags"] / "series.parquet")
    b = pd.read_parquet(runs["file"] / "series.parquet")
    c = pd.read_parquet(runs["extra"] / "series.parquet")
    pd.testing.assert_frame_equal(_deterministic(a), _deterministic(b), check_exact=True)
    # recording snapshots does not perturb the run
    pd.testing.assert_frame_equal(_deterministic(a), _deterministic(c), check_exact=True)
    ta = load_tessellation(runs["flags"] / "tessellation.parquet")
    tb = load_tessellation(runs["tess"] / "tessellation.parquet")
    assert np.array_equal(ta.vertices, tb.vertices) and ta.params == tb.params
    sa = json.loads((runs["flags"] / "summary.json").read_text())
    sb = json.loads((runs["file"] / "summary.json").read_text())
    assert sa["sigma_p"] == sb["sigma_p"] and sa["params"] == sb["params"]
    assert sb["tessellation_file"].endswith("tessellation.parquet")


def test_plot_and_snapshots(runs):
    out = runs["extra"]
    png = (out / "stress_strain.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    net = pd.read_parquet(out / "network.parquet")
    assert len(net) > 0 and {"snapshot", "kind", "fn1", "ft"} <= set(net.columns)
    assert "peak" in set(net.snapshot)


def test_crush_stdout_line_and_progress(tmp_path, capsys):
    code, out, err = _run(capsys, "crush", *TESS, *FAST, "--mu", "0.4", "--max-steps", "30",
                          "--out", tmp_path / "c")
    assert code == 0, err
    assert out.startswith("sigma_p = ") and out.count("\n") == 1
    for piece in ("Pa (sigma_p/sigma_c = ", "at strain", "bonds broken", "fragments",
                  "non-converged steps", f"-> {tmp_path / 'c'}"):
        assert piece in out
    assert "status max_steps" in out  # stopped by --max-steps before failure
    assert "step" in err and "sigma/sigma_c" in err  # progress bar on stderr
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert s["params"]["mu_s"] == 0.4 and s["params"]["max_steps"] == 30 and s["n_steps"] == 30


def test_every_crush_param_has_a_flag(capsys):
    code, out, _ = _run(capsys, "crush", "--help")
    assert code == 0
    for f in dataclasses.fields(CrushParams):
        assert flag_of(f.name) in out, f.name
    assert "--mu" in out and "--tessellation" in out and "--plot" in out and "--quiet" in out


def _options(command):
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a for a in sub.choices[command]._actions}


def test_crush_flags_take_choices_and_defaults_from_the_table():
    actions = _options("crush")
    for f in dataclasses.fields(CrushParams):
        spec, action = CRUSH[f.name], actions[f.name]
        assert action.choices == spec.choices, f.name  # every enumerated flag: argparse checks it
        if spec.choices is None and spec.bounds():
            assert spec.bounds() in action.help, f.name
    limit = _options("limit")
    for name in ("sigma_c", "mu_s", "platen_friction"):
        assert f"default: {getattr(CrushParams, name):g}" in limit[name].help, name


@pytest.mark.parametrize("flag, valid", [("--order", "'interleaved', 'storage'"), ("--accel", "'none', 'nncg'"),
                                         ("--norm", "'bound', 'quad'")])
def test_bad_enumerated_flag_is_a_usage_error_naming_the_valid_values(tmp_path, capsys, monkeypatch, flag, valid):
    def forbidden(*args, **kwargs):
        raise AssertionError("computation started despite bad input")

    monkeypatch.setattr(bcm.tessellation, "generate", forbidden)
    code, out, err = _run(capsys, "crush", *TESS, flag, "sorted", "--out", tmp_path / "o")
    assert code == 2 and out == "" and err.startswith("usage: bcm crush")
    assert f"error: argument {flag}: invalid choice: 'sorted' (choose from {valid})" in err


def test_post_peak_sweeps_flag_takes_auto(tmp_path, monkeypatch):
    seen = {}

    def fake_crush(tess, params, progress=False):
        seen["params"] = params
        raise SimulationError("stop here")

    monkeypatch.setattr(bcm.brazilian, "crush", fake_crush)
    for text, value in (("auto", None), ("2e3", 2000)):
        assert main(["crush", *TESS, "--post-peak-sweeps", text, "--quiet", "--out", str(tmp_path / "o")]) == 1
        assert seen["params"].post_peak_sweeps == value


def test_limit_rejects_a_bad_material_naming_the_flag(tmp_path, capsys, monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("computation started despite bad input")

    monkeypatch.setattr(bcm.tessellation, "generate", forbidden)
    for argv, message in ((["--mu-s", "-1"], "mu_s must be >= 0, got -1.0 (--mu-s)"),
                          (["--sigma-c", "0"], "sigma_c must be > 0, got 0.0 (--sigma-c)")):
        code, out, err = _run(capsys, "limit", *TESS, *argv, "--out", tmp_path / "o")
        assert code == 2 and out == "" and err == f"bcm: error: {message}\n"
    code, _, err = _run(capsys, "limit", "--lam", "0.5")
    assert code == 2 and "give exactly one of --nv and --d0 (or --tessellation FILE)" in err


def test_commands_share_only_public_names():
    """bcm.cli and bcm.cli_limit import nothing private: what they share is in bcm.cli_common."""
    for module in ("cli", "cli_limit", "cli_common"):
        tree = ast.parse((Path(bcm.__file__).parent / f"{module}.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and (node.module or "").startswith("cli"):
                assert module == "cli" or node.module != "cli", (module, node.module)  # no cycle
                assert not any(a.name.startswith("_") for a in node.names), (module, node.module)


@pytest.mark.parametrize("command, units", [
    ("tessellate", {"--d ": "m", "--d0": "m"}),
    ("crush", {"--d ": "m", "--d0": "m", "--sigma-c": "Pa", "--density": "kg/m^3", "--dt ": "s"}),
])
def test_help_states_si_units(capsys, monkeypatch, command, units):
    monkeypatch.setenv("COLUMNS", "1000")  # one line per flag
    code, out, _ = _run(capsys, command, "--help")
    assert code == 0
    lines = out.splitlines()
    for flag, unit in units.items():
        line = next(x for x in lines if x.strip().startswith(flag))
        assert f", {unit} " in line or f", {unit};" in line, line


def test_bool_and_optional_flags(tmp_path, monkeypatch):
    seen = {}

    def fake_crush(tess, params, progress=False):
        seen.update(params=params, progress=progress)
        raise SimulationError("stop here")

    monkeypatch.setattr(bcm.brazilian, "crush", fake_crush)
    code = main(["crush", *TESS, "--strict", "--full-curve", "--dt", "2e-8", "--max-sweeps", "5e3",
                 "--loading", "velocity", "--quiet", "--out", str(tmp_path / "o")])
    assert code == 1
    p = seen["params"]
    assert p.strict is True and p.full_curve is True and p.dt == 2e-8
    assert p.max_sweeps == 5000 and isinstance(p.max_sweeps, int) and p.loading == "velocity"
    assert seen["progress"] is False
    main(["crush", *TESS, "--dt", "auto", "--no-strict", "--out", str(tmp_path / "o")])
    assert seen["params"].dt is None and seen["params"].strict is False
    assert seen["progress"] is True


@pytest.mark.parametrize("argv, name", [
    (["tessellate", "--nv", "-5"], "n_v"),
    (["tessellate", "--nv", "12", "--lam", "1.5"], "lam"),
    (["tessellate", "--nv", "12", "--boundary-sides", "7"], "boundary_sides"),
    (["tessellate", "--lam", "0.5"], "--nv"),
    (["tessellate", "--nv", "12", "--d0", "0.001"], "--nv"),
    (["crush", "--nv", "-5"], "n_v"),
    (["crush", "--nv", "12", "--lam", "1.5"], "lam"),
    (["crush", "--nv", "12", "--mu", "-1"], "mu_s"),
    (["crush", "--nv", "12", "--sigma-c", "0"], "sigma_c"),
    (["crush", "--nv", "12", "--tol", "0"], "tol"),
    (["crush", "--nv", "12", "--dt", "-1"], "dt"),
    (["crush", "--nv", "12", "--density", "nan"], "density"),
    (["crush", "--nv", "12", "--loading", "creep"], "--loading"),
    (["crush", "--nv", "12.5"], "--nv"),
    (["crush", "--tessellation", "no/such/tessellation.parquet"], "--tessellation"),
    (["crush", "--tessellation", "x.parquet", "--nv", "12"], "--tessellation"),
    (["crush"], "--nv"),
    (["crush", "--nv", "12", "--sigma", "1e7"], "--sigma"),  # no abbreviations
])
def test_bad_input_exits_2_before_computing(tmp_path, capsys, monkeypatch, argv, name):
    def forbidden(*args, **kwargs):
        raise AssertionError("computation started despite bad input")

    monkeypatch.setattr(bcm.brazilian, "crush", forbidden)
    if "n_v" not in name and "lam" not in name and "boundary_sides" not in name:
        monkeypatch.setattr(bcm.tessellation, "generate", forbidden)
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, *argv, "--out", out)
    assert code == 2
    assert name in err
    assert "Traceback" not in err and stdout == ""
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_tessellation_file_must_be_a_bcm_tessellation(tmp_path, capsys):
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"a": [1, 2]}).to_parquet(plain)
    code, _, err = _run(capsys, "crush", "--tessellation", plain, "--out", tmp_path / "o")
    assert code == 2 and "plain.parquet" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_validation_message_format(tmp_path, capsys):
    code, _, err = _run(capsys, "crush", "--nv", "12", "--sigma-c", "0", "--out", tmp_path / "o")
    assert code == 2
    assert err.startswith("bcm: error: sigma_c must be > 0") and "(--sigma-c)" in err


def test_missing_out_is_an_argparse_error(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for argv in (["tessellate", "--nv", "12"], ["crush", "--nv", "12"], ["run", "scene.yaml"]):
        code, _, err = _run(capsys, *argv)
        assert code == 2 and "--out" in err and "required" in err
    assert list(tmp_path.iterdir()) == []


def test_out_must_not_be_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep me")
    code, _, err = _run(capsys, "tessellate", "--nv", "12", "--out", f)
    assert code == 2 and "--out" in err and f.read_text() == "keep me"


def test_simulation_error_exits_1_and_leaves_no_output(tmp_path, capsys, monkeypatch):
    def failing(tess, params, progress=False):
        raise SimulationError("non-finite impulse at step 7")

    monkeypatch.setattr(bcm.brazilian, "crush", failing)
    code, _, err = _run(capsys, "crush", *TESS, "--out", tmp_path / "o")
    assert code == 1
    assert err.strip() == "bcm: simulation failed: non-finite impulse at step 7"
    assert list(tmp_path.iterdir()) == []


def test_existing_out_is_replaced_atomically(tmp_path, capsys):
    out = tmp_path / "t"
    out.mkdir()
    (out / "stale.txt").write_text("old")
    code, _, _ = _run(capsys, "tessellate", "--nv", "12", "--out", out)
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "tessellation.parquet"]
    assert [p.name for p in tmp_path.iterdir()] == ["t"]


def test_run_scene(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text(SCENE)
    out = tmp_path / "run"
    code, stdout, err = _run(capsys, "run", scene, "--steps", "15", "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == [
        "bodies.parquet", "bonds.parquet", "series.parquet", "summary.json"]
    assert stdout.startswith("run: 15 steps") and stdout.count("\n") == 1
    assert "step 15/15" in err
    series = pd.read_parquet(out / "series.parquet")
    assert len(series) == 15 and {"sweeps", "kinetic_energy", "broken"} <= set(series.columns)
    bodies = pd.read_parquet(out / "bodies.parquet")
    assert list(bodies.kind) == ["polygon", "polygon", "wall"]
    bonds = pd.read_parquet(out / "bonds.parquet")
    assert len(bonds) == 1 and bool(bonds.intact.iloc[0])  # the shared side is bonded
    s = json.loads((out / "summary.json").read_text())
    assert s["steps"] == 15 and s["bonds"] == 1 and s["version"] == bcm.__version__
    # the squares rest on the floor: they have not sunk into it
    assert np.all(bodies.y[:2] > 0.005 - 1e-6)
    # default number of steps is the scene's
    code, stdout, _ = _run(capsys, "run", scene, "--quiet", "--out", tmp_path / "run2")
    assert code == 0 and stdout.startswith("run: 20 steps")


@pytest.mark.parametrize("edit, name", [
    (lambda t: t + "colour: red\n", "colour"),
    (lambda t: t.replace("mu_s: 0.3", "mu_s: 0.3, mu_k: 0.2"), "mu_k"),
    (lambda t: t.replace("sigma_c: 1.0e+6", "sigma_c: -1.0"), "sigma_c"),
    (lambda t: t.replace("steps: 20", "steps: 20\nsteps_typo: [1"), "scene file"),
    (lambda t: t.replace("[0.02, 0.0], [0.02, 0.01]", "[0.02, 0.01], [0.02, 0.0]"), "polygons[1]"),
])
def test_run_bad_scene_exits_2(tmp_path, capsys, edit, name):
    scene = tmp_path / "scene.yaml"
    scene.write_text(edit(SCENE))
    out = tmp_path / "run"
    code, stdout, err = _run(capsys, "run", scene, "--out", out)
    assert code == 2, err
    assert err.startswith("bcm: error: ") and name in err and "Traceback" not in err
    assert not out.exists()


def test_run_missing_scene(tmp_path, capsys):
    code, _, err = _run(capsys, "run", tmp_path / "nope.yaml", "--out", tmp_path / "o")
    assert code == 2 and "nope.yaml" in err and not (tmp_path / "o").exists()


def test_no_command_prints_help(capsys):
    code, _, err = _run(capsys)
    assert code == 2 and "tessellate" in err and "crush" in err


def _console_script() -> str:
    found = shutil.which("bcm")
    if found:
        return found
    candidate = Path(sys.executable).with_name("bcm")
    if candidate.exists():
        return str(candidate)
    pytest.skip("console script 'bcm' is not installed")


def test_console_script_and_python_m():
    env = {**os.environ, "COLUMNS": "100"}
    for cmd in ([_console_script(), "--help"], [sys.executable, "-m", "bcm", "crush", "--help"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert "usage: bcm" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "bcm", "tessellate", "--nv", "-5", "--out", "x"],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2 and proc.stderr.startswith("bcm: error: n_v")
