"""Bearings by coefficients and unbalance response against closed forms of a beam on bearings.

With isotropic bearings (k, c) and skew cross-coupling (kxy = q, kyx = −q) the two bending planes
combine into w = u + iv: the bearing force on w is −(k − iq + cλ)·w, so forward modes see the
support impedance k − iq + cλ.  Everything below follows from that, written independently of
drivedyn's discretisation:

* the instability threshold: at q = c·ω the impedance on λ = iω is the pure spring k, so the
  forward mode sits exactly on the undamped beam-on-springs frequency ω with zero decay rate
  (the beam form of the Jeffcott threshold kxy = c·ω);
* the unbalance response at a station is the exact solution of EI W'''' = ρAΩ²W with a jump
  EI[W'''] = UΩ²e^{iφ} at the unbalance (the rotating force is a pure forward w load).
"""

from __future__ import annotations

import cmath
import json
import math

import numpy as np
import pytest
from scipy.optimize import newton

import drivedyn as dd
from drivedyn.model import BearingCoefficients
from drivedyn.unbalance import Unbalance, half_power_af, iso_unbalance, required_margin, separation_margin, unbalance_response

E, G, RHO, D, L = 2.0e11, 8.0e10, 7800.0, 0.05, 1.0


def shaft_on(bearing, disks=()) -> dd.DriveSystem:
    return dd.DriveSystem("beam", (dd.Shaft.circular("s", L, D, E, G, RHO, left_bearing=bearing, right_bearing=bearing),), disks)


SC = dd.Scales.of(shaft_on(dd.Bearing.flexible(1.0)))
K_B = 300.0 * SC.translational_stiffness  # N/m
C_B = 0.5 * SC.translational_stiffness * SC.time  # N s/m


def beam_shape(impedance: complex, lam: complex, x0: float | None = None, force: complex = 0.0):
    """Exact beam on two supports of the given impedance: (matrix, rhs) of the 8 (or 4) coefficients."""
    shaft = shaft_on(dd.Bearing.flexible(1.0)).shafts[0]
    EI, rA = shaft.bending_rigidity_coupled, shaft.mass_per_length
    beta = (-rA * lam**2 / EI) ** 0.25

    def basis(x):  # W, W', W'', W''' of cos, sin, cosh, sinh
        c, s, ch, sh = cmath.cos(beta * x), cmath.sin(beta * x), cmath.cosh(beta * x), cmath.sinh(beta * x)
        b = beta
        return np.array([[c, s, ch, sh], [-b * s, b * c, b * sh, b * ch], [-(b**2) * c, -(b**2) * s, b**2 * ch, b**2 * sh],
                         [b**3 * s, -(b**3) * c, b**3 * sh, b**3 * ch]])  # fmt: skip

    B0, BL = basis(0.0), basis(L)
    if x0 is None:
        return np.array([B0[2], BL[2], EI * B0[3] + impedance * B0[0], EI * BL[3] - impedance * BL[0]]), None
    Bx = basis(x0)
    z = np.zeros(4)
    A = np.array([
        np.r_[B0[2], z], np.r_[EI * B0[3] + impedance * B0[0], z],
        np.r_[z, BL[2]], np.r_[z, EI * BL[3] - impedance * BL[0]],
        np.r_[Bx[0], -Bx[0]], np.r_[Bx[1], -Bx[1]], np.r_[Bx[2], -Bx[2]], np.r_[EI * Bx[3], -EI * Bx[3]],
    ])  # fmt: skip
    rhs = np.zeros(8, dtype=complex)
    rhs[7] = -force  # EI (W'''(x0+) − W'''(x0−)) = F
    return A, rhs


def exact_forward_root(q: float, guess: complex) -> complex:
    def det(lam):
        m, _ = beam_shape(K_B - 1j * q + C_B * lam, lam)
        return np.linalg.det(m / np.abs(m).max(axis=1, keepdims=True))

    return complex(newton(det, guess, tol=1e-11 * abs(guess), maxiter=100))


def undamped_first_frequency() -> float:
    md = dd.Drive(shaft_on(dd.Bearing.flexible(K_B))).modes(6)
    return (
        float(next(w for k, w in enumerate(md.frequencies_dimensionless) if w > 0 and md.energy_fractions(k)["torsion_1"] < 0.5))
        / SC.time
    )


def coefficient_bearing(q: float, c: float = C_B) -> dd.Bearing:
    return dd.Bearing.by_coefficients(BearingCoefficients.constant(K_B, K_B, q, -q, c, c))


