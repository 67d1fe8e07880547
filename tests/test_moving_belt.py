"""Belt spans as axially moving strings (drivedyn.moving_belt): closed forms, divergence, limits."""

import itertools
import math

import numpy as np
import pytest

import drivedyn as dd
from drivedyn.errors import InputError
from drivedyn.moving_belt import MovingString, string_frequencies, wave_speed

P, MB, ELL = 400.0, 0.12, 0.3  # N, kg/m, m
C = wave_speed(P, MB)


def test_wave_speed_and_closed_form():
    assert C == pytest.approx(math.sqrt(P / MB), rel=1e-15)
    # ω_n = nπc(1 − v²/c²)/ℓ written out
    v = 0.3 * C
    expected = [n * math.pi * C * (1 - 0.09) / ELL for n in (1, 2, 3)]
    np.testing.assert_allclose(string_frequencies(P, MB, ELL, v, 3), expected, rtol=1e-15)


@pytest.mark.parametrize("ratio", [0.0, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999])
def test_galerkin_string_matches_exact_frequencies(ratio):
    exact = string_frequencies(P, MB, ELL, ratio * C, 5)
    got = MovingString(P, MB, ELL, 30).frequencies(ratio * C, 5)
    np.testing.assert_allclose(got, exact, rtol=1e-10)


def test_basis_convergence_is_spectral():
    """Error of the first five frequencies at v = 0.5c falls by orders with each 4 functions."""
    exact = string_frequencies(P, MB, ELL, 0.5 * C, 5)
    errs = [np.abs(MovingString(P, MB, ELL, n).frequencies(0.5 * C, 5) / exact - 1).max() for n in (8, 12, 16, 20, 24)]
    assert all(b < a / 20 for a, b in itertools.pairwise(errs[:-1]))  # the last step reaches round-off
    assert errs[-1] < 1e-12 and errs[0] > 1e-2


def test_divergence_at_the_wave_speed():
    """The stiffness (P − m v²)∫w_x² vanishes at v = c and every frequency goes to zero with c − v."""
    s = MovingString(P, MB, ELL, 24)
    k_eff = s.K - C**2 * s.Kc
    assert np.abs(k_eff).max() <= 1e-12 * np.abs(s.K).max()
    assert np.linalg.eigvalsh(s.K - (1.001 * C) ** 2 * s.Kc).max() < 0  # beyond c: no stiffness left at all
    for eps in (1e-2, 1e-4):
        w = s.frequencies((1 - eps) * C, 2)
        np.testing.assert_allclose(w, string_frequencies(P, MB, ELL, (1 - eps) * C, 2), rtol=1e-9)
        assert w[0] == pytest.approx(2 * math.pi * C * eps / ELL, rel=eps)  # ω1 ≈ 2πc·(c − v)/(cℓ)
    with pytest.raises(InputError, match="speed"):
        string_frequencies(P, MB, ELL, 1.01 * C)


def _two_pulleys(stiffen=1.0, eps=1.0, moving=True, length=0.5):
    """An open belt between overhung pulleys (R = 80 mm) on steel shafts, spans in the z direction."""
    shafts = []
    for name in ("a", "b"):
        s = dd.Shaft.circular(name, 0.12, 0.04, 206e9, 79.3e9, 7850.0, clamped_right=False)
        shafts.append(s.with_(bending_rigidity_coupled=s.bending_rigidity_coupled * stiffen,
                              bending_rigidity_uncoupled=s.bending_rigidity_uncoupled * stiffen))  # fmt: skip
    disks = [dd.Disk(n + "_pulley", n, 0.12, 0.03, 0.015, 1.5, 3e-3, 1.5e-3, 1.5e-3, 0.08) for n in ("a", "b")]
    string = {"free_length": length, "mass_per_length": eps * MB, "tension": eps * P} if moving else {}
    span = dd.BeltSpan("upper", "a_pulley", "b_pulley", 4e6 / length, counter_rotating=False, **string)
    return dd.DriveSystem("two pulleys", tuple(shafts), tuple(disks), (span,))


