"""`drivedyn reproduce ch2`: a smoke test on a coarse grid, and the chapter dispatch."""

from __future__ import annotations

import sys

import pytest
from click.testing import CliRunner

from drivedyn import InputError
from drivedyn.cli import main
from drivedyn.reproduce import run_chapter
from drivedyn.reproduce.ch2 import FIGURES, run


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ch2")
    return out, run(out, quick=True)


def test_writes_every_figure_and_the_report(quick_run):
    out, lines = quick_run
    assert len(FIGURES) == 11  # Figs. 2.4 … 2.14
    for name in FIGURES:
        f = out / name
        assert f.exists() and f.stat().st_size > 5000, name
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text(encoding="utf-8")
    assert report.splitlines() == lines
    assert "| claim | dissertation | ours | difference | holds? |" in report
    for key in ("Table 2.3", "mode 21 is pure", "steepest slope", "veering 22↔26 in K1", "veering 20↔22 in K1",
                "veering 22↔26 in K8", "Fig. 2.11", "20 > 26 > 22", "E0 = 1e-3"):  # fmt: skip
        assert key in report, key


def test_grid_independent_claims_hold_on_the_coarse_grid(quick_run):
    # these rows do not depend on the sweep resolution
    _, lines = quick_run
    rows = {ln.split(" | ")[0].lstrip("| "): ln for ln in lines if ln.startswith("| ")}
    for claim in ("Table 2.3 dimensionless groups", "mode 21 is pure shaft-1 torsion, ω = (π/2)·sqrt(K1/K3)/a",
                  "mesh-coupled modes among 20–26", "modes 21, 23, 24, 25 have negligible mesh energy",
                  "Fig. 2.12: peaks at modes 20, 22, 26, highest 20 then 26 then 22"):  # fmt: skip
        assert rows[claim].rstrip(" |").endswith("yes"), rows[claim]


def test_unknown_and_unavailable_chapters(monkeypatch, tmp_path):
    with pytest.raises(InputError):
        run_chapter("ch9", tmp_path)
    # a chapter whose module is not there yet
    monkeypatch.setitem(sys.modules, "drivedyn.reproduce.ch3", None)
    with pytest.raises(InputError) as e:
        run_chapter("ch3", tmp_path)
    assert "not available yet" in str(e.value)
    res = CliRunner().invoke(main, ["reproduce", "ch3", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "not available yet" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_reproduce_command_rejects_a_tiny_grid(tmp_path):
    res = CliRunner().invoke(main, ["reproduce", "ch2", "--out", str(tmp_path), "--points", "2"])
    assert res.exit_code == 2
    assert "--points" in res.stderr
