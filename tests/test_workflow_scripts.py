"""The workflow's scripts outside Snakemake: what they do when the engine fails."""
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[1]


def test_crush_script_restores_stderr_when_the_crush_raises(tmp_path, monkeypatch):
    """crush.py sends the engine's progress lines to the job's log through sys.stderr. When the
    crush raises, the traceback must reach the job's own stderr: sys.stderr is restored, not left
    pointing at the (closed) log file."""
    import bcm.brazilian
    from bcm.io import save_tessellation
    from bcm.tessellation import generate

    tess = generate(0.01, n_v=10, lam=0.8, seed=1)
    tpath = tmp_path / "t.parquet"
    save_tessellation(tess, tpath)

    def boom(*args, **kwargs):
        raise RuntimeError("engine failure")

    monkeypatch.setattr(bcm.brazilian, "crush", boom)
    run = {"crush": {}, "tessellation": {"lam": tess.params["lam"], "seed": tess.params["seed"]}}
    snakemake = SimpleNamespace(
        input=SimpleNamespace(tess=str(tpath), engine=[str(REPO / "bcm" / "__init__.py")]),
        params=SimpleNamespace(run=run),
        output=[str(tmp_path / f"run.{x}") for x in ("summary.json", "series.parquet", "network.parquet", "bonds.parquet")],
        log=[str(tmp_path / "crush.log")],
    )
    keep = sys.stderr
    try:
        with pytest.raises(RuntimeError, match="engine failure"):
            runpy.run_path(str(REPO / "workflow/scripts/crush.py"), init_globals={"snakemake": snakemake})
        assert sys.stderr is sys.__stderr__ and not sys.stderr.closed
        sys.stderr.write("")  # usable: a closed log file would raise ValueError here
    finally:
        sys.stderr = keep
    assert not any((tmp_path / f"run.{x}").exists() for x in ("summary.json", "series.parquet"))
