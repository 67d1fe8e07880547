"""The `drivedyn` command: JSON schemas, option semantics, init/check round trips, examples.

Expected values come from the dissertation's tables and closed forms written out here, or from
the library called directly (which has its own independent checks), never from CLI output.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import drivedyn as dd
from drivedyn import cli
from drivedyn.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CH2_ENERGY_KEYS = {"bending_1_uncoupled", "bending_1_coupled", "bending_2_uncoupled", "bending_2_coupled", "torsion_1", "torsion_2", "mesh"}


def run(*args: str):
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 0, (result.stderr, result.exception)
    return result


def run_json(*args: str) -> dict:
    out = run(*args, "--json").stdout
    return json.loads(out)  # exactly one JSON document, nothing else on stdout


def freqs(doc: dict) -> np.ndarray:
    return np.array([m["frequency_dimensionless"] for m in doc["modes"]])


# -- modes ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def spur_nominal() -> dict:
    return run_json("modes", "spur-ch2", "--count", "30")


def test_modes_json_schema_spur(spur_nominal):
    doc = spur_nominal
    assert {"system", "modes", "dimensionless"} <= set(doc)
    assert doc["system"] == "spur-ch2"
    assert [m["index"] for m in doc["modes"]] == list(range(1, 31))
    f = freqs(doc)
    assert np.all(np.diff(f) >= 0), "modes in ascending frequency"
    assert f[0] == 0.0 and doc["modes"][0].get("rigid_body") is True  # mode 1: rigid-body rotation
    for m in doc["modes"]:
        assert isinstance(m["frequency_dimensionless"], float) and isinstance(m["frequency_hz"], float)
        assert set(m["energy_fractions"]) == CH2_ENERGY_KEYS
        if not m.get("rigid_body"):
            assert math.isclose(sum(m["energy_fractions"].values()), 1.0, rel_tol=1e-9)


def test_modes_json_dimensionless_groups_match_table_2_3(spur_nominal):
    g = spur_nominal["dimensionless"]
    # Table 2.3 prints these groups (K3 = K4 rounded to 396e-6); km = 47/(E1 I1/L1^3) ~ 2391 (MODELS.md)
    for k, v in {"K1": 1.36, "K2": 0.56, "K6": 1.0, "K7": 1.4, "K8": 1.4, "K5": 1.0}.items():
        assert math.isclose(g[k], v, rel_tol=1e-3), k
    assert math.isclose(g["K3"], 396e-6, rel_tol=2e-3)
    d, L, E = 0.045, 0.8, 50e3
    assert math.isclose(g["km"], 47.0 / (E * math.pi * d**4 / 64 / L**3), rel_tol=1e-12)


def test_modes_hz_is_dimensionless_over_2pi_t0(spur_nominal):
    d, L, E, rho = 0.045, 0.8, 50e3, 7800.0  # Table 2.3, shaft 1
    t0 = math.sqrt(rho * math.pi * d**2 / 4 * L**4 / (E * math.pi * d**4 / 64))
    for m in spur_nominal["modes"][1:]:
        assert math.isclose(m["frequency_hz"], m["frequency_dimensionless"] / (2 * math.pi * t0), rel_tol=1e-12)


def test_modes_json_schema_spinning():
    doc = run_json("modes", "helical-ch3", "--omega", "0.2", "--count", "8")
    assert doc["speed_dimensionless"] == 0.2 and doc["formulation"] == "inertial"
    for m in doc["modes"][1:]:
        assert isinstance(m["growth_rate_dimensionless"], float)
        assert m["whirl"] in ("forward", "backward", None)
        assert {"mesh", "mesh_tilt"} <= set(m["energy_fractions"])
    belt = run_json("modes", "belt-ch4", "--omega", "0.2", "--count", "6", "--formulation", "dissertation")
    assert belt["formulation"] == "dissertation"
    keys = set(belt["modes"][1]["energy_fractions"])
    assert {"belt_longitudinal", "belt_twist"} <= keys and "mesh" not in keys


def test_rpm_is_converted_with_the_time_scale():
    # Table 3.2 shaft 1: d = 45 mm, E = 200 GPa, rho = 7800 kg/m^3, L = 45 mm; T0 = sqrt(rho A L^4 / (E I))
    d, E, rho, L = 0.045, 200e9, 7800.0, 0.045
    t0 = math.sqrt(rho * math.pi * d**2 / 4 * L**4 / (E * math.pi * d**4 / 64))
    rpm = 20000.0
    omega = rpm * 2 * math.pi / 60 * t0
    by_rpm = run_json("modes", "helical-ch3", "--rpm", str(rpm), "--count", "6")
    assert math.isclose(by_rpm["speed_dimensionless"], omega, rel_tol=1e-12)
    by_omega = run_json("modes", "helical-ch3", "--omega", repr(omega), "--count", "6")
    np.testing.assert_allclose(freqs(by_rpm), freqs(by_omega), rtol=1e-9)


def test_formulation_and_basis_options_reach_the_solver():
    doc = run_json("modes", "belt-ch4", "--omega", "0.2", "--formulation", "dissertation", "--bending", "16", "--torsion", "10", "--count", "6")
    ref = dd.Drive(dd.belt_span_ch4(), dd.BasisSizes(16, 10), "dissertation").modes(6, 0.2)
    np.testing.assert_allclose(freqs(doc), ref.frequencies_dimensionless, rtol=1e-12)
    # Fig. 4.3 at Omega = 0.2: modes 2, 3, 4, 6 at about 0.035, 0.103, 0.114, 0.277
    np.testing.assert_allclose(freqs(doc)[[1, 2, 3, 5]], [0.035, 0.103, 0.114, 0.277], rtol=0.02)


def test_set_km_raises_mesh_modes_and_leaves_pure_torsion(spur_nominal):
    stiffer = run_json("modes", "spur-ch2", "--count", "30", "--set", "km=60")
    f0, f1 = freqs(spur_nominal), freqs(stiffer)
    # Rayleigh: d(omega^2)/dkm = delta^2 >= 0, so no frequency falls; mesh modes 20, 22, 26 rise
    assert np.all(f1 >= f0 * (1 - 1e-10))
    for mode in (20, 22, 26):
        assert f1[mode - 1] > f0[mode - 1] * (1 + 1e-4), mode
    # mode 21 is pure shaft-1 torsion with no mesh energy: unchanged
    assert math.isclose(f1[20], f0[20], rel_tol=1e-9)


def test_set_K1_moves_the_pure_torsion_mode_as_the_closed_form():
    # both shaft-1 segments have length a: the quarter-wave twist (pi/2) sqrt(K1/K3)/a (MODELS.md)
    K1 = 2.0
    d, L1, a = 0.045, 0.8, 0.38
    K3 = d**2 / 8 / L1**2  # rho J / (rho A L1^2) for a solid round shaft
    expected = math.pi / 2 * math.sqrt(K1 / K3) / (a / L1)
    f = freqs(run_json("modes", "spur-ch2", "--count", "40", "--set", f"K1={K1}"))
    assert np.min(np.abs(f / expected - 1)) < 1e-7


def test_set_accepts_units():
    a = freqs(run_json("modes", "spur-ch2", "--count", "12", "--set", "a=300 mm", "--set", "E2=70 kPa"))
    b = freqs(run_json("modes", "spur-ch2", "--count", "12", "--set", "a=0.3"))
    np.testing.assert_allclose(a, b, rtol=1e-12)
    c = dd.Drive(dd.spur_pair_ch2(a=0.3)).modes(12)
    np.testing.assert_allclose(a, c.frequencies_dimensionless, rtol=1e-12)


def test_modes_table_text():
    out = run("modes", "spur-ch2", "--count", "5").stdout
    lines = out.strip().splitlines()
    assert lines[0].startswith("spur-ch2: 5 modes")
    assert lines[2].split()[:3] == ["mode", "f", "[Hz]"]  # SI unless asked
    assert len(lines) == 3 + 5 and "rigid-body" in lines[3]
    dimless = run("modes", "spur-ch2", "--count", "5", "--dimensionless").stdout.strip().splitlines()
    assert dimless[2].split()[:3] == ["mode", "omega", "f"] and len(dimless) == 3 + 5


# -- response ------------------------------------------------------------------------------------
def test_response_json_schema_and_peak_at_mode_20():
    n = 181
    doc = run_json("response", "spur-ch2", "--frequencies", f"160:250:{n}", "--damping", "0.01", "--amplitude", "1")
    assert doc["system"] == "spur-ch2" and doc["damping_ratio"] == 0.01
    p = np.array(doc["frequencies_dimensionless"])
    np.testing.assert_allclose(p, np.linspace(160, 250, n))
    t0 = math.sqrt(7800 * math.pi * 0.045**2 / 4 * 0.8**4 / (50e3 * math.pi * 0.045**4 / 64))  # time scale of Table 2.3
    np.testing.assert_allclose(doc["frequency_hz"], p / (2 * math.pi * t0), rtol=1e-12)
    # SI by default, each output named with its unit
    expected = {"disk1_deflection_coupled_m", "disk1_torsion_rad", "disk2_deflection_coupled_m", "disk2_torsion_rad", "mesh_deflection_m", "mesh_force_N"}
    assert expected <= set(doc["outputs"])
    for name, o in doc["outputs"].items():
        assert len(o["amplitude"]) == n and len(o["phase_deg"]) == n and name.endswith("_" + o["unit"].replace("·", ""))  # (N·m: ..._Nm)
        assert all(v >= 0 and math.isfinite(v) for v in o["amplitude"])
    # the bare --amplitude 1 is E0 = 1 in units of L1 = 0.8 m
    assert doc["excitation"][0]["amplitude_m"] == pytest.approx(0.8, rel=1e-12)
    # Fig. 2.12: the highest mesh-deflection peak is at mode 20
    w20 = dd.Drive(dd.spur_pair_ch2()).modes(21).frequencies_dimensionless[19]
    peak = p[int(np.argmax(doc["outputs"]["mesh_deflection_m"]["amplitude"]))]
    assert abs(peak - w20) <= 0.5 + 1e-9  # grid spacing 0.5

    def cplx(o):
        return np.array(o["amplitude"]) * np.exp(1j * np.radians(o["phase_deg"]))

    # mesh force = km (47 N/m, Table 2.3) times the spring's stretch δ − e, in N
    np.testing.assert_allclose(cplx(doc["outputs"]["mesh_force_N"]), 47.0 * (cplx(doc["outputs"]["mesh_deflection_m"]) - 0.8), rtol=1e-9)


def test_response_amplitude_units_and_linearity():
    base = ["response", "spur-ch2", "--frequencies", "170:230:7", "--damping", "0.02"]
    one = run_json(*base, "--amplitude", "1")["outputs"]["mesh_deflection_m"]["amplitude"]
    default = run_json(*base)  # 1 µm of STE unless told
    assert default["excitation"][0]["amplitude_m"] == pytest.approx(1e-6, rel=1e-12)
    np.testing.assert_allclose(default["outputs"]["mesh_deflection_m"]["amplitude"], 1e-6 / 0.8 * np.array(one), rtol=1e-10)
    # E0 in metres: 1 mm on L1 = 0.8 m is the dimensionless 1.25e-3
    si = run_json(*base, "--amplitude", "1 mm")["outputs"]["mesh_deflection_m"]["amplitude"]
    np.testing.assert_allclose(si, 1.25e-3 * np.array(one), rtol=1e-10)
    dimless = run_json(*base, "--amplitude", "1 mm", "--dimensionless")["outputs"]["mesh_deflection"]
    assert dimless["unit"] == "L1"
    np.testing.assert_allclose(np.array(dimless["amplitude"]) * 0.8, si, rtol=1e-12)


def test_response_chooses_the_mesh():
    base = ["response", "gear-train-2stage", "--frequencies", "1:40:5", "--damping", "0.02", "--bending", "8", "--torsion", "6", "--dimensionless", "--amplitude", "1"]
    drive = dd.Drive(dd.get_preset("gear-train-2stage").build(), dd.BasisSizes(8, 6))
    first, second = (c.name for c in drive.system.couplings)
    assert run_json(*base)["excitation"][0]["mesh"] == first
    doc = run_json(*base, "--mesh", second)
    ref = drive.response(dd.STE(second), np.linspace(1, 40, 5), 0.02)
    for name in (f"mesh_deflection_{first}", f"mesh_deflection_{second}"):
        np.testing.assert_allclose(doc["outputs"][name]["amplitude"], np.abs(ref.outputs[name]), rtol=1e-10)


def test_response_modes_subset_and_belt_force():
    doc = run_json("response", "spur-ch2", "--frequencies", "170:230:5", "--damping", "0.04", "--modes", "20,22,26", "--dimensionless", "--amplitude", "1")
    assert doc["modes_used"] == [20, 22, 26]
    ref = dd.Drive(dd.spur_pair_ch2()).response(dd.STE(), np.linspace(170, 230, 5), 0.04, modes=[20, 22, 26])
    np.testing.assert_allclose(doc["outputs"]["mesh_deflection"]["amplitude"], np.abs(ref.outputs["mesh_deflection"]), rtol=1e-10)

    belt = ["response", "belt-ch4", "--frequencies", "0.01:0.5:6", "--damping", "0.04", "--omega", "0.2", "--bending", "10", "--torsion", "6", "--dimensionless", "--amplitude", "1"]
    default = run_json(*belt)
    explicit = run_json(*belt, "--force", "shaft=1,plane=coupled,x=0.5")
    assert explicit["excitation"][0]["x_m"] == pytest.approx(0.045)  # half of L1 = 90 mm, in metres
    assert run_json(*belt, "--force", "shaft=1,x=45 mm")["excitation"][0]["x_m"] == pytest.approx(0.045)
    for name in ("belt_stretch", "belt_tension_newton", "disk1_deflection_coupled"):
        np.testing.assert_allclose(default["outputs"][name]["amplitude"], explicit["outputs"][name]["amplitude"], rtol=1e-12)
    # a force given in newtons is divided by the force scale E1 I1 / L1^2
    d, E, L = 0.045, 200e9, 0.090
    scale = E * math.pi * d**4 / 64 / L**2
    newton = run_json(*belt, "--amplitude", "10 N")
    np.testing.assert_allclose(newton["outputs"]["belt_stretch"]["amplitude"], 10 / scale * np.array(default["outputs"]["belt_stretch"]["amplitude"]), rtol=1e-10)


def test_response_plot_and_table(tmp_path):
    fig = tmp_path / "ste.png"
    out = run("response", "spur-ch2", "--frequencies", "160:250:30", "--damping", "0.02", "--plot", str(fig)).stdout
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "mesh_deflection" in out and f"figure written to {fig}" in out
    assert len([ln for ln in out.splitlines() if ln[:1] == " " and ln.split()[0].replace(".", "").isdigit()]) == 30


# -- init / check / files -----------------------------------------------------------------------------
@pytest.mark.parametrize(("kind", "preset", "speed"), [("spur", "spur-ch2", 0.0), ("helical", "helical-ch3", 0.2), ("belt", "belt-ch4", 0.2)])
def test_init_template_round_trip(tmp_path, kind, preset, speed):
    text = run("init", "--dissertation", kind).stdout
    assert text.startswith("# drivedyn system file")
    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    assert "OK" in run("check", str(path)).stdout
    from_file = run_json("modes", str(path), "--count", "20", "--omega", str(speed))
    ref = dd.Drive(dd.get_preset(preset).build()).modes(20, speed)
    np.testing.assert_allclose(freqs(from_file), ref.frequencies_dimensionless, rtol=1e-10, atol=1e-12)
    assert from_file["dimensionless"] == pytest.approx(dd.dimensionless_groups(dd.get_preset(preset).build()), rel=1e-12)


def test_parts_file_set_key_path(tmp_path):
    path = tmp_path / "spur.toml"
    path.write_text(run("init", "--dissertation", "spur").stdout)
    a = freqs(run_json("modes", str(path), "--count", "25", "--set", "meshes[1].stiffness=60 N/m"))
    b = dd.Drive(dd.spur_pair_ch2(km=60.0)).modes(25).frequencies_dimensionless
    np.testing.assert_allclose(a, b, rtol=1e-10)


def test_example_spur_custom_runs():
    path = EXAMPLES / "spur_custom.toml"
    assert "OK" in run("check", str(path)).stdout
    doc = run_json("modes", str(path), "--count", "12")
    assert doc["system"] == "spur gearbox 2:1" and len(doc["modes"]) == 12
    # the file's 1500 rpm: Omega = 1500 * 2 pi / 60 * sqrt(rho A L^4 / (E I)) of the 40 mm, 400 mm input shaft
    d, E, rho, L = 0.040, 210e9, 7850.0, 0.400
    t0 = math.sqrt(rho * math.pi * d**2 / 4 * L**4 / (E * math.pi * d**4 / 64))
    assert math.isclose(doc["speed_dimensionless"], 1500 * 2 * math.pi / 60 * t0, rel_tol=1e-12)
    assert all(m["growth_rate_dimensionless"] == pytest.approx(0.0, abs=1e-8) for m in doc["modes"])


# -- extension and entry point ----------------------------------------------------------------------
def test_lazy_commands_from_other_modules(monkeypatch, tmp_path):
    mod = tmp_path / "drivedyn_test_plugin.py"
    mod.write_text(
        "import click\nfrom drivedyn.cli import system_options\n"
        "@click.command()\n@system_options(speed=False)\ndef hello(setup):\n    click.echo(f'{setup.label} {setup.formulation}')\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(cli.LAZY_COMMANDS, "hello", "drivedyn_test_plugin:hello")
    monkeypatch.setitem(cli.LAZY_COMMANDS, "absent", "drivedyn_no_such_module:cmd")
    assert run("hello", "belt-ch4", "--formulation", "dissertation").stdout.strip() == "belt-ch4 dissertation"
    helptext = run("--help").stdout
    assert "hello" in helptext and "absent" not in helptext
    for name in ("modes", "response", "init", "check"):
        assert name in helptext


def test_parse_range():
    assert cli.parse_range("0:1:3") == [0.0, 0.5, 1.0]
    assert cli.parse_range("0.1,0.2") == [0.1, 0.2]
    assert cli.parse_range("2:2:1") == [2.0]


@pytest.mark.skipif(shutil.which("drivedyn") is None, reason="console script not installed")
def test_installed_console_script_json():
    proc = subprocess.run(["drivedyn", "modes", "spur-ch2", "--count", "3", "--json"], capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert [m["index"] for m in doc["modes"]] == [1, 2, 3]


def test_cli_import_does_not_load_matplotlib_or_pint():
    code = "import sys, drivedyn.cli; print(any(m.split('.')[0] in ('matplotlib', 'pint') for m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert proc.stdout.strip() == "False"


def test_sweep_with_a_grid_or_an_output_file_runs_as_a_study(tmp_path):
    """`drivedyn sweep` keeps the issue's interface for studies at scale: it dispatches to `study`."""
    from drivedyn.cli import _is_study

    assert _is_study(["spur", "--param", "km", "--values", "1:2:2", "--param", "K8", "--values", "1:2:2"])
    assert _is_study(["spur", "--param", "km", "--values", "1:2:2", "--out", "x.nc"])
    assert not _is_study(["spur", "--param", "km", "--values", "1:2:2", "--json"])
    assert not _is_study(["spur", "--param", "km", "--values", "1:2:2", "--workers", "2", "--json"])
    out = tmp_path / "grid.nc"
    run = CliRunner().invoke(
        main,
        ["sweep", "spur-ch2", "--param", "km", "--values", "20:60:2", "--param", "K8", "--values", "1:1.4:2",
         "--out", str(out), "--backend", "serial", "--bending", "8", "--torsion", "6", "--count", "5", "--quiet"],
    )  # fmt: skip
    assert run.exit_code == 0, run.output
    assert out.exists()
