"""Helpers shared by the accuracy scripts (work–precision and stability)."""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd


def log_to(path):
    """Send stdout/stderr of a script to its Snakemake log file (line-buffered)."""
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        f = open(path, "w", buffering=1)
        sys.stdout = f
        sys.stderr = f


def ensure_parent(*paths):
    for p in paths:
        Path(p).parent.mkdir(parents=True, exist_ok=True)


def to_jsonable(obj):
    from bcm.io import to_builtin

    return to_builtin(obj)


def write_json(obj, path):
    from bcm.io import write_json as wj

    ensure_parent(path)
    wj(obj, path)


def write_table(df: pd.DataFrame, path):
    """CSV or Parquet (by extension), atomically, object columns as strings."""
    from bcm.io import write_parquet

    ensure_parent(path)
    path = Path(path)
    df = df.copy()
    for c in df.columns:
        if df[c].dtype == object:
            df[c] = df[c].map(lambda v: "" if v is None else str(v))
    if path.suffix == ".parquet":
        write_parquet(df, path, {"kind": "accuracy", "columns": list(df.columns)})
    else:
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        df.to_csv(tmp, index=False)
        os.replace(tmp, path)


def _child(fn, args, kwargs, q):
    try:
        q.put(("ok", fn(*args, **kwargs)))
    except BaseException as exc:  # reported to the parent, never swallowed
        q.put(("error", f"{type(exc).__name__}: {exc}"))


def run_with_timeout(fn, args=(), kwargs=None, timeout: float = 900.0):
    """Run ``fn`` in a child process; ("ok", value) | ("error", msg) | ("timeout", msg)."""
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_child, args=(fn, args, kwargs or {}, q))
    t0 = time.perf_counter()
    p.start()
    try:
        out = q.get(timeout=timeout)
    except Exception:
        out = ("timeout", f"no result after {timeout:g} s (killed)")
    p.join(5)
    if p.is_alive():
        p.kill()
        p.join()
    return out[0], out[1], time.perf_counter() - t0


def figure(nrows, ncols, size):
    """A Figure with an Agg canvas (no global pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save_figure(fig, *paths):
    """``fig`` at each path, bit-identical for the same figure (a PDF carries no creation date)."""
    ensure_parent(*paths)
    for p in paths:
        fig.savefig(p, dpi=150, metadata={"CreationDate": None} if str(p).endswith(".pdf") else None)


def fmt(x, spec=".3g"):
    try:
        return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)
    except (TypeError, ValueError):
        return str(x)


def markdown_table(df: pd.DataFrame, floatfmt=".3g") -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(map(str, cols)) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(fmt(r[c], floatfmt) if isinstance(r[c], (float, np.floating)) else str(r[c])
                                       for c in cols) + " |")
    return "\n".join(lines)
