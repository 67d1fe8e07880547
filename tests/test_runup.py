"""Run-ups (order tracks): consistency with single responses and resonance at order crossings."""

import numpy as np
import pytest

import drivedyn as dd
from drivedyn.study.runup import runup


@pytest.fixture(scope="module")
def belt():
    return dd.Drive(dd.belt_span_ch4(), dd.BasisSizes(12, 10))


def test_runup_equals_single_responses(belt):
    speeds = np.array([0.05, 0.12, 0.2])
    exc = dd.ShaftForce(1, "coupled", 0.045)
    r = runup(belt, speeds, [1.0, 2.0], exc, outputs=["belt_stretch", "disk1_deflection_coupled"], damping=0.04)
    for i, w in enumerate(speeds):
        single = belt.response(exc, [1.0 * w, 2.0 * w], damping=0.04, speed=w)
        np.testing.assert_allclose(r.amplitude["belt_stretch"][i], np.abs(single.outputs["belt_stretch"]), rtol=1e-12)
    assert r.amplitude["belt_stretch"].shape == (3, 2)


def test_runup_peaks_where_an_order_line_crosses_a_mode(belt):
    """Mode 2 (the belt mode, ~0.035 at every speed) is crossed by order 1 at Ω ≈ 0.035."""
    speeds = np.linspace(0.01, 0.08, 141)
    r = runup(belt, speeds, [1.0], dd.ShaftTorque(1, 0.09), outputs=["belt_tension"], damping=0.01)
    peak = r.peak("belt_tension")
    w2 = belt.modes(3, speed=peak["speed_dimensionless"]).frequencies_dimensionless[1]
    assert peak["speed_dimensionless"] == pytest.approx(w2, rel=0.01)


def test_runup_rejects_bad_speeds(belt):
    with pytest.raises(dd.InputError, match="speeds"):
        runup(belt, [0.1], [1.0], dd.ShaftTorque(1, 0.09))
    with pytest.raises(dd.InputError, match="orders"):
        runup(belt, [0.1, 0.2], [-1.0], dd.ShaftTorque(1, 0.09))


def test_runup_command(tmp_path):
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main

    run = CliRunner().invoke(main, ["runup", "belt-ch4", "--rpm", "2000:4000:4", "--orders", "1,2", "--amplitude", "100 N m", "--json", "--bending", "8", "--torsion", "6", "--output", "belt_tension_newton"])
    assert run.exit_code == 0, run.output
    data = json.loads(run.output)
    assert data["excitation"] == "torque" and len(data["rpm"]) == 4
    assert len(data["outputs"]["belt_tension_newton"]["amplitude"]) == 4
    bad = CliRunner().invoke(main, ["runup", "belt-ch4", "--rpm", "0:10:3"])
    assert bad.exit_code == 2 and "--rpm" in bad.output
