"""Units in and out, 1-based mode numbers, the one loader, and a `--help` that loads no numerics.

Expected values come from closed forms (the time scale T0 = sqrt(ρA·L⁴/(E·I)) of shaft 1, rpm →
rad/s, Hz ↔ rad/s), from the physics of the mesh spring, or from a second path through the code
that does not share the conversion under test.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import drivedyn as dd
from drivedyn.cli import main
from drivedyn.units import parse_values, to_si

SPUR_FILE = "examples/spur_custom.toml"


def t0_of(L: float, d: float, E: float, rho: float) -> float:
    """Time scale of a solid round shaft 1: sqrt(ρA L⁴ / (E I))."""
    A, Iy = math.pi * d**2 / 4, math.pi * d**4 / 64
    return math.sqrt(rho * A * L**4 / (E * Iy))


T0_SPUR_FILE = t0_of(0.4, 0.04, 210e9, 7850.0)  # shaft "input" of examples/spur_custom.toml


def run(*args: str):
    r = CliRunner().invoke(main, list(args), prog_name="drivedyn")
    assert r.exit_code == 0, (args, r.output)
    return r


# -- the parser ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "kind", "si"),
    [
        ("1500 rpm", "speed", 1500 * 2 * math.pi / 60),
        ("157 rad/s", "speed", 157.0),
        ("100 Hz", "frequency", 100.0),
        ("2 kHz", "frequency", 2000.0),
        ("628.3185307179587 rad/s", "frequency", 100.0),  # ω = 2π f, not 1 rad/s = 1 Hz
        ("6000 rpm", "frequency", 100.0),  # 100 rev/s
        ("1 um", "length", 1e-6),
        ("5 µm", "length", 5e-6),
        ("100 N", "force", 100.0),
        ("2 kN", "force", 2000.0),
        ("20 N m", "torque", 20.0),
        ("20 N·m", "torque", 20.0),
    ],
)
def test_quantities_convert_to_si(text, kind, si):
    x, had_unit = to_si(text, kind, "--x")
    assert had_unit and x == pytest.approx(si, rel=1e-12)
    assert to_si("0.25", kind, "--x") == (0.25, False)  # a bare number is returned as typed


def test_ranges_carry_one_unit():
    v, si = parse_values("0:6000:121 rpm", "speed", "--speeds")
    assert si and len(v) == 121 and v[-1] == pytest.approx(200 * math.pi) and v[60] == pytest.approx(100 * math.pi)
    v, si = parse_values("100:2000:400 Hz", "frequency", "--frequencies")
    np.testing.assert_allclose(v, np.linspace(100, 2000, 400))
    assert parse_values("50,60 Hz", "frequency", "--frequencies") == ([50.0, 60.0], True)
    assert parse_values("1e-3:2e-3:2", "frequency", "--frequencies") == ([1e-3, 2e-3], False)
    # blanks beside the separators are the same list (they once parsed as one huge quantity)
    assert parse_values("50 ,700 , 1500 Hz", "frequency", "--frequencies") == ([50.0, 700.0, 1500.0], True)
    assert parse_values("0 : 60 : 3 rpm", "speed", "--speeds")[0] == pytest.approx([0.0, math.pi, 2 * math.pi])


def test_a_wrong_unit_on_a_list_quotes_the_users_text():
    with pytest.raises(dd.InputError) as e:
        parse_values("3000 Hz", "speed", "--operating-speed")
    assert "Hz is ambiguous" in str(e.value) and str(e.value).endswith("got '3000 Hz'")


@pytest.mark.parametrize(
    ("text", "kind", "fragment"),
    [("25 Hz", "speed", "Hz is ambiguous"), ("3 kg", "length", "a length with a unit"), ("1 um", "force", "a force"), ("fast", "speed", "quantity")],
)
def test_wrong_units_name_the_option(text, kind, fragment):
    with pytest.raises(dd.InputError) as e:
        to_si(text, kind, "--opt")
    assert str(e.value).startswith("--opt:") and fragment in str(e.value)


# -- numbering and the table ---------------------------------------------------------------------
def test_modes_are_numbered_from_1_in_the_api():
    md = dd.Drive(dd.spur_pair_ch2()).modes(30)
    rows = md.to_dict()["modes"]
    assert md[1].rigid_body and md[1].frequency_hz == 0.0 and rows[0]["index"] == 1
    for n in (2, 20, 21, 30):
        assert md.energy_fractions(n) == rows[n - 1]["energy_fractions"] == md[n].energy_fractions
        assert md[n].frequency_hz == rows[n - 1]["frequency_hz"] and md[n].number == n
    # mode 21 is the pure shaft-1 torsion mode (MODELS.md), mode 20 mesh-coupled
    assert md.energy_fractions(21)["torsion_1"] > 1 - 1e-9 and md.energy_fractions(20)["mesh"] > 0.1
    for bad in (0, 31, -1, 2.0):
        with pytest.raises(dd.InputError):
            md.energy_fractions(bad)
    # field(n, shaft, ...) is mode n on shaft `shaft`, both 1-based: mode 21 twists shaft 1 only
    s1, s2 = (s.length for s in md.drive.system.shafts)
    assert np.abs(md.field(21, 1, "theta", np.linspace(0, s1, 9))).max() > 0
    assert np.abs(md.field(21, 2, "theta", np.linspace(0, s2, 9))).max() < 1e-8
    with pytest.raises(dd.InputError):
        md.field(21, 0, "theta", [0.0])


@pytest.mark.parametrize("args", [["spur-ch2", "--count", "8"], ["helical-ch3", "--count", "6", "--omega", "0.2"], [SPUR_FILE, "--count", "5"]])
def test_print_modes_is_the_cli_table(args):
    out = run("modes", *args).output
    count = int(args[args.index("--count") + 1])
    drive = dd.Drive(args[0])
    speed = float(args[args.index("--omega") + 1]) if "--omega" in args else None
    assert str(drive.modes(count, speed)) + "\n" == out
    assert "bending_1_uncoupled" in out  # full category names in the legend, never truncated
    if "--omega" in args:
        rows = out.splitlines()[3:]
        assert rows[0].split()[3] == "-" and "None" not in out  # the rigid rotation has no whirl: "-"
        assert {r.split()[3] for r in rows[1:]} <= {"forward", "backward", "-"}


# -- speeds and the loader -----------------------------------------------------------------------
def test_speed_with_a_unit_equals_omega_from_the_closed_form_time_scale():
    drive = dd.Drive(dd.helical_pair_ch3())
    sc = drive.scales
    omega = 20000 * 2 * math.pi / 60 * sc.time
    ref = drive.modes(8, omega).frequencies_dimensionless
    for kw in ({"speed": "20000 rpm"}, {"rpm": 20000}, {"speed": f"{20000 * 2 * math.pi / 60!r} rad/s"}):
        np.testing.assert_allclose(drive.modes(8, **kw).frequencies_dimensionless, ref, rtol=1e-12)
    with pytest.raises(dd.InputError):
        drive.modes(8, speed="1 um")
    with pytest.raises(dd.InputError):
        drive.modes(8, speed="100 rpm", rpm=100)


def test_drive_of_a_file_keeps_its_speed_basis_and_formulation():
    from drivedyn.config import load_system_file

    sf = load_system_file(SPUR_FILE)
    assert sf.speed_rad_s == pytest.approx(1500 * 2 * math.pi / 60)
    for drive in (dd.Drive(SPUR_FILE), dd.load(SPUR_FILE), dd.Drive(sf)):
        assert drive.speed_dimensionless == pytest.approx(1500 * 2 * math.pi / 60 * T0_SPUR_FILE, rel=1e-12)
        assert drive.formulation == (sf.formulation or "inertial") and drive.basis == (sf.basis or dd.BasisSizes())
        md = drive.modes(6)  # at the file's 1500 rpm
        assert md.speed_rpm == pytest.approx(1500, rel=1e-12)
    by_hand = dd.Drive(sf.system, sf.basis, sf.formulation or "inertial").modes(6, 1500 * 2 * math.pi / 60 * T0_SPUR_FILE)
    np.testing.assert_allclose(dd.load(SPUR_FILE).modes(6).frequencies_hz, by_hand.frequencies_hz, rtol=1e-12)
    assert dd.load(SPUR_FILE, speed="3000 rpm").modes(2).speed_rpm == pytest.approx(3000)
    assert dd.Drive("spur-ch2").system == dd.spur_pair_ch2()


# -- response in SI ------------------------------------------------------------------------------
def test_response_frequencies_in_hz_and_outputs_named_with_units():
    doc = json.loads(run("response", SPUR_FILE, "--frequencies", "100:2000:7 Hz", "--damping", "0.03", "--amplitude", "5 um", "--json").output)
    np.testing.assert_allclose(doc["frequency_hz"], np.linspace(100, 2000, 7), rtol=1e-12)
    np.testing.assert_allclose(doc["frequencies_dimensionless"], 2 * math.pi * np.linspace(100, 2000, 7) * T0_SPUR_FILE, rtol=1e-12)
    assert doc["speed_rpm"] == pytest.approx(1500)
    assert doc["excitation"][0]["amplitude_m"] == pytest.approx(5e-6, rel=1e-12)
    assert {"mesh_deflection_m", "mesh_force_N", "disk1_torsion_rad"} <= set(doc["outputs"])
    # the same drive from Python, converted by hand with the closed-form scales
    drive = dd.load(SPUR_FILE)
    r = drive.response(dd.STE(amplitude_m=5e-6), 2 * math.pi * np.linspace(100, 2000, 7) * T0_SPUR_FILE, 0.03)
    np.testing.assert_allclose(doc["outputs"]["mesh_deflection_m"]["amplitude"], np.abs(r.outputs["mesh_deflection"]) * 0.4, rtol=1e-9)
    # a string of frequencies with a unit in the API gives the same
    r2 = drive.response(dd.STE(amplitude_m=5e-6), "100:2000:7 Hz", 0.03)
    np.testing.assert_allclose(np.abs(r2.si()[0]["mesh_force_N"]), doc["outputs"]["mesh_force_N"]["amplitude"], rtol=1e-9)
    # ... and so does the amplitude with its unit, as --amplitude takes it
    r3 = drive.response(dd.STE("mesh", "5 um"), "100:2000:7 Hz", 0.03)
    np.testing.assert_allclose(np.abs(r3.si()[0]["mesh_force_N"]), doc["outputs"]["mesh_force_N"]["amplitude"], rtol=1e-9)
    with pytest.raises(dd.InputError, match="amplitude"):
        drive.response(dd.STE("mesh", "5 kg"), "100 Hz", 0.03)


def test_print_response_is_the_cli_table():
    args = ["--frequencies", "150:250:4 Hz", "--damping", "0.03", "--amplitude", "2 um"]
    out = run("response", SPUR_FILE, *args).output
    drive = dd.load(SPUR_FILE)
    r = drive.response(dd.STE(amplitude_m=2e-6), "150:250:4 Hz", 0.03)
    assert str(r) + "\n" == out
    assert out.splitlines()[1].split()[:2] == ["f", "[Hz]"] and "mesh_force_N" in out
    dimless = run("response", SPUR_FILE, *args, "--dimensionless").output
    assert r.table(dimensionless=True) + "\n" == dimless


def test_mesh_force_vanishes_when_the_gears_turn_freely():
    """km·(δ − e): at p → 0 a drive free to turn absorbs the STE by rotating (δ → e), so no force
    is transmitted; km·δ would stay at km·e."""
    drive = dd.Drive(dd.spur_pair_ch2())
    km = drive.system.couplings[0].stiffness / drive.scales.translational_stiffness
    w2 = drive.modes(2).frequencies_dimensionless[1]
    p = w2 * np.array([1e-6, 1e-4, 1e-2])
    r = drive.response(dd.STE(amplitude_dimensionless=1.0), p, 0.02)
    force = np.abs(r.outputs["mesh_force"]) / km  # in units of km·e
    assert force[0] < 1e-8
    np.testing.assert_allclose(force[1:] / force[:-1], 100.0, rtol=1e-2)  # ∝ p: the modal damping force 2iζωp
    undamped = np.abs(drive.response(dd.STE(amplitude_dimensionless=1.0), p, 0.0).outputs["mesh_force"]) / km
    np.testing.assert_allclose(undamped[1:] / undamped[:-1], 1e4, rtol=1e-2)  # ∝ p²: inertia forces only
    np.testing.assert_allclose(np.abs(r.outputs["mesh_deflection"]), 1.0, rtol=1e-3)  # δ → e
    # against a direct solve of the full equations (no modal truncation)
    direct = drive.direct_response(dd.STE(amplitude_dimensionless=1.0), [0.5 * w2])
    modal = drive.response(dd.STE(amplitude_dimensionless=1.0), [0.5 * w2], 1e-9)
    np.testing.assert_allclose(modal.outputs["mesh_deflection"], direct["mesh_deflection"], rtol=1e-6)


def test_force_amplitude_and_position_with_units():
    belt = ["response", "belt-ch4", "--frequencies", "0.01:0.5:4", "--damping", "0.04", "--bending", "8", "--torsion", "6", "--json"]
    a = json.loads(run(*belt, "--force", "shaft=1,x=45 mm,amplitude=10 N").output)
    b = json.loads(run(*belt, "--force", "shaft=1,x=0.5", "--amplitude", "10 N").output)
    assert a["excitation"][0]["amplitude_N"] == pytest.approx(10.0) and a["excitation"][0]["x_m"] == pytest.approx(0.045)
    np.testing.assert_allclose(a["outputs"]["belt_tension_N"]["amplitude"], b["outputs"]["belt_tension_N"]["amplitude"], rtol=1e-12)
    # the API takes the same quantities: position and amplitude with their units
    drive = dd.Drive(dd.belt_span_ch4(), dd.BasisSizes(8, 6))
    p = np.linspace(0.01, 0.5, 4)
    r = drive.response(dd.ShaftForce(1, "coupled", "45 mm", "10 N"), p, 0.04)
    np.testing.assert_allclose(np.abs(r.si()[0]["belt_tension_N"]), a["outputs"]["belt_tension_N"]["amplitude"], rtol=1e-9)
    t1 = drive.response(dd.ShaftTorque(1, "45 mm", "2 N m"), p, 0.04)
    t2 = drive.response(dd.ShaftTorque(1, 0.045, amplitude_newton_metre=2.0), p, 0.04)
    np.testing.assert_allclose(t1.outputs["belt_stretch"], t2.outputs["belt_stretch"], rtol=1e-12)


# -- campbell in rpm and Hz ----------------------------------------------------------------------
def test_campbell_speeds_with_a_unit_give_rpm_and_hz():
    doc = json.loads(run("campbell", "helical-ch3", "--speeds", "0:20000:3 rpm", "--count", "5", "--json").output)
    np.testing.assert_allclose(doc["speeds_rpm"], [0, 10000, 20000], rtol=1e-12, atol=1e-9)
    same = json.loads(run("campbell", "helical-ch3", "--rpm", "0:20000:3", "--count", "5", "--json").output)
    assert same["speeds_dimensionless"] == doc["speeds_dimensionless"]
    r = CliRunner().invoke(main, ["campbell", "helical-ch3", "--speeds", "0:1:3", "--rpm", "0:1:3"])
    assert r.exit_code == 2


# -- system files: warnings and --strict-units ---------------------------------------------------
def _file(tmp_path, length):
    from pathlib import Path

    original = Path(SPUR_FILE).read_text(encoding="utf-8")
    text = original.replace('length = "400 mm"', f"length = {length}", 1)
    assert text != original
    p = tmp_path / "drive.toml"
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_implausible_bare_numbers_warn_and_strict_units_refuses_them(tmp_path):
    bad = _file(tmp_path, 400)  # meant in mm: a 400 m shaft
    r = CliRunner().invoke(main, ["check", bad])
    assert r.exit_code == 0
    warn = [line for line in r.stderr.splitlines() if line.startswith("warning:")]
    assert len(warn) == 1 and "shafts[1].length" in warn[0] and "400 m" in warn[0]
    fine = _file(tmp_path, 0.4)  # a bare SI number in range: no warning, but refused under --strict-units
    r = CliRunner().invoke(main, ["check", fine])
    assert r.exit_code == 0 and "warning" not in r.stderr
    for cmd in (["check", fine, "--strict-units"], ["modes", fine, "--strict-units"]):
        r = CliRunner().invoke(main, cmd)
        assert r.exit_code == 2
        assert r.stderr.strip() == "drivedyn: error: drive.toml: shafts[1].length: must be given with a unit (--strict-units), e.g. '0.4 m', got 0.4"
    assert CliRunner().invoke(main, ["check", SPUR_FILE, "--strict-units"]).exit_code == 0  # every value has its unit
    # study reads its file as every command does: refused before any point is solved
    r = CliRunner().invoke(main, ["study", fine, "--strict-units", "--param", "shafts[1].diameter", "--values", "0.04,0.05",
                                  "--out", str(tmp_path / "s.nc"), "--quiet"])  # fmt: skip
    assert r.exit_code == 2 and "shafts[1].length: must be given with a unit (--strict-units)" in r.stderr
    assert not (tmp_path / "s.nc").exists()


@pytest.mark.parametrize(
    ("args", "option"),
    [(["campbell", "--speeds", "0:3000:3"], "--speeds"), (["unbalance", "--disk", "pinion", "--amount", "50 g*mm", "--speeds", "0:3000:5"], "--speeds"),
     (["response", "--frequencies", "50,60", "--damping", "0.02"], "--frequencies")],
)  # fmt: skip
def test_strict_units_refuses_bare_option_values(args, option):
    r = CliRunner().invoke(main, [args[0], SPUR_FILE, *args[1:], "--strict-units"])
    assert r.exit_code == 2 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"drivedyn: error: {option}: must be given with a unit (--strict-units)")
    with_unit = [a + (" rpm" if a.startswith("0:3000") else " Hz" if a == "50,60" else "") for a in args]
    r = CliRunner().invoke(main, [with_unit[0], SPUR_FILE, *with_unit[1:], "--strict-units"])
    assert r.exit_code == 0, r.stderr


def test_operating_speed_is_one_option_in_campbell_and_unbalance():
    base = ["--strict-units", "--operating-speed"]
    camp = CliRunner().invoke(main, ["campbell", SPUR_FILE, "--speeds", "0:3000:4 rpm", "--json", *base, "2800:3200 rpm"])
    unb = CliRunner().invoke(main, ["unbalance", SPUR_FILE, "--disk", "pinion", "--amount", "50 g*mm", "--speeds", "0:3000:4 rpm",
                                    "--json", *base, "2800,3200 rpm"])  # fmt: skip
    assert camp.exit_code == 0 and unb.exit_code == 0, camp.stderr + unb.stderr
    assert "--operating-speed" in CliRunner().invoke(main, ["unbalance", "--help"]).output


def test_every_command_reading_a_file_has_strict_units():
    for name in main.list_commands(None):
        if name in ("init", "reproduce"):  # they read no system file
            continue
        help_text = CliRunner().invoke(main, [name, "--help"]).output
        assert "--strict-units" in help_text, name


# -- `drivedyn --help` loads no numerics ---------------------------------------------------------
def test_help_imports_no_numerics():
    code = (
        "import sys\n"
        "from drivedyn.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'scipy', 'pint', 'pandas', 'xarray', 'matplotlib'})\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "Commands:" in out and "campbell" in out and "HEAVY []" in out


# -- reproduce: one line on the terminal ---------------------------------------------------------
def test_reproduce_summary_is_one_line_counting_the_verdicts(tmp_path):
    from drivedyn.reproduce import summary

    (tmp_path / "fig_a.png").write_bytes(b"")
    (tmp_path / "fig_b.png").write_bytes(b"")
    claims = [{"id": "a", "holds": True}, {"id": "b", "holds": False}, {"id": "c", "holds": True}, {"id": "d", "holds": None}]
    (tmp_path / "claims.json").write_text(json.dumps(claims), encoding="utf-8")
    line = summary("ch2", tmp_path)
    assert "\n" not in line and line.startswith("ch2: 2 figures and report.md written to ")
    assert "claims: 2 hold, 1 do not, 1 not checked" in line


def test_response_plot_linear_with_mesh_markers(tmp_path, monkeypatch):
    """--linear draws µm/mrad/N axes; a geometry file's teeth mark the mesh frequency (z·rpm/60) on the FRF."""
    import drivedyn.plot.response as pr
    from drivedyn.templates import TEMPLATES

    seen = {}
    real = pr.plot_frf

    def spy(resp, path=None, **kw):
        seen.update(kw)
        return real(resp, path, **kw)

    monkeypatch.setattr(pr, "plot_frf", spy)
    path = tmp_path / "spur.toml"
    path.write_text(TEMPLATES["spur"], encoding="utf-8")  # pinion z = 16 at the file's 1500 rpm
    png = tmp_path / "frf.png"
    r = run("response", str(path), "--frequencies", "100:1000:5 Hz", "--damping", "0.02", "--plot", str(png), "--linear",
            "--bending", "8", "--torsion", "6")  # fmt: skip
    assert r.exit_code == 0 and png.stat().st_size > 10_000
    assert seen["db"] is False
    assert [f for _, f in seen["markers"]] == pytest.approx([16 * 1500 / 60 * k for k in (1, 2, 3)])


def test_field_of_a_real_mode_is_real_and_of_a_whirling_mode_complex():
    rest = dd.Drive(dd.spur_pair_ch2()).modes(6)
    x = [0.1, 0.2]
    assert np.isrealobj(rest.field(3, 1, "v", x))
    assert np.all(np.isfinite(rest.field(3, 1, "v", x))) and np.any(rest.field(3, 1, "v", x) != 0)
    spin = dd.Drive(dd.helical_pair_ch3()).modes(6, 0.3)
    assert np.iscomplexobj(spin.field(3, 1, "v", x)) and np.any(spin.field(3, 1, "v", x).imag != 0)
