"""Parametric (mesh-stiffness) stability: Floquet (Magnus monodromy) and Hill checked against the
Mathieu equation's known transition curves, against each other, against an independent
integrator (scipy DOP853) and against the constant-spring limit."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from drivedyn.parametric import floquet_multipliers, hill_exponents, mesh_stability, monodromy, periodic_system


def mathieu(delta, eps, zeta=0.0):
    """x'' + 2ζ√δ x' + (δ + ε cos t) x = 0 as (A0, A1), ω = 1, T = 2π."""
    return periodic_system(1.0, 2 * zeta * math.sqrt(max(delta, 0.0)), delta, eps)


def growth_floquet(delta, eps):
    return float(np.log(np.abs(floquet_multipliers(*mathieu(delta, eps), 1.0, 400)).max()))


def growth_hill(delta, eps):
    return float(hill_exponents(*mathieu(delta, eps), 1.0, 12).real.max() * 2 * math.pi)


TOL = 1e-7  # log|μ| above this counts as growth (undamped stable side: |μ| = 1 to ~1e-12)


def boundary(growth, a, b, eps):
    """δ in (a, b) where the growth turns on (a stable, b unstable or vice versa), by bisection."""
    return brentq(lambda d: growth(d, eps) - TOL, a, b, xtol=1e-10)


EPS = 0.1
# Known transition curves of x'' + (δ + ε cos t) x = 0 (Rand, Lecture Notes on Nonlinear Vibrations, ch. 5;
# from Abramowitz & Stegun 20.2.25 with a = 4δ, q = 2ε): the n = 1 tongue to O(ε³), the n = 2 tongue
# to O(ε⁴).  (A&S's −763q⁴/13824 is −763ε⁴/3456 in ε: with the printed 13824 the series would be
# off by 1.7e-5 at ε = 0.1, which both methods below show.)
SERIES = {
    "1/4 lower": 0.25 - EPS / 2 - EPS**2 / 8 + EPS**3 / 32,
    "1/4 upper": 0.25 + EPS / 2 - EPS**2 / 8 - EPS**3 / 32,
    "1 lower": 1 - EPS**2 / 12 + 5 * EPS**4 / 3456,
    "1 upper": 1 + 5 * EPS**2 / 12 - 763 * EPS**4 / 3456,
}
SERIES_ERR = {"1/4 lower": 1e-6, "1/4 upper": 1e-6, "1 lower": 1e-7, "1 upper": 1e-6}  # the next terms: O(ε⁴), O(ε⁶)
BRACKETS = {"1/4 lower": (0.1, 0.25), "1/4 upper": (0.25, 0.4), "1 lower": (0.99, 1.0), "1 upper": (1.0, 1.01)}


@pytest.mark.parametrize("name", list(SERIES))
def test_mathieu_transition_curves_floquet_and_hill(name):
    a, b = BRACKETS[name]
    d_floquet = boundary(growth_floquet, a, b, EPS)
    d_hill = boundary(growth_hill, a, b, EPS)
    assert abs(d_floquet - SERIES[name]) < SERIES_ERR[name]
    assert abs(d_hill - d_floquet) < 1e-6  # two independent methods, one boundary


def test_mathieu_inside_and_outside_tongues():
    # inside the n = 1 tongue the multiplier is real and > 1; away from the tongues |μ| = 1
    assert growth_floquet(0.25, 0.1) > 0.01
    assert abs(growth_floquet(0.5, 0.1)) < 1e-9
    assert abs(growth_floquet(0.25, 0.0)) < 1e-12
    # the growth rate at the tongue centre, first order in ε: x'' + ω0²(1 + h cos 2ω0t) x = 0 grows at
    # σ = h·ω0/4 (Landau & Lifshitz §27); here ω0 = 1/2, h = 4ε, so σ = ε/2
    assert growth_floquet(0.25, 0.04) / (2 * math.pi) == pytest.approx(0.02, rel=1e-2)


def test_constant_spring_multiplier_is_exp_minus_zeta_omega_T():
    for delta, zeta in ((0.7, 0.05), (3.3, 0.01)):
        mu = np.abs(floquet_multipliers(*mathieu(delta, 0.0, zeta), 1.0, 64))
        assert mu.max() == pytest.approx(math.exp(-zeta * math.sqrt(delta) * 2 * math.pi), rel=1e-12)


