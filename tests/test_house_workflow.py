"""The workflow's joints with the engine and the benchmarks: one crush plan (bcm/plan.py), made
without importing the engine's numerics, the same for `snakemake` and benchmarks/bench_crush.py;
and the workflow tests, which need Snakemake and say so."""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import snakemake  # noqa: F401  (a declared test dependency: without it, fail at collection, not skip)
from conftest import copy_project

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
CONFIGS = {"config": ["config/config.yaml"], "smoke": ["config/config.yaml", "config/smoke.yaml"]}
# the modules that hold the numerics: planning must need none of them
NUMERICS = ("numba", "bcm.simulation", "bcm.solver", "bcm.contacts", "bcm.geometry")


def dry_run(wf, *args, env=None):
    """snakemake -n -c2 in the project copy ``wf`` -> (returncode, output)."""
    env = dict(os.environ if env is None else env, SNAKEMAKE_OUTPUT_CACHE=str(wf / ".cache" / "snakemake"))
    p = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-c2", *args], cwd=wf, env=env,
                       capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def configfile_args(name):
    return ["--configfile", *CONFIGS[name][1:]] if len(CONFIGS[name]) > 1 else []


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    wf = tmp_path_factory.mktemp("plan")
    copy_project(wf)
    return wf


@pytest.mark.parametrize("name", CONFIGS)
def test_benchmark_prices_the_crushes_the_workflow_plans(project, name):
    """benchmarks/bench_crush.py prices exactly the crushes `snakemake` runs for the figures, each
    on its disk with the tessellation's n_v (from d0 by the polygon's area, as generate() does)."""
    import bench_crush

    from bcm.plan import Plan, load_config
    from bcm.tessellation import disk_size

    config = load_config(*(REPO / p for p in CONFIGS[name]))
    priced = bench_crush.planned_crushes(config)
    rc, out = dry_run(project, "figures", *configfile_args(name))
    assert rc == 0, out[-3000:]
    planned = re.findall(r"^\s+output: results/crush/(\S+?)/run\.summary\.json", out, re.M)
    assert len(planned) == len(set(planned)) and planned
    assert sorted(priced.run) == sorted(planned)  # each once
    assert set(priced.figure) <= {"fig4", "fig5", "fig6", "fig7", "fig8", "fig9"}  # fig1 has no crush
    tess = Plan(config).tess
    for tid, n_v in priced.groupby("tess").n_v.first().items():
        spec = tess[tid]
        want = spec["n_v"] if spec["n_v"] is not None else disk_size(
            spec["d"], d0=spec["d0"], boundary_sides=spec["boundary_sides"], pole=spec["pole"])[2]
        assert n_v == want, tid


PLAN_DUMP = """
import json, sys
for name in {numerics!r}:
    sys.modules[name] = None  # importing it raises ImportError
from bcm.plan import Plan, load_config
out = {{}}
for name, paths in {configs!r}.items():
    plan = Plan(load_config(*paths))
    out[name] = {{"runs": plan.runs, "tess": plan.tess, "limits": plan.limits,
                 "n_v": {{t: int(plan.n_v(t)) for t in plan.tess}}}}
print(json.dumps(out))
"""


def test_plan_needs_no_engine_and_equals_the_engines():
    """With Numba and the engine's numerical modules unimportable, bcm.plan still plans every
    crush, with the same CrushParams defaults and cell counts as the real engine gives."""
    import bcm.brazilian  # noqa: F401  (so that this process's plan reads the real engine)
    import bcm.tessellation  # noqa: F401
    from bcm.plan import Plan, load_config

    configs = {name: [str(REPO / p) for p in paths] for name, paths in CONFIGS.items()}
    p = subprocess.run([sys.executable, "-c", PLAN_DUMP.format(numerics=NUMERICS, configs=configs)], cwd=REPO,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    without = json.loads(p.stdout)
    for name, paths in configs.items():
        plan = Plan(load_config(*paths))
        assert without[name]["runs"] == plan.runs and without[name]["tess"] == plan.tess
        assert without[name]["limits"] == plan.limits
        assert without[name]["n_v"] == {t: int(plan.n_v(t)) for t in plan.tess}


def test_planning_imports_no_engine_module():
    """Planning (the CrushParams defaults, a disk's cell count, a whole plan) imports neither Numba
    nor any engine module; the engine imported afterwards in the same process is the real one."""
    code = (
        "import sys\n"
        "import bcm.plan\n"
        "bcm.plan.crush_defaults(); bcm.plan.disk_size(0.01, d0=0.001)\n"
        "bcm.params.CrushParams(mu_s=0.5).validate()\n"
        "loaded = sorted(n for n in sys.modules if n == 'numba' or n.startswith('numba.') or n.startswith('bcm.'))\n"
        "assert loaded == ['bcm.disk', 'bcm.params', 'bcm.plan'], loaded\n"
        "import bcm.brazilian\n"
        "from bcm import solver\n"
        "assert hasattr(solver.nlgs, 'py_func') and bcm.brazilian.CrushParams is bcm.plan.CrushParams\n"
    )
    p = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]


def test_dry_run_needs_no_engine(tmp_path):
    """`snakemake -n` plans the whole chain when the engine cannot be imported at all: Numba
    missing and every numerical module raising on import. Only the jobs need the engine."""
    wf = tmp_path / "wf"
    wf.mkdir()
    copy_project(wf)
    for name in NUMERICS[1:]:
        (wf / f"{name.replace('.', '/')}.py").write_text('raise ImportError("a broken engine module")\n')
    shadow = tmp_path / "shadow" / "numba"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text('raise ImportError("numba is not installed")\n')
    env = dict(os.environ, PYTHONPATH=str(shadow.parent))
    rc, out = dry_run(wf, *configfile_args("smoke"), env=env)
    assert rc == 0, out[-3000:]
    assert re.search(r"^crush\s+39$", out, re.M), out[-3000:]


def test_workflow_tests_fail_without_snakemake(tmp_path):
    """Snakemake is a declared test dependency: without it the workflow tests fail at collection,
    naming it, instead of skipping silently."""
    shadow = tmp_path / "snakemake"
    shadow.mkdir()
    (shadow / "__init__.py").write_text('raise ImportError("snakemake is not installed (hidden by the test)")\n')
    path = [d for d in os.environ.get("PATH", "").split(os.pathsep)
            if d and not shutil.which("snakemake", path=d)]
    env = dict(os.environ, PYTHONPATH=str(tmp_path), PATH=os.pathsep.join(path))
    p = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                        "tests/test_workflow.py", "tests/test_faults.py"], cwd=REPO, env=env,
                       capture_output=True, text=True)
    out = p.stdout + p.stderr
    assert p.returncode != 0 and "skipped" not in out, out[-3000:]
    assert out.count("snakemake is not installed (hidden by the test)") >= 2, out[-3000:]
