"""The README's comparison tables state the committed results: each of our numbers agrees with the
committed figure table (`results/tables/figN.csv`) to the digits the README prints, and each
paper value is the one the figures draw (`figlib.PAPER`).

A number printed with k decimals must lie within half a unit of its k-th decimal of the table's
value. The headline table is `results/summary.md`'s, cell for cell. The tables and the summary
are read from git's index when this is a git checkout, so that a smoke run, which writes its own
over the committed ones, does not count; stage a new run's results to test the README against
them.
"""
import io
import re
import sys
from pathlib import Path

import pandas as pd
import pytest

from conftest import committed, md_table_rows

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))
import figlib  # noqa: E402

NUMBER = re.compile(r"[−-]?\d+(?:\.\d+)?")


def numbers(cell):
    """The numbers of a cell such as ``0.693 [0.624, 0.763]``, as (value, decimals) pairs."""
    out = []
    for s in NUMBER.findall(cell):
        s = s.replace("−", "-")
        out.append((float(s), len(s.split(".")[1]) if "." in s else 0))
    return out


def assert_printed(cell, *values):
    """``cell`` prints ``values`` in order, each rounded to the decimals it is printed with."""
    got = numbers(cell)
    assert len(got) == len(values), f"{cell!r}: {len(got)} numbers, expected {len(values)}"
    for (printed, dec), true in zip(got, values):
        assert abs(printed - true) <= 0.5 * 10.0 ** -dec * (1 + 1e-9), (
            f"README cell {cell!r} prints {printed}, the table holds {true:.6g}")


def table(fig):
    return pd.read_csv(io.BytesIO(committed(f"results/tables/{fig}.csv")))


def ours_beside_the_paper(header, *paper):
    """The "ours" row of the README table under ``header``, once its "paper" row is checked to
    print ``paper``."""
    rows = {r[0]: r[1:] for r in md_table_rows(README, header)}
    assert len(rows["paper"]) == len(paper), rows["paper"]
    for cell, value in zip(rows["paper"], paper):
        assert_printed(cell, value)
    return rows["ours, 95 % interval"]


def test_fig6_table_states_the_committed_fig6():
    t = table("fig6").set_index("mu_s")
    p = figlib.PAPER
    ours = ours_beside_the_paper("| | μs = 0 | μs = 1 | ratio |", p["sp_mu0"], p["sp_mu1"], p["sp_mu1"] / p["sp_mu0"])
    for cell, mu in zip(ours[:2], (0.0, 1.0)):
        r = t.loc[mu]
        assert_printed(cell, r["mean"], r.ci_lo, r.ci_hi)
    assert_printed(ours[2], t.loc[1.0, "mean"] / t.loc[0.0, "mean"])


def test_fig9_table_states_the_committed_fig9():
    t = table("fig9")
    fits = t[t.kind == "fit"].set_index("fit")
    ours = ours_beside_the_paper("| | b at λ = 0.8, all", figlib.PAPER["b_lam08"], figlib.PAPER["b_lam0"])
    for cell, fit in zip(ours, ("lam0.8_all", "lam0_const_d_b")):
        r = fits.loc[fit]
        assert_printed(cell, r.b, r.b_lo, r.b_hi)
    header = next(line for line in README.splitlines() if line.startswith("| | b at λ = 0.8, all"))
    assert f"all {int(fits.loc['lam0.8_all', 'points'])} points" in header


def test_fig7_table_states_the_committed_fig7():
    t = table("fig7").set_index("lam")
    ours = ours_beside_the_paper("| | m at λ = 0 |", figlib.PAPER["m_lam0"], figlib.PAPER["m_lam08"])
    for cell, lam in zip(ours, (0.0, 0.8)):
        r = t.loc[lam]
        assert_printed(cell, r.m, r.m_lo, r.m_hi)


def test_assert_printed_catches_a_stale_number():
    """The check fails on a number off by more than its last printed digit allows."""
    assert_printed("0.693 [0.624, 0.763]", 0.69307, 0.62361, 0.76252)
    with pytest.raises(AssertionError):
        assert_printed("0.693 [0.624, 0.763]", 0.6941, 0.62361, 0.76252)
    with pytest.raises(AssertionError):
        assert_printed("14.6 [11.7]", 14.6, 11.7, 17.5)
    assert numbers("−0.010") == [(-0.01, 3)]


def test_headline_table_is_the_committed_summarys():
    """The README's headline table shows every headline number of `results/summary.md`, in its
    order, with the summary's cells: the paper's value, ours with its interval, the closest reading
    of the readings study and its value."""
    summary = {r[0]: r for r in md_table_rows(committed("results/summary.md").decode(), "| quantity | paper | ours |")}
    readme = md_table_rows(README, "| quantity | paper | ours, 95 % interval |")
    assert [r[0] for r in readme] == list(summary)
    for r in readme:
        s = summary[r[0]]
        assert r[1:] == [s[1], s[2], s[5], s[6]], f"README row {r[0]!r} is not the summary's"
