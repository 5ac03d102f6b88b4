"""Same figure, same bytes: the figure writers (figlib.save for the paper's figures,
accuracy_common.save_figure for the studies') write bit-identical PNG and PDF files when called
twice on the same figure more than a second apart, the resolution of a PDF's creation date."""
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))
import accuracy_common  # noqa: E402
import figlib  # noqa: E402


def draw():
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], [1, 0.5, 2], "o-")
    ax.set_title("σp/σc")
    return fig


def test_figlib_save_writes_the_same_bytes_twice(tmp_path):
    outs = []
    for k in range(2):
        out = SimpleNamespace(png=str(tmp_path / f"a{k}.png"), pdf=str(tmp_path / f"a{k}.pdf"))
        figlib.save(draw(), SimpleNamespace(output=out))
        outs.append(out)
        time.sleep(1.1)
    assert Path(outs[0].png).read_bytes() == Path(outs[1].png).read_bytes()
    assert Path(outs[0].pdf).read_bytes() == Path(outs[1].pdf).read_bytes()


def test_accuracy_save_figure_writes_the_same_bytes_twice(tmp_path):
    for k in range(2):
        fig, axes = accuracy_common.figure(1, 1, (4, 3))
        axes[0, 0].plot([0, 1, 2], [1, 0.5, 2], "o-")
        accuracy_common.save_figure(fig, tmp_path / f"b{k}.png", tmp_path / f"b{k}.pdf")
        time.sleep(1.1)
    for ext in ("png", "pdf"):
        assert (tmp_path / f"b0.{ext}").read_bytes() == (tmp_path / f"b1.{ext}").read_bytes()