@pytest.mark.parametrize("rpm", [0.0, 3000.0, 6000.0])
def test_span_between_nearly_fixed_pulleys_matches_the_closed_form(rpm):
    """Shafts 10⁴ times stiffer hold the pulley centres: the span's modes are the fixed-end string's
    at the belt speed v = R·ω of the pulleys, and the error falls as 1/stiffness (10² times
    stiffer: 100 times the error; beyond 10⁵ the eigen-solver's round-off, ε·max|λ|, takes over)."""
    v = 0.08 * rpm * math.pi / 30
    exact = string_frequencies(P, MB, 0.5, v, 5) / (2 * math.pi)
    errs = []
    for stiffen in (1e2, 1e4):
        modes = dd.Drive(_two_pulleys(stiffen), dd.BasisSizes(span=30)).modes(20, rpm=rpm)
        f = modes.frequencies_hz[modes.energy_fractions()["belt_transverse"] > 0.5][:5]
        errs.append(np.abs(f / exact - 1).max())
    assert errs[1] < 1e-8
    assert errs[1] < errs[0] / 50


def test_spring_span_is_the_light_slack_limit():
    """Mass and tension scaled by ε (c fixed): the pulley–shaft modes tend to the spring-span drive's
    as ε, and the string modes keep the fixed-end frequencies."""
    ref = dd.Drive(_two_pulleys(moving=False)).modes(12, rpm=3000)
    errs = []
    for eps in (1e-2, 1e-3, 1e-4):
        modes = dd.Drive(_two_pulleys(eps=eps)).modes(40, rpm=3000)
        shaft = modes.energy_fractions()["belt_transverse"] < 0.5
        f = modes.frequencies_hz[shaft][:12]
        errs.append(np.abs(f[1:] / ref.frequencies_hz[1:] - 1).max())
        string = modes.frequencies_hz[~shaft][:3]
        np.testing.assert_allclose(string, string_frequencies(P, MB, 0.5, 0.08 * 100 * math.pi, 3) / (2 * math.pi), rtol=1e-2)
    assert errs[2] < 1e-5
    np.testing.assert_allclose(np.array(errs[:-1]) / np.array(errs[1:]), 10.0, rtol=0.1)  # first order in ε


def test_span_energies_and_matrices():
    drive = dd.Drive(_two_pulleys())
    mats = drive.mats
    assert "belt_transverse" in mats.K_parts
    assert np.allclose(mats.G, -mats.G.T) and np.any(mats.G)
    assert np.allclose(mats.Kc, mats.Kc.T) and np.linalg.eigvalsh(mats.Kc).min() > -1e-12 * np.abs(mats.Kc).max()
    assert drive.dof == drive.disc.n - mats.constraints.shape[0] - drive.red.rigid_count
    modes = drive.modes(10, rpm=1000)
    assert any(modes.energy_fractions()["belt_transverse"] > 0.9)


def test_moving_span_inputs():
    with pytest.raises(InputError, match=r"belts\.s\.free_length"):
        dd.BeltSpan("s", "a", "b", 1e6, mass_per_length=0.1, tension=100.0)
    with pytest.raises(InputError, match=r"belts\.s\.tension"):
        dd.BeltSpan("s", "a", "b", 1e6, mass_per_length=0.1, free_length=0.3)
    with pytest.raises(InputError, match=r"belts\.s\.tension"):
        dd.BeltSpan("s", "a", "b", 1e6, tension=100.0)
    with pytest.raises(InputError, match=r"belts\.s\.mass_per_length"):
        dd.BeltSpan("s", "a", "b", 1e6, mass_per_length=-0.1, tension=100.0, free_length=0.3)
    with pytest.raises(InputError, match="mass_per_length"):
        dd.Drive(_two_pulleys(), formulation="dissertation")


# -- tensioner arm ---------------------------------------------------------------------------------
ARM = {"arm_length": 0.06, "arm_inertia": 1.5e-3, "arm_stiffness": 25.0}


def _tensioner_alone(damping=0.0, angle=30.0):
    """A tensioner pulley on a hub 10³ times stiffer than steel (rigid to 1e-8) whose base is the arm; no belt."""
    bearing = dd.Bearing.tensioner(**ARM, arm_damping=damping, angle_deg=angle, along_stiffness=1e6, tilt_stiffness=1e14)
    hub = dd.Shaft.circular("hub", 0.025, 0.02, 206e9, 79.3e9, 7850.0, left_bearing=bearing, clamped_right=False)
    hub = hub.with_(
        bending_rigidity_coupled=hub.bending_rigidity_coupled * 1e3,
        bending_rigidity_uncoupled=hub.bending_rigidity_uncoupled * 1e3,
    )
    pulley = dd.Disk("pulley", "hub", 0.025, 0.02, 0.01, 0.45, 3e-4, 1.5e-4, 1.5e-4, 0.035)
    return dd.DriveSystem("tensioner", (hub,), (pulley,)), hub.mass_per_length * hub.length + 0.45


