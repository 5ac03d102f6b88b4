"""workflow/scripts/provenance.py on a hand-made run: segments, the engine check, CPU hours."""
import os
import runpy
import subprocess
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest
from conftest import md_table_rows

REPO = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t", GIT_COMMITTER_EMAIL="t@t")


def _git(cwd, *args):
    return subprocess.run(["git", *args], cwd=cwd, env=ENV, check=True, capture_output=True, text=True).stdout.strip()


@pytest.fixture
def run(tmp_path, monkeypatch):
    tree = tmp_path / "tree"
    (tree / "bcm").mkdir(parents=True)
    _git(tree, "init", "-q")
    (tree / "bcm" / "solver.py").write_text("A = 1\n")
    (tree / "README.md").write_text("r\n")
    _git(tree, "add", ".")
    _git(tree, "commit", "-qm", "a")
    old = _git(tree, "rev-parse", "--short", "HEAD")
    (tree / "bcm" / "solver.py").write_text("A = 2\n")
    _git(tree, "commit", "-qam", "engine")
    mid = _git(tree, "rev-parse", "--short", "HEAD")
    (tree / "README.md").write_text("r2\n")
    _git(tree, "commit", "-qam", "docs only")
    head = _git(tree, "rev-parse", "--short", "HEAD")
    seg = tmp_path / "segments.tsv"
    seg.write_text("commit\tstart\tend\twall_s\trc\tjobs_finished\targs\n"
                   f"{old}\t2026-01-01T00:00:00Z\t2026-01-01T01:00:00Z\t3600\t0\t10\tlevers fig6\n"
                   f"{mid}\t2026-01-02T00:00:00Z\t2026-01-02T02:00:00Z\t7200\t-15\t20\tlevers fig6\n"
                   f"{head}+dirty\t2026-01-03T00:00:00Z\t2026-01-03T00:30:00Z\t1800\t0\t5\tall\n"
                   "deadbee\t2026-01-04T00:00:00Z\t2026-01-04T00:06:00Z\t360\t0\t1\tall\n")
    data = tmp_path / "data"
    data.mkdir()
    pd.DataFrame(dict(figure=["fig6", "fig7"], crushes=[3, 2], process_cpu_hours=[1.5, 0.25])).to_csv(
        data / "run_cost.csv", index=False)
    pd.DataFrame(dict(run=["a", "b", "c"])).to_parquet(data / "fig6.parquet")
    pd.DataFrame(dict(run=["d", "e"])).to_parquet(data / "fig7.parquet")
    # the reference crushes are figure crushes; two lever crushes are not (one listed twice)
    pd.DataFrame(dict(run=["d", "e"], cpu_time=[100.0, 100.0], wall_time=[1.0, 1.0])).to_parquet(
        data / "fig7_lever_reference.parquet")
    pd.DataFrame(dict(run=["x", "y"], cpu_time=[1800.0, 900.0], wall_time=[1.0, 1.0])).to_parquet(
        data / "fig7_lever_lever.parquet")
    pd.DataFrame(dict(run=["y"], cpu_time=[900.0], wall_time=[1.0])).to_parquet(data / "fig9_lever_lever.parquet")
    out = tmp_path / "run_provenance.md"
    snakemake = SimpleNamespace(
        input=SimpleNamespace(run_cost=str(data / "run_cost.csv"),
                              figures=[str(data / "fig6.parquet"), str(data / "fig7.parquet")],
                              levers=[str(data / f) for f in ("fig7_lever_reference.parquet", "fig7_lever_lever.parquet",
                                                              "fig9_lever_lever.parquet")]),
        params=SimpleNamespace(segments=str(seg), engine=["bcm/solver.py"], versions={"python": "3.11.7", "numba": "0.68"},
                               cache="/cache/snakemake"),
        output=[str(out)],
    )
    monkeypatch.chdir(tree)
    runpy.run_path(str(REPO / "workflow/scripts/provenance.py"), init_globals={"snakemake": snakemake})
    return out.read_text(), dict(old=old, mid=mid, head=head)


def test_build_commit_and_versions(run):
    text, c = run
    assert f"| built at commit | {c['head']} |" in text
    assert "| versions (in every crush's cache key) | python 3.11.7, numba 0.68 |" in text
    assert "`/cache/snakemake`" in text


def test_each_segment_with_its_engine_check(run):
    text, c = run
    rows = md_table_rows(text, "| # | commit | engine as this tree's |")
    assert [r[1] for r in rows] == [c["old"], c["mid"], f"{c['head']}+dirty", "deadbee"]
    assert rows[0][2] == "no: bcm/solver.py"  # a segment on another engine is named
    assert rows[1][2] == "yes"  # a later docs-only commit keeps the engine
    assert rows[2][2] == "yes; the segment's tree had uncommitted changes"
    assert rows[3][2].startswith("unknown (commit deadbee")
    assert rows[1][5:] == ["2.00", "-15", "20", "levers fig6"]
    assert "In all: 4 segments, 3.60 h of wall time." in text


def test_cpu_hours_per_figure_and_the_lever_only_crushes(run):
    text, _ = run
    rows = {r[0]: r for r in md_table_rows(text, "| figure | crushes | CPU h |")}
    assert rows["fig6"][1:] == ["3", "1.50"] and rows["fig7"][1:] == ["2", "0.25"]
    assert rows["lever validation, crushes of no figure"][1:] == ["2", "0.75"]
    assert rows["all"][1:] == ["7", "2.50"]