def first_bending(md):
    fr = md.energy_fractions()
    return [k for k in range(md.count) if not md.rigid[k] and fr["torsion_1"][k] < 0.5]


def test_coefficient_bearing_without_cross_coupling_equals_flexible_damped_bearing():
    a = dd.Drive(shaft_on(coefficient_bearing(0.0))).modes(10).eigenvalues
    b = dd.Drive(shaft_on(dd.Bearing.flexible(K_B, damping=C_B))).modes(10).eigenvalues
    np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-11 * np.abs(b).max())


def test_cross_coupled_instability_threshold_is_kxy_equal_c_omega():
    w1 = undamped_first_frequency()
    q_star = C_B * w1
    growth = {}
    for factor in (0.98, 1.0, 1.02):
        md = dd.Drive(shaft_on(coefficient_bearing(factor * q_star))).modes(10)
        lam = md.eigenvalues[first_bending(md)] / SC.time
        k = np.argmin(np.abs(lam.imag - w1) + 1e3 * (lam.real < -1e-3 * w1))  # the forward member
        growth[factor] = lam[k]
        # and every root is one of the exact forward or backward (q → −q) roots
        for root in lam[:2]:
            exact = min((exact_forward_root(s * factor * q_star, root) for s in (1, -1)), key=lambda r: abs(r - root))
            assert abs(root - exact) < 1e-10 * abs(exact)
    assert abs(growth[1.0].real) < 1e-9 * w1 and abs(growth[1.0].imag - w1) < 1e-9 * w1
    assert growth[0.98].real < 0 < growth[1.02].real
    # the log decrement crosses zero there too: the first unstable mode is reported negative
    md = dd.Drive(shaft_on(coefficient_bearing(1.02 * q_star))).modes(10)
    assert md.log_decrements[first_bending(md)].min() < 0


@pytest.mark.parametrize("phase", [0.0, 60.0])
def test_unbalance_response_of_a_station_matches_the_exact_beam(phase):
    """Amplitude, phase and bearing load of a 50 g·mm unbalance at x = 0.3 m, through the first critical.

    A point force between segment ends puts a kink in the third derivative that the smooth global
    basis resolves algebraically (measured at x = 0.7 m, 0.3·ω1: 1.2e-4 / 7e-6 / 4.6e-6 / 8.4e-7
    relative at 12 / 18 / 30 / 40 functions; 2e-11 at the critical, where the mode dominates).
    """
    drive = dd.Drive(shaft_on(dd.Bearing.flexible(K_B, damping=C_B)), dd.BasisSizes(40, 6))
    w1 = undamped_first_frequency()
    rpm = np.linspace(0.3, 1.6, 27) * w1 * 30 / math.pi
    U, x0, xs = 50e-6, 0.3, 0.7
    res = unbalance_response(drive, Unbalance(U, shaft="s", x=x0, phase_deg=phase), rpm, stations=["s@0.7", "s.left"])
    for j, n in enumerate(rpm):
        om = n * math.pi / 30
        A, rhs = beam_shape(K_B + 1j * om * C_B, 1j * om, x0, U * om**2 * cmath.exp(1j * math.radians(phase)))
        coef = np.linalg.solve(A, rhs)
        beta = (SC.mass_per_length * om**2 / SC.bending_rigidity) ** 0.25  # real for λ = iΩ
        Wx = coef[4:] @ np.array([math.cos(beta * xs), math.sin(beta * xs), math.cosh(beta * xs), math.sinh(beta * xs)])
        W0 = coef[0] + coef[2]
        o = res.orbit("s@0.7")
        assert abs(o["major_m"][j] - abs(Wx)) < 2e-6 * abs(Wx)
        assert abs(o["minor_m"][j] - o["major_m"][j]) < 1e-10 * abs(Wx)  # a forward circle
        assert o["whirl"][j] == "forward"
        dphi = (o["phase_deg"][j] - math.degrees(cmath.phase(Wx)) + phase + 180) % 360 - 180
        assert abs(dphi) < 1e-4
        load = res.bearing_loads_N()["s.left"][j]
        assert abs(load - abs((K_B + 1j * om * C_B) * W0)) < 2e-6 * load
    # a lightly damped mode peaks at the damped critical with phase −90° there
    peak = res.peaks()
    assert len(peak) == 1 and abs(peak[0].speed_rpm / (w1 * 30 / math.pi) - 1) < 0.06