def test_magnus_monodromy_matches_dop853():
    rng = np.random.default_rng(1)
    n = 3
    Q = rng.standard_normal((n, n))
    K0 = Q @ Q.T + n * np.eye(n)
    K1 = 0.3 * np.outer(Q[0], Q[0])
    A0, A1 = periodic_system(np.eye(n), 0.02 * np.eye(n), K0, K1)
    omega = 1.7
    ref = np.column_stack([solve_ivp(lambda t, x: (A0 + math.cos(omega * t) * A1) @ x, (0, 2 * math.pi / omega), e,
                                     method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1] for e in np.eye(2 * n)])  # fmt: skip
    assert np.abs(monodromy(A0, A1, omega, 400) - ref).max() < 1e-8 * np.abs(ref).max()


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    import drivedyn as dd
    from drivedyn.templates import TEMPLATES

    p = tmp_path_factory.mktemp("spur") / "spur.toml"
    p.write_text(TEMPLATES["spur"])
    return dd.Drive(p, formulation=None), p


def test_drive_constant_spring_limit(drive):
    d, _ = drive
    om = d.speed_of("3000 rpm")
    ch = mesh_stability(d, 16, [om], [0.0], 0.03, modes=6)
    # the constant-spring system's own eigenvalues (first order, the same reduced matrices)
    from drivedyn.solve import symmetric_modes

    w2, X = symmetric_modes(d.M, d.K, 6)
    w = np.sqrt(w2)
    A0, _ = periodic_system(
        np.eye(6), np.diag(0.06 * w) + om * X.T @ d.G @ X + X.T @ d.C @ X, np.diag(w2) - om**2 * X.T @ d.Kc @ X, 0 * np.eye(6)
    )
    T = 2 * math.pi / (16 * om)
    assert ch.max_multiplier[0, 0] == pytest.approx(math.exp(np.linalg.eigvals(A0).real.max() * T), rel=1e-10)
    # and, as the gyroscopic coupling is weak at this speed, ≈ exp(−ζ ω1 T)
    assert ch.max_multiplier[0, 0] == pytest.approx(math.exp(-0.03 * w[0] * T), rel=1e-3)


def test_drive_principal_resonance_found_and_hill_agrees(drive):
    d, _ = drive
    from drivedyn.solve import symmetric_modes

    ch0 = mesh_stability(d, 16, [d.speed_of("3000 rpm")], [0.0], 0.01, modes=6)
    k = int(np.argmax(ch0.mesh_fraction))  # the mode that loads the mesh most (kept index 4: drive mode 6, 4.9 kHz, 84 %)
    assert ch0.mesh_fraction[k] > 0.5
    w2, X = symmetric_modes(d.M, d.K, 6)
    om_res = 2 * math.sqrt(w2[k]) / 16  # mesh frequency = 2 ω_k: its principal parametric resonance
    speeds = om_res * np.array([0.85, 1.0, 1.15])
    ch = mesh_stability(d, 16, speeds, [0.0, 0.3], 0.01, modes=6)
    assert np.all(ch.max_multiplier[0] < 1)
    # Mathieu estimate of the tongue centre, x'' + ω²(1 + h cos 2ωt) x: growth h·ω/4 − ζω with h = ε·fraction
    sigma = (0.3 * ch0.mesh_fraction[k] / 4 - 0.01) * math.sqrt(w2[k])
    T = 2 * math.pi / (16 * om_res)
    assert ch.max_multiplier[1, 1] == pytest.approx(math.exp(sigma * T), rel=0.05)
    assert ch.max_multiplier[1, 1] > 1 > max(ch.max_multiplier[1, 0], ch.max_multiplier[1, 2])
    # Hill's method on the same reduced system at the resonance
    from drivedyn.assemble import coupling_categories
    from drivedyn.solve import reduced_parts

    K1 = X.T @ reduced_parts(d.mats, d.red)[coupling_categories(d.system, d.system.couplings[0])["delta"]] @ X
    om = om_res
    A0, A1 = periodic_system(
        np.eye(6),
        np.diag(0.02 * np.sqrt(w2)) + om * X.T @ d.G @ X + X.T @ d.C @ X,
        np.diag(w2) - om**2 * X.T @ d.Kc @ X,
        0.3 * K1,
    )
    lam = hill_exponents(A0, A1, 16 * om, 16)
    assert math.exp(lam.real.max() * T) == pytest.approx(ch.max_multiplier[1, 1], rel=1e-6)


