"""Smoke tests of `reproduce ch3` / `reproduce ch4` (quick grids): every figure written, report rows
present, and the figure values that the quick grids already resolve."""

from __future__ import annotations

import re

import pytest

from drivedyn.reproduce import ch3, ch4, run_chapter


def _table(lines: list[str]) -> dict[str, list[str]]:
    rows = {}
    for line in lines:
        if line.startswith("| ") and not line.startswith(("| ---", "| claim", "| β")):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells
    return rows


@pytest.fixture(scope="module")
def ch3_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch3")
    return out, ch3.run(out, quick=True)


@pytest.fixture(scope="module")
def ch4_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch4")
    return out, run_chapter("ch4", out, quick=True, progress=False)


@pytest.mark.parametrize("which", ["ch3", "ch4"])
def test_all_figures_and_report_written(which, ch3_out, ch4_out):
    out, lines = ch3_out if which == "ch3" else ch4_out
    mod = ch3 if which == "ch3" else ch4
    for name in mod.FIGURES:
        png = out / name
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert png.stat().st_size > 10_000, name  # not an empty canvas
    report = (out / "report.md").read_text(encoding="utf-8")
    assert report.splitlines() == lines
    # six columns: claim, dissertation, ours, inertial, difference, holds
    rows = _table(lines)
    claims = {k: r for k, r in rows.items() if not k[0].isdigit()}  # the β table rows start with a number
    assert len(claims) >= 10 and all(len(r) == 6 for r in claims.values())


def test_ch3_values(ch3_out):
    _, lines = ch3_out
    rows = _table(lines)
    crit = next(r for k, r in rows.items() if k.startswith("Fig. 3.5 critical speed"))
    onset = float(re.search(r"Ω = ([0-9.]+)…", crit[2]).group(1))
    assert abs(onset / 0.3578 - 1) < 0.01 and crit[5].startswith("yes")
    flutter = next(r for k, r in rows.items() if k.startswith("Fig. 3.6"))
    assert flutter[5] == "yes"
    assert next(r for k, r in rows.items() if "V1" in k)[5] == "yes"
    assert next(r for k, r in rows.items() if "V2" in k)[5] == "yes"
    text = "\n".join(lines)
    assert "Recommendation: keep β = 20°" in text and "Point C" in text


def test_ch4_values(ch4_out):
    _, lines = ch4_out
    rows = _table(lines)
    for m in (3, 4, 6):
        assert rows[f"Fig. 4.3: mode {m} at Ω = 0.2"][5] == "yes"
    assert rows["Fig. 4.3: mode 2 constant at ~0.035 (all speeds)"][5] == "yes"
    tension = next(r for k, r in rows.items() if k.startswith("dynamic belt tension"))
    assert re.search(r"peak [0-9.e+-]+ N", tension[2])
    assert "MN load" in "\n".join(lines)