def test_peak_amplification_factor_by_half_power_and_api684_margins():
    """AF of a light single-mode peak is 1/(2ζ) (half-power method), ζ from the exact damped root."""
    drive = dd.Drive(shaft_on(dd.Bearing.flexible(K_B, damping=C_B)))
    w1 = undamped_first_frequency()
    root = exact_forward_root(0.0, 1j * w1)
    zeta = -root.real / abs(root)
    nc = w1 * 30 / math.pi
    rpm = np.linspace(0.9, 1.1, 801) * nc
    res = unbalance_response(
        drive, Unbalance(1e-5, shaft="s", x=0.5), rpm, stations=["s@0.5"], operating_rpm=(0.5 * nc, 0.8 * nc)
    )
    (p,) = res.peaks()
    assert abs(p.amplification_factor * 2 * zeta - 1) < 1e-2
    assert abs(p.separation_margin_percent - 100 * (p.speed_rpm - 0.8 * nc) / (0.8 * nc)) < 1e-9
    assert p.required_margin_percent == pytest.approx(10 + 17 * (1 - 1 / (p.amplification_factor - 1.5)))
    assert p.meets_api684 == (p.separation_margin_percent >= p.required_margin_percent)
    # criteria: critically damped below AF 2.5; margins signed by side
    assert required_margin(2.0, True) == 0.0 and required_margin(4.0, True) == pytest.approx(17 * (1 - 1 / 2.5))
    assert separation_margin(900.0, (1000.0, 2000.0)) == (pytest.approx(10.0), True)
    assert separation_margin(1500.0, (1000.0, 2000.0))[0] < 0
    s = np.linspace(0, 2, 2001)
    z = 0.02
    amp = 1 / np.sqrt((1 - s**2) ** 2 + (2 * z * s) ** 2)
    assert abs(half_power_af(s, amp, int(np.argmax(amp))) * 2 * z - 1) < 2e-3


def test_iso_grade_and_bad_input():
    # G 2.5 at 3000 rpm: e = 2.5 mm/s / 314.16 rad/s = 7.96 µm; on 100 kg: 796 g·mm
    assert iso_unbalance("G 2.5", 100.0, 3000.0) == pytest.approx(100 * 2.5e-3 / (3000 * math.pi / 30))
    assert iso_unbalance("G6.3", 1.0, 1000.0) == pytest.approx(6.3e-3 / (1000 * math.pi / 30))
    drive = dd.Drive(shaft_on(dd.Bearing.flexible(K_B, damping=C_B)))
    with pytest.raises(dd.InputError, match="unbalance.amount"):
        Unbalance(-1.0, shaft="s", x=0.2)
    with pytest.raises(dd.InputError, match="disk"):
        unbalance_response(drive, Unbalance(1e-5, disk="nope"), [100.0])
    with pytest.raises(dd.InputError, match="unbalance.x"):
        unbalance_response(drive, Unbalance(1e-5, shaft="s", x=2.0), [100.0])
    with pytest.raises(dd.InputError, match="grade"):
        iso_unbalance("X 2", 1.0, 1000.0)


def test_speed_tabulated_bearing_is_interpolated():
    table = BearingCoefficients((1000.0, 3000.0), (K_B, 3 * K_B), (0.0, 0.2 * K_B), (0.0, -0.2 * K_B), (K_B, 2 * K_B),
                                (C_B,), (0.0,), (0.0,), (2 * C_B,))  # fmt: skip
    disk = dd.Disk("rotor", "s", 0.4, 0.05, 0.025, 8.0, 0.05, 0.03, 0.03, 0.12)
    drive = dd.Drive(shaft_on(dd.Bearing.by_coefficients(table), (disk,)))
    rpm = 2500.0
    speed = rpm * math.pi / 30 * SC.time
    const = BearingCoefficients.constant(2.5 * K_B, 1.75 * K_B, 0.15 * K_B, -0.15 * K_B, C_B, 2 * C_B)
    ref = dd.Drive(shaft_on(dd.Bearing.by_coefficients(const), (disk,)))
    np.testing.assert_allclose(
        drive.modes(10, speed=speed).eigenvalues, ref.modes(10, speed=speed).eigenvalues, rtol=1e-12, atol=1e-12
    )
    # held constant beyond the table
    assert table.at(5000.0) == table.at(3000.0) and table.at(0.0) == table.at(1000.0)


