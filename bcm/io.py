"""Atomic file output and the Parquet format of tessellations.

Every writer here is atomic: it writes a temporary sibling (same directory,
hence same filesystem) and moves it into place with ``os.replace``, so an
interrupted run never leaves a truncated file under the final name.

bcm metadata travels as JSON in the Parquet schema metadata under the key
``b"bcm"``.  JSON floats are written with ``repr``, which round-trips every
finite float64 exactly.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from bcm.tessellation import Tessellation

META_KEY = b"bcm"
_TESSELLATION_KIND = "bcm.tessellation"


def to_builtin(obj):
    """Recursively convert numpy scalars/arrays (and tuples) to plain Python for JSON; NaN/inf become None."""
    if isinstance(obj, dict):
        return {to_builtin(k): to_builtin(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_builtin(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_builtin(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None  # JSON has no NaN/inf: "not available" is null
    return obj


def _dumps(obj, **kwargs) -> str:
    return json.dumps(to_builtin(obj), allow_nan=False, **kwargs)


@contextlib.contextmanager
def _atomic_file(path):
    """Yield a temporary path beside ``path``; move it onto ``path`` on clean exit."""
    path = Path(path)
    # A unique name rather than mkstemp, so the file gets the usual umask permissions.
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def _write_table(table: pa.Table, path, metadata: dict | None) -> None:
    if metadata is not None:
        schema_meta = dict(table.schema.metadata or {})
        schema_meta[META_KEY] = _dumps(metadata).encode()
        table = table.replace_schema_metadata(schema_meta)
    with _atomic_file(path) as tmp:
        pq.write_table(table, tmp)


def write_parquet(df: pd.DataFrame, path, metadata: dict | None = None) -> None:
    """Write ``df`` (index dropped) to Parquet atomically, ``metadata`` as JSON under ``b"bcm"``."""
    _write_table(pa.Table.from_pandas(df, preserve_index=False), path, metadata)


def read_parquet_metadata(path) -> dict:
    """The bcm metadata dict of a Parquet file; ``ValueError`` naming ``path`` if there is none."""
    try:
        meta = pq.read_schema(path).metadata or {}
    except pa.ArrowInvalid as exc:
        raise ValueError(f"{os.fspath(path)!r} is not a Parquet file: {exc}") from exc
    if META_KEY not in meta:
        raise ValueError(f"{os.fspath(path)!r} has no bcm metadata (schema key b'bcm')")
    return json.loads(meta[META_KEY])


def save_tessellation(tess: Tessellation, path) -> None:
    """Save ``tess`` to Parquet: one row per cell vertex (``cell``, ``k``, ``x``, ``y`` in m).

    Seeds, boundary polygon and params go to the schema metadata (exact JSON
    floats); ``sides`` is not stored, it is recomputed on load.
    """
    counts = np.diff(tess.cell_start)
    cell = np.repeat(np.arange(tess.n_cells, dtype=np.int64), counts)
    table = pa.table({
        "cell": cell,
        "k": np.arange(len(cell), dtype=np.int64) - tess.cell_start[cell],
        "x": tess.vertices[:, 0],
        "y": tess.vertices[:, 1],
    })
    _write_table(table, path, {"kind": _TESSELLATION_KIND, "seeds": tess.seeds,
                               "boundary": tess.boundary, "params": tess.params})


def load_tessellation(path) -> Tessellation:
    """Load a tessellation written by :func:`save_tessellation` (bit-exact round trip)."""
    meta = read_parquet_metadata(path)
    if meta.get("kind") != _TESSELLATION_KIND:
        raise ValueError(f"{os.fspath(path)!r} is not a bcm tessellation "
                         f"(metadata kind {meta.get('kind')!r})")
    table = pq.read_table(path, columns=["cell", "k", "x", "y"])
    cell = table["cell"].to_numpy().astype(np.int64)
    k = table["k"].to_numpy().astype(np.int64)
    seeds = np.array(meta["seeds"], dtype=np.float64).reshape(-1, 2)
    cell_start = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=len(seeds)))])
    if len(cell_start) != len(seeds) + 1 or np.any(np.diff(cell) < 0) \
            or not np.array_equal(k, np.arange(len(cell)) - cell_start[cell]):
        raise ValueError(f"{os.fspath(path)!r}: rows must be ordered by (cell, k) with "
                         f"k = 0, 1, ... in each of the {len(seeds)} cells")
    return Tessellation(
        vertices=np.column_stack([table["x"].to_numpy(), table["y"].to_numpy()]),
        cell_start=cell_start,
        seeds=seeds,
        boundary=np.array(meta["boundary"], dtype=np.float64).reshape(-1, 2),
        params=meta["params"],
    )


def write_json(obj, path) -> None:
    """Write ``obj`` as JSON atomically (``indent=2``, ``sort_keys=True``, numpy converted)."""
    text = _dumps(obj, indent=2, sort_keys=True) + "\n"
    with _atomic_file(path) as tmp:
        Path(tmp).write_text(text)


@contextlib.contextmanager
def atomic_output_dir(path):
    """Build a directory atomically: yield ``Path(path + ".tmp-<pid>")``, rename it to ``path``.

    On clean exit an existing ``path`` is moved aside, the new directory moved
    into place, and the old one deleted.  On an exception the temporary
    directory is removed and any previous ``path`` is left untouched.
    """
    path = Path(path)
    tmp = Path(f"{path}.tmp-{os.getpid()}")
    if tmp.exists():  # left over by a crashed run of a process with the same pid
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if path.exists():
        old = Path(f"{path}.old-{os.getpid()}")
        if old.exists():
            shutil.rmtree(old)
        os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old)
    else:
        os.replace(tmp, path)
