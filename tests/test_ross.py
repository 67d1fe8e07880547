"""drivedyn against ROSS 3.1 (FE rotordynamics) on anisotropic, damped, cross-coupled, speed-dependent bearings.

The ROSS side (benchmarks/ross_rotordynamics.py: ROSS on N and 2N elements, Richardson-extrapolated)
is stored in tests/data/ross_rotordynamics.json, so the comparison runs without ROSS; the stored
inputs are checked against the script's, and with the ROSS venv present and DRIVEDYN_ROSS=1 ROSS
is run afresh.  Compared: every damped eigenvalue below 400 Hz at 0, 3000, 6000, 9000 rpm (single
shaft and a spur pair, both with modes that cross-coupling makes unstable; a stubby Timoshenko shaft,
L/d = 5, with shear, rotary inertia and shaft gyroscopics in both codes), the unbalance response
at the disks (complex: amplitude and phase) and the dynamic bearing forces over 18 speeds.
"""

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import ross_rotordynamics as rr

STORED = json.loads(rr.REFERENCE.read_text())["cases"]


@pytest.mark.parametrize("case", ["single", "geared", "single_rayleigh", "single_timoshenko"])
def test_against_stored_ross(case):
    entry = STORED[case]
    assert entry["spec"] == json.loads(json.dumps(rr._spec(case, rr.CASES[case][1])))  # the same inputs
    c = rr.run_case(case, entry["ross"])
    assert len(c["rows"]) >= (16 if case == "single_timoshenko" else 20)  # every mode below 400 Hz at four speeds (the stubby shaft: 4 each)
    if case == "single":  # cross-coupling makes its second mode unstable: stable and unstable roots both compared
        assert min(r[2] for r in c["rows"]) < 0 < max(r[2] for r in c["rows"])
    if case == "single_timoshenko":  # ROSS's shear element converges like h² (three meshes): extrapolated at that order
        assert np.all(np.abs(rr.observed_order(entry["ross"]) - 2.0) < 0.05)
    assert c["frequency"] < 1e-7  # ROSS's extrapolated FE error is about 1e-9
    assert c["log_dec"] < 1e-7
    assert c["response"] < 1e-6 and c["response_phase_deg"] < 1e-4
    assert c["bearing_load"] < 1e-6 and c["bearing_phase_deg"] < 1e-4


@pytest.mark.skipif(not (rr.ross_available() and os.environ.get("DRIVEDYN_ROSS") == "1"), reason="ROSS venv and DRIVEDYN_ROSS=1")
def test_against_ross_now():
    c = rr.run_case("single")
    assert c["frequency"] < 1e-7 and c["log_dec"] < 1e-7 and c["response"] < 1e-6 and c["bearing_load"] < 1e-6


def test_geared_converged_against_stored_ross():
    """The two-shaft geared drive of benchmarks/ross_geared.py (Chapter 2 spur layout on stiff pinned
    bearings, ROSS's own gear mesh: GearElement on each Rotor joined by a MultiRotor), converged in both
    codes: ROSS on six element lengths (stored), extrapolated per mode from 0.1/3, 0.1/6 and 0.1/12 m
    (error estimated against the extrapolation of 0.1/2, 0.1/4, 0.1/8 m: 7.5e-8); drivedyn at basis 30/26,
    whose first 18 elastic frequencies agree with basis 24/20 to ~1e-12, gears 1e-9 m wide (ROSS's are
    points; a width h raises the mesh- and torsion-coupled frequencies by ~2.5 h/m).  Measured: 3.8e-8.
    Compared at rest and at 6000 rpm (gyroscopic split, shaft 2 at 0.8 of shaft 1's speed in both)."""
    import ross_geared as rg

    data = json.loads(rg.REFERENCE.read_text())
    assert data["spec"] == json.loads(json.dumps(rg.spec("converge", rg.LE)))  # the same inputs
    ref = rg.drivedyn_references()
    for rpm, r in rg.ross_references(data["ross"], ref).items():
        # one ROSS root per drivedyn frequency: equal multiplicities (double bending frequencies at rest)
        finest = np.asarray(data["ross"][str(rg.LE[-1])]["rest" if rpm == 0 else "top"])
        for f in ref[rpm]:
            assert np.sum(np.abs(finest / f - 1) < 1e-3) == np.sum(np.abs(ref[rpm] / f - 1) < 1e-3)
        # (observed orders: 4 for the bending modes, 2 for the torsion-dominated top two, between for the
        # mesh-coupled ones that mix both: Aitken's single order is checked by the estimate instead)
        assert r["estimate"].max() < 2e-7  # the extrapolation's own error estimate
        assert np.max(np.abs(r["hz"] / ref[rpm] - 1)) < 2e-7  # the two converged models agree to ROSS's estimate
