"""figlib.plain_log_ticks: a log axis ticked at 1, 2, 5 × 10^k with plain labels (Fig 9's axes)."""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))
import figlib  # noqa: E402


def visible_labels(axis, lo, hi):
    ticks = axis.get_majorticklocs()
    fmt = axis.get_major_formatter()
    return [fmt(t, i) for i, t in enumerate(ticks) if lo <= t <= hi]


def test_log_axis_labels_are_plain_numbers_at_1_2_5():
    fig, ax = plt.subplots()
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(40, 1100)
    ax.set_ylim(0.9, 6.5)
    figlib.plain_log_ticks(ax.xaxis)
    figlib.plain_log_ticks(ax.yaxis)
    fig.canvas.draw()
    assert visible_labels(ax.xaxis, 40, 1100) == ["50", "100", "200", "500", "1000"]
    assert visible_labels(ax.yaxis, 0.9, 6.5) == ["1", "2", "5"]
    assert all(t.get_text() == "" for t in ax.yaxis.get_minorticklabels())
    plt.close(fig)


def test_a_narrow_log_axis_gets_evenly_spaced_plain_labels():
    fig, ax = plt.subplots()
    ax.set_yscale("log")
    ax.set_ylim(1.15, 1.9)  # holds none of 1, 2, 5
    figlib.plain_log_ticks(ax.yaxis)
    fig.canvas.draw()
    labels = visible_labels(ax.yaxis, 1.15, 1.9)
    assert len(labels) >= 2
    values = [float(x) for x in labels]  # plain numbers, no 10^k
    assert values == sorted(values)
    assert all(len(x) <= 4 for x in labels), labels  # round values (1.2, 1.4 ...), not 1.2000000000000002
    plt.close(fig)