def test_cli_stability_json_and_plot(drive, tmp_path):
    from drivedyn.cli import main

    _, path = drive
    png = tmp_path / "chart.png"
    r = CliRunner().invoke(main, ["stability", str(path), "--teeth", "16", "--speeds", "5000:15000:4 rpm", "--variation", "0,0.3",
                                  "--damping", "0.02", "--modes", "4", "--json", "--plot", str(png)])  # fmt: skip
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["speeds_rpm"] == pytest.approx([5000, 8333.333, 11666.667, 15000], rel=1e-6)
    assert out["variation"] == [0.0, 0.3]
    assert np.array(out["max_multiplier"]).shape == (2, 4)
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("args,field", [
    (["--teeth", "0"], "--teeth"),
    (["--variation", "1.5"], "variation"),
    (["--speeds", "0:100:3 rpm"], "speeds"),
    (["--damping", "-0.1"], "damping"),
])  # fmt: skip
def test_cli_stability_bad_input_one_line(drive, args, field):
    from drivedyn.cli import main

    _, path = drive
    base = {"--teeth": "16", "--speeds": "5000:6000:2 rpm", "--variation": "0.1", "--damping": "0.02"}
    base.update(dict(zip(args[::2], args[1::2])))
    r = CliRunner().invoke(main, ["stability", str(path), *[x for kv in base.items() for x in kv]])
    assert r.exit_code == 2
    assert field in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_meissner_rectangular_wave_exact_and_hill_converges():
    # x'' + δ(1 + ε·s(t)) x = 0 with s = +a on half the period, −a on the other (a rectangle of mean 0):
    # the monodromy is the product of two matrix exponentials (exact); Magnus with the steps on the jump
    # is exact on each constant piece
    from scipy.linalg import expm

    delta, eps = 0.3, 0.4
    A0, A1 = periodic_system(1.0, 0.0, delta, delta * eps)

    def square(th):
        return np.where(np.mod(th, 2 * math.pi) < math.pi, 1.0, -1.0)

    exact = expm((A0 - A1) * math.pi) @ expm((A0 + A1) * math.pi)
    assert np.abs(monodromy(A0, A1, 1.0, 64, square) - exact).max() < 1e-12
    mu = np.abs(np.linalg.eigvals(exact)).max()
    assert mu > 1.01  # δ = 0.3, ε = 0.4: inside the first tongue of the Meissner equation
    # Hill with the square wave's Fourier series (κ_n = 2/(iπn) for odd n) converges to it
    N = 301
    n = np.arange(-N, N + 1)
    kap = np.where(n % 2 == 1, 2 / (1j * math.pi * np.where(n == 0, 1, n)), 0.0)
    lam = hill_exponents(A0, A1, 1.0, 160, kap)
    assert math.exp(lam.real.max() * 2 * math.pi) == pytest.approx(mu, rel=2e-3)


def test_general_wave_floquet_and_hill_agree(drive):
    from drivedyn.mesh_response import MeshWave

    w = MeshWave.contact_ratio(1.46, smoothing=0.1, orders=12)
    rng = np.random.default_rng(3)
    Q = rng.standard_normal((2, 2))
    A0, A1 = periodic_system(np.eye(2), 0.01 * np.eye(2), np.diag([1.0, 2.3]), 0.5 * np.outer(Q[0], Q[0]))
    for omega in (0.9, 1.6, 2.05):
        mu_f = np.abs(np.linalg.eigvals(monodromy(A0, A1, omega, 600, lambda t: w.values(t) - 1))).max()
        lam = hill_exponents(A0, A1, omega, 40, w.two_sided())
        assert math.exp(lam.real.max() * 2 * math.pi / omega) == pytest.approx(mu_f, rel=1e-7)


def test_unstable_solution_names_the_pumped_mode(drive):
    d, _ = drive
    from drivedyn.solve import symmetric_modes

    ch0 = mesh_stability(d, 16, [d.speed_of("3000 rpm")], [0.0], 0.01, modes=6)
    k = int(np.argmax(ch0.mesh_fraction))
    w2, _ = symmetric_modes(d.M, d.K, 6)
    om_res = 2 * math.sqrt(w2[k]) / 16
    ch = mesh_stability(d, 16, [om_res], [0.0, 0.3], 0.01, modes=6)
    assert ch.dominant_mode[0, 0] == 0 and ch.mode_numbers[k] == k + 1 + d.red.rigid_count
    assert ch.dominant_mode[1, 0] == ch.mode_numbers[k]  # the drive's own numbering (mode 1: rigid rotation)
    (sol,) = ch.unstable_solutions
    assert sol["mode_energy_fraction"][int(ch.mode_numbers[k])] > 0.9
    # the strain energy of the growing solution is that of the mode: its mesh share
    assert sol["strain_energy_fraction"]["mesh"] == pytest.approx(ch0.mesh_fraction[k], rel=0.1)
