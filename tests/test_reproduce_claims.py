"""claims.json of `reproduce ch2|ch3|ch4`: every verdict recomputed from its numbers by an independent
implementation of the rule, the report rendered from the claims, and no verdict typed in reproduce/."""

from __future__ import annotations

import importlib
import json
import math
import re
from pathlib import Path

import pytest

import drivedyn.reproduce as rp
from drivedyn.reproduce.claims import Claim, clipped, printed, verdict

KEYS = {"id", "figure", "quantity", "seed", "value", "tolerance", "holds", "note"}


def _rule(seed, value, tol):
    """The issue's rule, written out again: every end of value in [min(seed) − tol, max(seed) + tol]."""
    if seed is None or tol is None:
        return None
    if value is None:
        return False
    s = seed if isinstance(seed, list) else [seed]
    v = value if isinstance(value, list) else [value]
    return all(min(s) - tol <= x <= max(s) + tol for x in v)


def test_verdict_rule_cases():
    assert verdict(1.0, 1.04, 0.05) is True and verdict(1.0, 1.06, 0.05) is False
    assert verdict([0.018, 0.021], 0.0218, printed("0.021")) is False  # V2: outside unless a stated tolerance covers it
    assert verdict([0.018, 0.021], 0.0218, 0.001) is True
    assert verdict([-10, 20], [-10.7, 20.1], 0.6) is False and verdict([-10, 20], [-10.5, 20.1], 0.6) is True
    assert verdict(5, None, 0) is False  # looked for, not found
    assert verdict(None, 3.0, 1.0) is None and verdict(1.0, 3.0, None) is None
    assert verdict(1.0, float("nan"), 1.0) is False
    assert printed("0.3578") == pytest.approx(5e-5) and printed("1933") == 0.5 and printed("396e-6") == pytest.approx(5e-7)
    c = Claim("x", "Fig. 0", "q", None, 1.0, None)
    assert c.holds is None and c.reason  # a null verdict always says why
    assert clipped([0, 1, 2, 3, 4], [0, 5, 6, 0, 7], -1, 4) == [[1.0, 2.0], [4.0, 4.0]]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for ch in rp.CHAPTERS:
        d = tmp_path_factory.mktemp(ch)
        lines = rp.run_chapter(ch, d, quick=True, progress=False)
        out[ch] = (d, lines)
    return out


@pytest.mark.parametrize("ch", rp.CHAPTERS)
def test_every_figure_written(ch, runs):
    d, _ = runs[ch]
    mod = importlib.import_module(f"drivedyn.reproduce.{ch}")
    for name in mod.FIGURES:
        png = d / name
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert png.stat().st_size > 5000, name  # not an empty canvas


@pytest.mark.parametrize("ch", rp.CHAPTERS)
def test_every_holds_is_the_rule_applied_to_its_numbers(ch, runs):
    d, lines = runs[ch]
    claims = json.loads((d / "claims.json").read_text(encoding="utf-8"))
    assert len(claims) >= 15
    assert len({c["id"] for c in claims}) == len(claims)
    report = (d / "report.md").read_text(encoding="utf-8")
    assert report.splitlines() == lines
    for c in claims:
        assert KEYS <= set(c), c
        for k in ("seed", "value"):
            assert c[k] is None or isinstance(c[k], int | float) or (isinstance(c[k], list) and len(c[k]) == 2), c
        assert c["holds"] == _rule(c["seed"], c["value"], c["tolerance"]), c["id"]
        if c["holds"] is None:
            assert c["reason"], c["id"]
        if "inertial" in c:
            assert c["inertial_holds"] == _rule(c["seed"], c["inertial"], c["tolerance"]), c["id"]
        # the report shows the same verdict, row by row
        row = next(ln for ln in lines if ln.startswith(f"| {c['id']} |"))
        word = {True: "yes", False: "no", None: "—"}[c["holds"]]
        assert row.split(" | ")[6] == word, row


def test_no_verdict_is_typed_in_reproduce():
    src = Path(rp.__file__).parent
    for f in src.glob("*.py"):
        if f.name == "claims.py":  # the one place that turns a computed bool into a word
            continue
        text = f.read_text(encoding="utf-8")
        assert not re.search(r"""["'](yes|no|partly)( \(|["'])""", text), f.name


def test_chapter_values(runs):
    c2 = {c["id"]: c for c in json.loads((runs["ch2"][0] / "claims.json").read_text(encoding="utf-8"))}
    for m in (20, 22, 26):  # absolute ½·km·δ² peaks at the text's km (independent check: test_sweep energies)
        assert c2[f"km-peak-mesh-energy-{m}"]["holds"] is True
    assert c2["fig2.12a-disk1_torsion"]["value"][1] == pytest.approx(20.1, abs=0.3)  # R·θ at E0 = 1 fits the −10…20 axis
    assert c2["fig2.12c-peak"]["holds"] is True and c2["fig2.14c-peak"]["holds"] is True  # per-panel E0
    assert c2["fig2.12a-disk1_deflection_coupled"]["clipped"]  # clipped data listed
    c3 = {c["id"]: c for c in json.loads((runs["ch3"][0] / "claims.json").read_text(encoding="utf-8"))}
    assert c3["fig3.5-V1"]["holds"] is True
    assert c3["fig3.5-V2"]["holds"] is False and c3["fig3.5-V2"]["value"] == pytest.approx(0.0218, abs=3e-4)
    assert math.isclose(c3["fig3.5-critical-speed"]["value"], 0.3578, rel_tol=0.01)
    assert c3["fig3.5-point-C"]["candidates"]  # the documented search and its best reading
    res = c3["fig3.12-best-reading-residual"]
    assert len(res["per_reading"]) == 3 and res["value"] == min(r["residual"] for r in res["per_reading"].values())
    c4 = {c["id"]: c for c in json.loads((runs["ch4"][0] / "claims.json").read_text(encoding="utf-8"))}
    for m in (3, 4, 6):
        assert c4[f"fig4.3-mode{m}-at-0.2"]["holds"] is True


def test_fig_3_5_landmarks_drawn_without_overlap():
    import numpy as np

    from drivedyn.analysis import Drive
    from drivedyn.plot.labels import overlapping_labels
    from drivedyn.presets import PRESETS
    from drivedyn.reproduce import ch3
    from drivedyn.study.campbell import campbell

    nominal = PRESETS["helical-ch3"].build()
    drives = {f: Drive(nominal, formulation=f) for f in ch3.FORMS}
    camp = {f: campbell(drives[f], np.linspace(0.0, 2.0, 41), 13) for f in ch3.FORMS}
    zoom = campbell(drives["dissertation"], np.linspace(0.0, 0.25, 26), 13)
    marks = ch3.landmarks(camp["dissertation"], zoom, ch3.point_c_candidates(drives, camp))
    assert {"A", "B", "C", "G", "V1", "V2", "critical speed"} <= set(marks)
    assert marks["V1"]["speed"] == pytest.approx(0.1348, abs=2e-3) and marks["V2"]["speed"] == pytest.approx(0.0218, abs=1e-3)
    fig = ch3._fig_campbell(camp, None, marks)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    for key in ("A (", "B (", "C (", "G (", "V1 (", "V2 (", "critical speed"):
        assert any(t.startswith(key) for t in texts), key
    assert overlapping_labels(fig) == []
    titles = [ax.get_title() for ax in fig.axes]
    assert any("rotating frame" in t and "ℓ = L + hc" in t for t in titles)  # what differs: frame and lever
    assert any("fixed frame" in t and "ℓ = 0" in t for t in titles)