def test_tensioner_arm_is_a_pivoted_oscillator():
    """Across the arm: ω² = (k/l²)/(m + I/l²), the arm's inertia I/l² beside the hub and pulley mass m;
    along it the stiff spring alone moves m.  With the damper c: λ of m_e ẍ + (c/l²) ẋ + (k/l²) x = 0."""
    l, inertia, k = ARM["arm_length"], ARM["arm_inertia"], ARM["arm_stiffness"]
    system, m = _tensioner_alone()
    hz = dd.Drive(system).modes(4).frequencies_hz  # rigid rotation, across, along, …
    m_e = m + inertia / l**2
    assert hz[1] == pytest.approx(math.sqrt(k / l**2 / m_e) / (2 * math.pi), rel=1e-6)
    assert hz[2] == pytest.approx(math.sqrt(1e6 / m) / (2 * math.pi), rel=1e-5)  # the hub flexes by (ω/ω_hub)², 3e-6 here
    c = 0.1
    damped = dd.Drive(_tensioner_alone(damping=c)[0])
    assert damped.damped
    lam = damped.modes(3).eigenvalues[1]
    exact = np.roots([m_e, c / l**2, k / l**2])
    exact = exact[np.argmax(exact.imag)] * damped.scales.time  # dimensionless, like the eigenvalues
    assert lam == pytest.approx(exact, rel=1e-6)


def test_tensioner_inputs_and_the_system_file(tmp_path):
    b = dd.Bearing.tensioner(**ARM, arm_damping=0.1, angle_deg=90.0, along_stiffness=1e8)
    assert (b.kind, b.angle_deg) == ("flexible", 90.0)
    assert b.stiffness_coupled == pytest.approx(25.0 / 0.06**2) and b.damping_coupled == pytest.approx(0.1 / 0.06**2)
    assert b.mass_coupled == pytest.approx(1.5e-3 / 0.06**2) and b.stiffness_uncoupled == 1e8
    with pytest.raises(InputError, match=r"bearing\.tensioner\.arm_length"):
        dd.Bearing.tensioner(0.0, 1e-3, 25.0, angle_deg=0.0, along_stiffness=1e8)
    with pytest.raises(InputError, match=r"bearing\.mass_coupled"):
        dd.Bearing("rigid", mass_coupled=0.1)
    from drivedyn.config import load_system_file
    from drivedyn.templates import template

    text = template("belt").replace(
        'name = "output"\nlength = "120 mm"\ndiameter = "40 mm"\nyoungs_modulus = "206 GPa"\nshear_modulus = "79.3 GPa"\ndensity = "7850 kg/m^3"\nleft_bearing = "rigid"',
        'name = "output"\nlength = "120 mm"\ndiameter = "40 mm"\nyoungs_modulus = "206 GPa"\nshear_modulus = "79.3 GPa"\ndensity = "7850 kg/m^3"\n'
        'left_bearing = { arm_length = "60 mm", arm_inertia = "1.5e-3 kg*m^2", arm_stiffness = "25 N*m/rad", arm_damping = "0.1 N*m*s/rad", '
        'stiffness = "100 MN/m", angle_deg = 90 }',
    )
    f = tmp_path / "t.toml"
    f.write_text(text)
    assert load_system_file(f).system.shaft("output").left_bearing == b
    f.write_text(text.replace('arm_stiffness = "25 N*m/rad", ', ""))
    with pytest.raises(InputError, match="arm_stiffness"):
        load_system_file(f)


def test_serpentine_preset_uses_the_tensioner_arm():
    from drivedyn.serpentine import LAYOUT, SERPENTINE_TABLE, TENSIONER_PIVOT

    system = dd.get_preset("serpentine").build()
    b = system.shaft("tensioner").left_bearing
    l_arm = math.dist(LAYOUT[5].centre, TENSIONER_PIVOT)
    assert b.mass_coupled == pytest.approx(SERPENTINE_TABLE["I_arm"][0] / l_arm**2, rel=1e-12)
    assert b.damping_coupled == pytest.approx(SERPENTINE_TABLE["c_arm"][0] / l_arm**2, rel=1e-12)
    assert b.stiffness_coupled == pytest.approx(SERPENTINE_TABLE["k_arm"][0] / l_arm**2, rel=1e-12)
    modes = dd.Drive(system, dd.BasisSizes(8, 6)).modes(4)
    assert np.all(modes.eigenvalues[1:].real < 0)  # the arm damper damps the belt modes


