"""Fig 6's legend must not cover any data.

The script is run as Snakemake runs it (a fake `snakemake` object in its globals) on a synthetic
aggregate shaped like the real one: 11 mu_s from 0 to 1, 9 runs each, means rising from ~0.7 to
~15 with a large scatter and a few "no_failure" runs held at 30 sigma_c. The figure is caught at
figlib.save; after a draw, the legend's window extent is compared with every drawn mark in display
coordinates: the markers (as squares of the marker size), the connecting line and every error-bar
and cap segment, and the "failed/total" annotations. Marks clipped to the axes only count inside
the axes.
"""
import runpy
import sys
import types
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.path import Path as MPath  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"


def synthetic_aggregate(seed=6):
    rng = np.random.default_rng(seed)
    rows = []
    for mu in np.round(np.linspace(0.0, 1.0, 11), 1):
        centre = 0.7 * (15 / 0.7) ** mu  # 0.7 at mu_s 0 .. 15 at mu_s 1
        n_censored = 0 if mu < 0.6 else (1 if mu < 0.9 else 2)
        for k in range(9):
            censored = k >= 9 - n_censored
            s = 30.0 if censored else float(centre * rng.lognormal(0.0, 0.6))
            rows.append(dict(run=f"mu{mu:g}_{k}", mu_s_set=float(mu), sample=k,
                             status="no_failure" if censored else "failed", sigma_p_over_sigma_c=s,
                             limit_status="unbounded" if censored else "bounded",
                             limit_sigma_over_sigma_c=np.nan if censored else 1.1 * s,
                             p_sigma_c=1.0e6, tess_lam=0.8, tess_n_v=200))
    return pd.DataFrame(rows)


def _region(artist, box, ax):
    """The part of `box` where `artist` can be seen (clipped artists only inside the axes)."""
    if artist.get_clip_on():
        return Bbox.intersection(box, ax.bbox)
    return box


def _segments_hit(xy, box):
    """Indices i of the segments xy[i]-xy[i+1] of a display-space polyline that meet box."""
    return [i for i, (a, b) in enumerate(zip(xy[:-1], xy[1:]))
            if np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and MPath([a, b]).intersects_bbox(box, filled=False)]


def overlaps(fig, ax, leg):
    """Descriptions of the drawn marks that the legend's box covers (empty list: none)."""
    fig.canvas.draw()
    box = leg.get_window_extent()
    hits = []
    for line in ax.lines:
        region = _region(line, box, ax)
        if region is None:
            continue
        xy = ax.transData.transform(np.asarray(line.get_xydata(), float))
        label = line.get_label()
        if line.get_linestyle() not in ("None", "none", "", " "):
            data = np.asarray(line.get_xydata(), float)
            hits += [f"line {label!r} from {data[i].tolist()} to {data[i + 1].tolist()}" for i in _segments_hit(xy, region)]
        if line.get_marker() not in ("None", "none", "", " ", None):
            r = (line.get_markersize() / 2 + line.get_markeredgewidth()) * fig.dpi / 72
            padded = Bbox.from_extents(region.x0 - r, region.y0 - r, region.x1 + r, region.y1 + r)
            ok = np.all(np.isfinite(xy), axis=1)
            pts = xy[ok]
            inside = ((pts[:, 0] >= padded.x0) & (pts[:, 0] <= padded.x1)
                      & (pts[:, 1] >= padded.y0) & (pts[:, 1] <= padded.y1))
            hits += [f"marker of {label!r} at {p}" for p in np.asarray(line.get_xydata())[ok][inside]]
    for coll in ax.collections:
        assert isinstance(coll, LineCollection), f"unexpected collection {coll!r}"
        region = _region(coll, box, ax)
        if region is None:
            continue
        for seg in coll.get_segments():
            if _segments_hit(coll.get_transform().transform(seg), region):
                hits.append(f"segment {seg.tolist()} of {coll.get_label()!r}")
    for txt in ax.texts:
        if txt.get_visible() and txt.get_window_extent().overlaps(box):
            hits.append(f"annotation {txt.get_text()!r}")
    return hits


