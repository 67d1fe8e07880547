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
    r = runup(belt, speeds, [1.0, 2.0], exc, outputs=["belt_stretch", "disk1_deflection_coupled"], damping=0.04, dimensionless=True)
    si = runup(belt, speeds, [1.0, 2.0], exc, outputs=["belt_stretch", "belt_tension_newton"], damping=0.04)
    assert list(si.amplitude) == ["belt_stretch_m", "belt_tension_N"] and si.units == {"belt_stretch_m": "m", "belt_tension_N": "N"}
    for i, w in enumerate(speeds):
        single = belt.response(exc, [1.0 * w, 2.0 * w], damping=0.04, speed=w)
        np.testing.assert_allclose(r.amplitude["belt_stretch"][i], np.abs(single.outputs["belt_stretch"]), rtol=1e-12)
        # SI: the dimensionless stretch times the length scale L1, the tension as the response's own newtons
        np.testing.assert_allclose(si.amplitude["belt_stretch_m"][i], np.abs(single.outputs["belt_stretch"]) * belt.scales.length, rtol=1e-12)
        np.testing.assert_allclose(si.amplitude["belt_tension_N"][i], np.abs(single.outputs["belt_tension_newton"]), rtol=1e-12)
    assert r.amplitude["belt_stretch"].shape == (3, 2)
    with pytest.raises(dd.InputError, match="output"):
        runup(belt, speeds, [1.0], exc, outputs=["belt_strech"])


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
    assert data["excitation"] == "torque" and data["speeds_rpm"] == pytest.approx([2000, 2666.667, 3333.333, 4000], rel=1e-6)
    assert data["amplitude_N_m"] == pytest.approx(100.0)
    out = data["outputs"]["belt_tension_N"]
    assert out["unit"] == "N" and len(out["amplitude"]) == 4
    # every output in SI, named with its unit (issue 11: no L1 in a run-up of an SI drive)
    full = json.loads(CliRunner().invoke(main, ["runup", "belt-ch4", "--speeds", "2000:4000:3 rpm", "--json", "--bending", "8", "--torsion", "6"]).output)
    assert full["speeds_rpm"] == pytest.approx([2000, 3000, 4000])
    assert {v["unit"] for v in full["outputs"].values()} == {"m", "rad", "N", "N·m"}  # (N·m: moments at clamping bearings)
    assert all(k.endswith("_" + v["unit"].replace("·", "")) for k, v in full["outputs"].items())  # (N·m: ..._Nm)
    same = full["outputs"]["belt_tension_N"]["amplitude"]
    dimless = json.loads(CliRunner().invoke(main, ["runup", "belt-ch4", "--rpm", "2000:4000:3", "--json", "--dimensionless", "--bending", "8", "--torsion", "6"]).output)
    np.testing.assert_allclose(dimless["outputs"]["belt_tension_newton"]["amplitude"], same, rtol=1e-12)
    assert dimless["outputs"]["belt_stretch"]["unit"] == "L1"
    bad = CliRunner().invoke(main, ["runup", "belt-ch4", "--rpm", "0:10:3"])
    assert bad.exit_code == 2 and "--rpm" in bad.output
    bad = CliRunner().invoke(main, ["runup", "belt-ch4", "--rpm", "100:200:3", "--output", "nope"])
    assert bad.exit_code == 2 and "--output" in bad.output and "Traceback" not in bad.output


def test_runup_of_a_geometry_file_runs_ste_at_the_mesh_order(tmp_path):
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.templates import TEMPLATES

    path = tmp_path / "spur.toml"
    path.write_text(TEMPLATES["spur"], encoding="utf-8")  # pinion z = 16 on shaft 1
    args = ["runup", str(path), "--speeds", "500:1500:3 rpm", "--json", "--bending", "8", "--torsion", "6", "--output", "mesh_force"]
    data = json.loads(CliRunner().invoke(main, args).output)
    assert data["orders"] == [16.0] and data["amplitude_m"] == pytest.approx(1e-6)
    np.testing.assert_allclose(np.ravel(data["excitation_hz"]), 16 * np.array([500, 1000, 1500]) / 60, rtol=1e-12)
    assert list(data["outputs"]) == ["mesh_force_N"] and data["outputs"]["mesh_force_N"]["unit"] == "N"
    camp = json.loads(CliRunner().invoke(main, ["campbell", str(path), "--speeds", "0:3000:3 rpm", "--count", "4", "--json",
                                                "--bending", "8", "--torsion", "6"]).output)  # fmt: skip
    assert camp["teeth"] == 16