# -- the moving-belt template ------------------------------------------------------------------------
def test_midspan_output_is_the_string_shape():
    """At rest between nearly fixed pulleys the first span mode is sin(πx/ℓ): w(ℓ/4)/w(ℓ/2) = sin(π/4)."""
    from drivedyn.moving_belt import span_row

    drive = dd.Drive(_two_pulleys(1e4))
    modes = drive.modes(20)
    k = int(np.flatnonzero(modes.energy_fractions()["belt_transverse"] > 0.5)[0])
    q = modes.shapes[:, k].real
    quarter, mid = (span_row(drive.disc, "upper", s) @ q for s in (0.25, 0.5))
    assert quarter / mid == pytest.approx(math.sin(math.pi / 4), rel=1e-6)
    rows, units = drive.output_rows()
    assert units["belt_transverse_midspan"] == "L1" and np.array_equal(rows["belt_transverse_midspan"], span_row(drive.disc, "upper", 0.5))


def test_moving_belt_template(tmp_path):
    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.config import load_system_file
    from drivedyn.serpentine import Pulley, span_geometry

    r = CliRunner().invoke(main, ["init", "moving-belt"])
    assert r.exit_code == 0
    path = tmp_path / "mb.toml"
    path.write_text(r.output)
    system = load_system_file(path).system
    # the spans' lengths, directions and wrap senses are those of the layout the file states
    layout = [Pulley("crank_pulley", (0.0, 0.0), 0.075, 1, 0, 0, 0, 0), Pulley("alternator_pulley", (0.10, 0.36), 0.03, 1, 0, 0, 0, 0),
              Pulley("tensioner_pulley", (0.02, 0.19), 0.035, -1, 0, 0, 0, 0)]  # fmt: skip
    for k, span in enumerate(system.couplings):
        g = span_geometry(layout[k], layout[(k + 1) % 3])
        assert (span.disk_1, span.disk_2) == (layout[k].name, layout[(k + 1) % 3].name)
        assert span.free_length == pytest.approx(g["length"], rel=1e-5)  # (the centre distances are rounded to 1 µm)
        assert span.line_angle_deg == pytest.approx(g["angle_deg"], abs=0.01)
        assert span.counter_rotating == g["counter_rotating"] and span.moving
    b = system.shaft("tensioner").left_bearing
    assert b.mass_coupled == pytest.approx(1.5e-3 / 0.06**2) and b.damping_coupled == pytest.approx(0.1 / 0.06**2)
    # the span between the crankshaft and the alternator, far from the tensioner, is nearly a
    # fixed-end string; the critical speed is the one the file's comment gives
    drive = dd.Drive(path)
    modes = drive.modes(12)  # the file's 2000 rpm
    span = modes.energy_fractions()["belt_transverse_crank-alternator"]
    v = 0.075 * 2000 * math.pi / 30
    exact = string_frequencies(400.0, 0.1, system.couplings[0].free_length, v, 2) / (2 * math.pi)
    np.testing.assert_allclose(modes.frequencies_hz[span > 0.9][:2], exact, rtol=1e-3)
    assert wave_speed(400.0, 0.1) / 0.075 * 30 / math.pi == pytest.approx(8050, abs=5)
    out = CliRunner().invoke(main, ["response", str(path), "--frequencies", "20:400:5 Hz", "--damping", "0.02", "--json"])
    assert out.exit_code == 0, out.output
    assert "belt_transverse_midspan_crank-alternator_m" in out.output


def test_modes_refuse_a_speed_beyond_divergence():
    from drivedyn.moving_belt import critical_shaft_speed

    drive = dd.Drive(_two_pulleys())
    limit, name = critical_shaft_speed(drive)
    rpm = drive.scales.speed_rad_s(limit) * 30 / math.pi
    assert name == "upper" and rpm == pytest.approx(C / 0.08 * 30 / math.pi, rel=1e-12)
    drive.modes(5, rpm=0.99 * rpm)
    with pytest.raises(InputError, match=r"speed: must be below 6891.\d+ rpm of shaft 1, where belt span 'upper'"):
        drive.modes(5, rpm=1.01 * rpm)
    with pytest.raises(InputError, match="diverges"):
        drive.modes(5, rpm=rpm)