@pytest.fixture
def fig6(tmp_path, monkeypatch):
    """Run workflow/scripts/fig6.py on the synthetic aggregate -> (figure, outputs)."""
    data = tmp_path / "fig6.parquet"
    synthetic_aggregate().to_parquet(data)
    out = types.SimpleNamespace(png=str(tmp_path / "fig6.png"), pdf=str(tmp_path / "fig6.pdf"),
                                table=str(tmp_path / "fig6.csv"))
    fake = types.SimpleNamespace(input=types.SimpleNamespace(data=str(data), lib=str(SCRIPTS / "figlib.py")),
                                 output=out, params=types.SimpleNamespace(stats={"ci": 0.95, "n_boot": 100, "seed": 1}),
                                 log=[str(tmp_path / "fig6.log")])
    monkeypatch.setattr(sys, "path", [str(SCRIPTS)] + sys.path)
    import figlib

    caught = []
    original = figlib.save

    def save(fig, smk):
        caught.append(fig)
        original(fig, smk)  # writes png/pdf, then plt.close(fig) detaches the figure's canvas
        FigureCanvasAgg(fig)  # a drawable canvas again, for the extents below

    monkeypatch.setattr(figlib, "save", save)
    with matplotlib.rc_context():
        runpy.run_path(str(SCRIPTS / "fig6.py"), init_globals={"snakemake": fake}, run_name="__main__")
        assert len(caught) == 1
        yield caught[0], out


def legends(fig):
    axes = fig.axes
    found = [a.get_legend() for a in axes if a.get_legend() is not None] + list(fig.legends)
    assert len(found) == 1, f"expected one legend, found {len(found)}"
    return axes[0], found[0]


def test_fig6_legend_covers_no_data(fig6):
    fig, out = fig6
    ax, leg = legends(fig)
    assert len(ax.lines) >= 4 and len(ax.collections) >= 1  # mean line, caps, censored, paper; bars
    hits = overlaps(fig, ax, leg)
    assert not hits, "legend overlaps " + "; ".join(hits[:10]) + (f" ... ({len(hits)} in all)" if len(hits) > 10 else "")


def test_fig6_legend_complete_and_clear_of_axis_labels(fig6):
    fig, out = fig6
    ax, leg = legends(fig)
    labels = [t.get_text() for t in leg.get_texts()]
    assert sorted(labels) == sorted([r"failed runs: mean $\pm$ s.d.", "did not fail (censored: held at least this)",
                                     "paper (Fig. 6 end points)"])
    fig.canvas.draw()
    box = leg.get_window_extent()
    renderer = fig.canvas.get_renderer()
    for t in [ax.xaxis.label, ax.yaxis.label, ax.title] + ax.get_xticklabels() + ax.get_yticklabels():
        if t.get_visible() and t.get_text():
            assert not t.get_window_extent(renderer).overlaps(box), f"legend covers {t.get_text()!r}"
    # the legend lies inside the saved (tight) figure area
    tight = fig.get_tightbbox(renderer).transformed(fig.dpi_scale_trans)
    eps = 0.5  # pixels: the tight box is computed from the same extents, up to rounding
    assert (tight.x0 - eps <= box.x0 and box.x1 <= tight.x1 + eps
            and tight.y0 - eps <= box.y0 and box.y1 <= tight.y1 + eps), (box, tight)


def test_fig6_outputs_written(fig6):
    fig, out = fig6
    for p in (out.png, out.pdf, out.table):
        assert Path(p).stat().st_size > 0
    t = pd.read_csv(out.table)
    assert list(t.mu_s) == pytest.approx(np.round(np.linspace(0, 1, 11), 1))
    assert list(t.n) == [9] * 11
    assert list(t.n_failed) == [9] * 6 + [8] * 3 + [7] * 2
