import json
import os

import numpy as np
import pandas as pd
import pytest

from bcm.io import (atomic_output_dir, load_tessellation, read_parquet_metadata,
                    save_tessellation, write_json, write_parquet)
from bcm.tessellation import generate


def _siblings(path):
    return sorted(p.name for p in path.parent.iterdir() if p.name != path.name)


@pytest.mark.parametrize("lam, pole", [(0.0, "flat"), (0.8, "vertex")])
def test_tessellation_round_trip(tmp_path, lam, pole):
    t = generate(0.01, n_v=200, lam=lam, seed=5, pole=pole)
    path = tmp_path / "tess.parquet"
    save_tessellation(t, path)
    assert _siblings(path) == []  # no temporary file left behind
    u = load_tessellation(path)
    for name in ("vertices", "cell_start", "seeds", "boundary"):
        a, b = getattr(t, name), getattr(u, name)
        assert a.dtype == b.dtype and np.array_equal(a, b)
    for name in ("cell_i", "cell_j", "k_i", "k_j", "p0", "p1", "length", "on_boundary", "is_rim"):
        assert np.array_equal(getattr(t.sides, name), getattr(u.sides, name))
    assert u.params == t.params
    df = pd.read_parquet(path)
    assert list(df.columns) == ["cell", "k", "x", "y"]
    assert df["cell"].dtype == np.int64 and df["k"].dtype == np.int64
    assert len(df) == len(t.vertices)


def test_load_rejects_non_tessellations(tmp_path):
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"a": [1, 2]}).to_parquet(plain)
    with pytest.raises(ValueError, match="plain.parquet"):
        load_tessellation(plain)
    other = tmp_path / "other.parquet"
    write_parquet(pd.DataFrame({"a": [1]}), other, {"kind": "something else"})
    with pytest.raises(ValueError, match="not a bcm tessellation"):
        load_tessellation(other)
    junk = tmp_path / "junk.parquet"
    junk.write_text("not parquet")
    with pytest.raises(ValueError, match="junk.parquet"):
        load_tessellation(junk)


def test_write_parquet_metadata_round_trip(tmp_path):
    path = tmp_path / "data.parquet"
    meta = {"x": 0.1 + 0.2, "tiny": 5e-324, "n": np.int64(3), "arr": np.array([1.5, 2.5]),
            "nested": {"flag": np.bool_(True)}}
    df = pd.DataFrame({"a": np.arange(3), "b": [0.1, 0.2, 0.3]}, index=[10, 11, 12])
    write_parquet(df, path, meta)
    assert _siblings(path) == []
    got = read_parquet_metadata(path)
    assert got == {"x": 0.1 + 0.2, "tiny": 5e-324, "n": 3, "arr": [1.5, 2.5],
                   "nested": {"flag": True}}
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, df.reset_index(drop=True))
    write_parquet(df.iloc[:1], path)  # overwrite in place, without metadata
    assert len(pd.read_parquet(path)) == 1
    with pytest.raises(ValueError, match="data.parquet"):
        read_parquet_metadata(path)


def test_failed_write_leaves_previous_file(tmp_path):
    path = tmp_path / "data.parquet"
    write_parquet(pd.DataFrame({"a": [1]}), path, {"v": 1})
    with pytest.raises(TypeError):
        write_parquet(pd.DataFrame({"a": [2]}), path, {"v": object()})
    with pytest.raises(Exception):
        write_parquet(pd.DataFrame({"a": [object()]}), path, {"v": 2})
    assert read_parquet_metadata(path) == {"v": 1}
    assert _siblings(path) == []


def test_write_json(tmp_path):
    path = tmp_path / "out.json"
    write_json({"b": np.float64(0.1), "a": np.arange(3), "c": {np.int64(2): np.int32(7)}}, path)
    text = path.read_text()
    assert json.loads(text) == {"a": [0, 1, 2], "b": 0.1, "c": {"2": 7}}
    assert text.index('"a"') < text.index('"b"') and '\n  "a": [' in text
    assert _siblings(path) == []


def test_atomic_output_dir_creates_and_replaces(tmp_path):
    path = tmp_path / "run"
    with atomic_output_dir(path) as tmp:
        assert tmp.name == f"run.tmp-{os.getpid()}" and tmp.is_dir() and not path.exists()
        (tmp / "a.txt").write_text("first")
    assert (path / "a.txt").read_text() == "first"
    with atomic_output_dir(path) as tmp:
        (tmp / "b.txt").write_text("second")
        assert (path / "a.txt").exists()  # the old output stays until the new one is complete
    assert sorted(p.name for p in path.iterdir()) == ["b.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_atomic_output_dir_exception_leaves_nothing(tmp_path):
    path = tmp_path / "run"
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output_dir(path) as tmp:
            (tmp / "partial.txt").write_text("x")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_output_dir_exception_keeps_previous(tmp_path):
    path = tmp_path / "run"
    with atomic_output_dir(path) as tmp:
        (tmp / "good.txt").write_text("good")
    with pytest.raises(KeyError):
        with atomic_output_dir(path) as tmp:
            (tmp / "bad.txt").write_text("bad")
            raise KeyError("x")
    assert [p.name for p in path.iterdir()] == ["good.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