FLUID_FILM = """name = "rotor on fluid-film bearings"
[[shafts]]
name = "rotor"
length = "1 m"
diameter = "50 mm"
youngs_modulus = "200 GPa"
shear_modulus = "80 GPa"
density = "7800 kg/m^3"
left_bearing = { speeds = ["1000 rpm", "5000 rpm"], kxx = ["5 MN/m", "8 MN/m"], kyy = ["4 MN/m", "6 MN/m"], kxy = ["1 MN/m", "2 MN/m"], kyx = ["-1 MN/m", "-2 MN/m"], cxx = "2 kN*s/m", cyy = "2 kN*s/m" }
right_bearing = { speeds = ["1000 rpm", "5000 rpm"], kxx = ["5 MN/m", "8 MN/m"], kyy = ["4 MN/m", "6 MN/m"], cxx = "2 kN*s/m", cyy = "2 kN*s/m" }

[[disks]]
name = "impeller"
shaft = "rotor"
position = "0.45 m"
thickness = "0.1 m"
com_offset = "0.05 m"
mass = "20 kg"
polar_inertia = "0.1 kg*m^2"
diametral_inertia_coupled = "0.06 kg*m^2"
diametral_inertia_uncoupled = "0.06 kg*m^2"
radius = "0.1 m"
"""


def test_unbalance_command_json_and_errors(tmp_path):
    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.config import load_system_file, system_toml

    path = tmp_path / "rotor.toml"
    path.write_text(FLUID_FILM)
    system = load_system_file(path).system
    assert load_system_file(_write(tmp_path / "again.toml", system_toml(system))).system == system  # files round-trip
    args = ["unbalance", str(path), "--disk", "impeller", "--amount", "50 g*mm", "--phase", "30", "--speeds", "0:9000:91 rpm", "--operating-speed", "3000,3600 rpm"]
    r = CliRunner().invoke(main, [*args, "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert set(out) == {"speeds_rpm", "stations", "bearing_loads_N", "peaks"}
    assert out["speeds_rpm"][-1] == 9000.0 and len(out["speeds_rpm"]) == 91
    assert set(out["stations"]) == {"impeller", "rotor.left", "rotor.right"}
    assert all(set(v) == {"major_m", "minor_m", "phase_deg"} for v in out["stations"].values())
    assert set(out["bearing_loads_N"]) == {"rotor.left", "rotor.right"}
    assert out["peaks"] and all(set(p) == {"speed_rpm", "amplification_factor", "separation_margin_percent"} for p in out["peaks"])
    # the same numbers as the API
    drive = dd.Drive(system)
    res = unbalance_response(drive, Unbalance(50e-6, disk="impeller", phase_deg=30.0), np.linspace(0, 9000, 91))
    np.testing.assert_allclose(out["stations"]["impeller"]["major_m"], res.orbit("impeller")["major_m"], rtol=1e-12)
    np.testing.assert_allclose(out["bearing_loads_N"]["rotor.left"], res.bearing_loads_N()["rotor.left"], rtol=1e-12)
    r = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "bode.png")])
    assert r.exit_code == 0 and (tmp_path / "bode.png").stat().st_size > 0 and "API 684" in r.output
    for bad, field in ((["--amount", "-5 g*mm"], "--amount"), (["--disk", "nope"], "disk"), (["--speeds", "0:9000:5 Hz"], "--speeds")):
        r = CliRunner().invoke(main, [*args, *bad])
        assert r.exit_code == 2 and field in r.output and "Traceback" not in r.output


def _write(path, text):
    path.write_text(text)
    return path


def test_stability_map_finds_the_cross_coupling_threshold_speed():
    """kxy rising linearly with speed reaches c·ω1 at 5000 rpm: the first unstable speed."""
    from drivedyn.logdec import logdec_map

    q_star = C_B * undamped_first_frequency()
    table = BearingCoefficients((0.0, 10000.0), (K_B,), (0.0, 2 * q_star), (0.0, -2 * q_star), (K_B,), (C_B,), (0.0,), (0.0,), (C_B,))
    drive = dd.Drive(shaft_on(dd.Bearing.by_coefficients(table)))
    smap = logdec_map(drive, np.linspace(0.0, 8000.0, 9), count=4)
    assert smap.log_decrements[0].min() > 0 and smap.log_decrements[-1].min() < 0
    assert abs(smap.first_unstable_rpm - 5000.0) < 1.0  # the decrement is linear in q to first order
