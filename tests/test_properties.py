"""Mathematical properties and limits of drivedyn's models.

Definiteness and symmetry of the matrices, the Hamiltonian ± structure of the gyroscopic
spectrum, Rayleigh–Ritz monotonicity on nested bases, convergence, the km → 0, Ω → 0 and β → 0
limits, closed forms, the equivalence of the two formulations where they must agree, and the
forced response by modal superposition against direct solves (undamped and Rayleigh-damped).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from fe_reference import (
    beam_disk_frequencies,
    fe_static,
    from_drive_system,
    match_eigenvalues,
    torsion_disk_frequencies,
)

import drivedyn as dd
from drivedyn.solve import gyroscopic_eig

BUILDERS = {"spur-ch2": dd.spur_pair_ch2, "helical-ch3": dd.helical_pair_ch3, "belt-ch4": dd.belt_span_ch4}


@cache
def drive(
    name: str, formulation: str = "inertial", disk_lever: str = "printed", basis: dd.BasisSizes | None = None, **kw
) -> dd.Drive:
    return dd.Drive(BUILDERS[name](**kw), basis=basis, formulation=formulation, disk_lever=disk_lever)


def rel(a, b) -> np.ndarray:
    return np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(np.abs(b), 1e-3)


def assert_spd(A: np.ndarray, what: str) -> None:
    np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-13 * np.abs(A).max(), err_msg=what)
    np.linalg.cholesky(0.5 * (A + A.T))  # raises unless positive definite


def assert_psd(A: np.ndarray, what: str) -> None:
    np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-13 * max(np.abs(A).max(), 1e-300), err_msg=what)
    w = np.linalg.eigvalsh(0.5 * (A + A.T))
    assert w.min() >= -1e-11 * max(abs(w).max(), 1e-300), what


# --- matrices ------------------------------------------------------------------------------------

CASES = [
    ("spur-ch2", "inertial"),
    ("helical-ch3", "inertial"),
    ("helical-ch3", "dissertation"),
    ("belt-ch4", "inertial"),
    ("belt-ch4", "dissertation"),
]


@pytest.mark.parametrize("name, formulation", CASES)
def test_matrix_symmetry_and_definiteness(name, formulation):
    d = drive(name, formulation)
    mats = d.mats
    assert_spd(mats.M, "M (full coordinates)")
    for cat, K in mats.K_parts.items():
        assert_psd(K, f"K[{cat}]")
    assert_psd(mats.Kc, "Kc")
    np.testing.assert_allclose(mats.G, -mats.G.T, rtol=0, atol=1e-14 * max(np.abs(mats.G).max(), 1e-300))
    # independent coordinates (constraints eliminated, rigid rotation deflated): K becomes definite
    assert_spd(d.M, "M (reduced)")
    assert_spd(d.K, "K (reduced, deflated)")
    assert_psd(d.Kc, "Kc (reduced)")
    np.testing.assert_allclose(d.G, -d.G.T, rtol=0, atol=1e-14 * max(np.abs(d.G).max(), 1e-300))
    assert np.abs(d.G).max() > 0  # every disk has polar inertia, so the checks are not vacuous
    assert bool(np.abs(d.Kc).max() > 0) == (formulation == "dissertation")


@pytest.mark.parametrize(
    "name, formulation, speed, flutters",
    [
        ("helical-ch3", "inertial", 0.5, False),
        ("helical-ch3", "dissertation", 1.0, True),
        ("belt-ch4", "dissertation", 0.7, False),
    ],
)
def test_gyroscopic_spectrum_is_hamiltonian(name, formulation, speed, flutters):
    """M q'' + ΩG q' + K q = 0 with M, K symmetric and G skew: λ, −λ, λ̄ and −λ̄ are all eigenvalues."""
    d = drive(name, formulation)
    lam, _, _ = gyroscopic_eig(d.M, speed * d.G, d.K - speed**2 * d.Kc)
    for image in (-lam, lam.conj(), -lam.conj()):
        _, dist = match_eigenvalues(lam, image)
        assert dist.max() < 1e-8
    if flutters:
        assert np.abs(lam.real).max() > 1e-3  # quadruples ±σ ± iω, not just pairs
    else:
        assert np.abs(lam.real).max() < 1e-9 * np.abs(lam).max()


# --- Rayleigh–Ritz ---------------------------------------------------------------------------


@pytest.mark.parametrize("family", ["energy", "l2"])
@pytest.mark.parametrize("field", ["bending", "torsion"])
def test_rayleigh_ritz_monotone_in_basis_size(family, field):
    """Nested bases: adding basis functions never raises an eigenvalue of the non-spinning drive."""
    count = 24
    # round-off allowance: the l2 family's stiffness Gram grows like N⁸ (basis.py), the energy family's is I
    slack = 1e-12 if family == "energy" else 1e-9
    first = prev = None
    for n in range(4, 13, 2):
        b = dd.BasisSizes(n, 8, family) if field == "bending" else dd.BasisSizes(12, n, family)
        w = dd.Drive(dd.spur_pair_ch2(), basis=b).modes(count).frequencies_dimensionless
        if prev is not None:
            assert np.all(w <= prev * (1 + slack)), n
        first = w if first is None else first
        prev = w
    assert np.max((first - prev) / np.maximum(prev, 1.0)) > 1e-5  # the sizes span real convergence


def test_rayleigh_ritz_monotone_for_tip_disks_at_rest():
    prev = None
    for n in range(4, 13, 2):
        w = dd.Drive(dd.belt_span_ch4(), basis=dd.BasisSizes(n, n)).modes(12).frequencies_dimensionless
        if prev is not None:
            assert np.all(w <= prev * (1 + 1e-11) + 1e-11), n
        prev = w


def test_first_40_frequencies_converged_at_default_basis():
    default = drive("spur-ch2").modes(40).frequencies_dimensionless
    big = drive("spur-ch2", basis=dd.BasisSizes(40, 24)).modes(40).frequencies_dimensionless
    assert rel(default, big).max() < 1e-8
    w_fe, err, _ = fe_static(from_drive_system(dd.spur_pair_ch2()), 40)
    assert err.max() < 1e-6
    assert rel(default, w_fe).max() < 1e-8


# --- limits and closed forms -----------------------------------------------------------------


@cache
def decoupled_exact(count: int = 30) -> np.ndarray:
    """Spur drive without its mesh: two clamped-clamped shafts with a disk each, solved exactly, plane by plane."""
    ref = from_drive_system(dd.spur_pair_ch2())
    exact = [np.zeros(2)]  # each shaft's free rotation
    for sh, d in zip(ref.shafts, ref.disks):
        exact.append(beam_disk_frequencies(sh.length, sh.ei_v, sh.mass, d.s, d.h, d.hc, d.m, d.icy, count))
        exact.append(beam_disk_frequencies(sh.length, sh.ei_u, sh.mass, d.s, d.h, d.hc, d.m, d.icz, count))
        exact.append(torsion_disk_frequencies(sh.length, sh.gj, sh.rho_j, d.s, d.h, d.im, 4))  # roots up to ~580
    exact = np.sort(np.concatenate(exact))[:count]
    assert exact[-1] < 500  # within the range where every torsion root was requested
    return exact


def test_vanishing_mesh_stiffness_decouples_into_single_shafts():
    """km → 0: the frequencies tend to the single-shaft ones, linearly in km (first-order perturbation)."""
    exact = decoupled_exact()
    km = 1e-5  # N/m, dimensionless ≈ 5e-7
    w1 = dd.Drive(dd.spur_pair_ch2(km=km)).modes(30).frequencies_dimensionless
    w2 = dd.Drive(dd.spur_pair_ch2(km=2 * km)).modes(30).frequencies_dimensionless
    assert w1[0] == 0.0 and w1.size == exact.size
    # the relative rotation of the two shafts is held by the mesh spring alone: ω ∝ sqrt(km)
    assert w2[1] / w1[1] == pytest.approx(math.sqrt(2), rel=1e-5)
    assert rel(w1[2:], exact[2:]).max() < 2e-6  # km still acts ...
    assert rel(w1[2:], exact[2:]).max() > 1e-7
    np.testing.assert_allclose(2 * w1[2:] - w2[2:], exact[2:], rtol=1e-8)  # ... and its limit is exact


def test_very_soft_mesh_keeps_accuracy():
    exact = decoupled_exact()
    w = dd.Drive(dd.spur_pair_ch2(km=1e-9)).modes(30).frequencies_dimensionless
    # the physical effect of km = 1e-9 N/m is ~1e-10 relative; the FE reference meets 1e-9 here
    np.testing.assert_allclose(w[2:], exact[2:], rtol=1e-8)


@pytest.mark.parametrize("K1", [None, 0.9, 2.0])
def test_pure_shaft1_torsion_mode_closed_form(K1):
    """Both segments of shaft 1 have length a: the mode θ = cos(πx/2a), odd about the disk, at (π/2)·sqrt(K1/K3)/a."""
    kw = {} if K1 is None else {"K1": K1}
    system = dd.spur_pair_ch2(**kw)
    g = dd.dimensionless_groups(system)
    assert abs((1 - g["a"] - g["h1"]) - g["a"]) < 1e-12
    closed = 0.5 * math.pi * math.sqrt(g["K1"] / g["K3"]) / g["a"]
    md = dd.Drive(system).modes(30)
    k = int(np.argmin(np.abs(md.frequencies_dimensionless - closed)))
    assert md.frequencies_dimensionless[k] == pytest.approx(closed, rel=1e-10)
    fr = md.energy_fractions(k + 1)  # mode numbers are 1-based (mode 1: the rigid-body rotation)
    assert fr["torsion_1"] > 1 - 1e-9 and fr["mesh"] < 1e-12
    assert md[k + 1].energy_fractions == fr and md[k + 1].frequency_dimensionless == md.frequencies_dimensionless[k]
    if K1 is None:
        assert k + 1 == 21  # mode 21 in the dissertation's numbering (rigid mode = mode 1)
        np.testing.assert_allclose(closed, 193.918, rtol=1e-5)


@pytest.mark.parametrize("formulation", ["inertial", "dissertation"])
@pytest.mark.parametrize("name, count", [("helical-ch3", 20), ("belt-ch4", 12)])
def test_vanishing_speed_limit(name, count, formulation):
    """The gyroscopic solver at Ω = 1e-8 reproduces the symmetric solver at Ω = 0."""
    d = drive(name, formulation)
    at_rest = d.modes(count, 0.0).frequencies_dimensionless
    slow = d.modes(count, 1e-8)
    assert rel(slow.frequencies_dimensionless, at_rest).max() < 1e-6
    assert np.abs(slow.growth_rates_dimensionless).max() < 1e-9
    moving = d.modes(count, 1e-2).frequencies_dimensionless
    assert rel(moving, at_rest).max() > 1e-4  # the speed does act


def _belt_on_helical_geometry(stiffness_n_per_m: float) -> dd.DriveSystem:
    s = dd.helical_pair_ch3(beta_deg=0.0, KT=0.0)
    d1, d2 = s.disks
    return s.with_(couplings=(dd.BeltSpan("mesh", d1.name, d2.name, stiffness_n_per_m, 0.0),))


@pytest.mark.parametrize("formulation", ["inertial", "dissertation"])
def test_helix_angle_zero_is_the_spur_mesh(formulation):
    """β = 0 (and KT = 0): the mesh deflection is R1θ1 + R2θ2 − vc1 + vc2, the tangential spring of a spur mesh."""
    km = dd.presets.PRESETS["helical-ch3"].table["km"][0]
    spur = dd.Drive(_belt_on_helical_geometry(km), formulation=formulation)
    helical = drive("helical-ch3", formulation, beta_deg=0.0, KT=0.0)
    np.testing.assert_allclose(helical.mats.K_parts["mesh"], spur.mats.K_parts["belt_longitudinal"], rtol=0, atol=1e-15)
    for speed in (0.0, 0.3):
        a = helical.modes(20, speed).eigenvalues
        b = spur.modes(20, speed).eigenvalues
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    # and the helical model is continuous at β = 0
    tiny = drive("helical-ch3", formulation, beta_deg=1e-4, KT=0.0).modes(20, 0.3).frequencies_dimensionless
    assert rel(tiny, helical.modes(20, 0.3).frequencies_dimensionless).max() < 1e-6


@pytest.mark.parametrize("name, count", [("helical-ch3", 20), ("belt-ch4", 12)])
def test_dissertation_with_rigid_lever_equals_inertial_at_rest(name, count):
    inertial = drive(name, "inertial").modes(count, 0.0).frequencies_dimensionless
    rigid = drive(name, "dissertation", "rigid").modes(count, 0.0).frequencies_dimensionless
    printed = drive(name, "dissertation", "printed").modes(count, 0.0).frequencies_dimensionless
    assert rel(rigid, inertial).max() < 1e-12
    assert rel(printed, inertial).max() > 1e-2  # the printed lever changes the inertia even at rest


# --- forced response ---------------------------------------------------------------------------


def _sweep_avoiding(freqs: np.ndarray, lo: float, hi: float, n: int) -> np.ndarray:
    """A sweep with the points within 0.1 % of a natural frequency dropped (undamped: no exact resonance)."""
    p = np.linspace(lo, hi, n)
    p = p[np.min(np.abs(p[:, None] - freqs[None, :]), axis=1) > 1e-3 * p]
    assert p.size > 0.8 * n
    return p


def _assert_outputs_equal(a: dict, b: dict, rtol: float) -> None:
    """Outputs agree to rtol of their own sweep maximum; an output that vanishes identically (the
    uncoupled plane of a spur drive under STE) must vanish in both, to round-off of the largest."""
    assert set(b) <= set(a)
    big = max(np.abs(v).max() for v in b.values())
    for k, v in b.items():
        scale = np.abs(v).max()
        if scale < 1e-9 * big:
            assert np.abs(a[k]).max() < 1e-9 * big, k
        else:
            np.testing.assert_allclose(a[k], v, rtol=rtol, atol=rtol * scale, err_msg=k)


RESPONSE_CASES = {
    "spur-ch2 STE": ("spur-ch2", lambda s: dd.STE(), 0.0, (5.0, 300.0)),
    "helical-ch3 STE": ("helical-ch3", lambda s: dd.STE(), 0.2, (0.01, 0.5)),
    "belt-ch4 force": (
        "belt-ch4",
        lambda s: dd.ShaftForce(shaft=1, plane="coupled", x=0.5 * s.shafts[0].length),
        0.2,
        (0.01, 0.5),
    ),
}


@pytest.mark.parametrize("case", list(RESPONSE_CASES))
def test_modal_superposition_equals_direct_solve(case):
    name, excitation, speed, (lo, hi) = RESPONSE_CASES[case]
    d = drive(name)
    exc = excitation(d.system)
    md = d.modes(d.red.rigid_count + d.dof, speed)
    p = _sweep_avoiding(md.frequencies_dimensionless, lo, hi, 37)
    modal = d.response(exc, p, damping=0.0, speed=speed).outputs
    direct = d.direct_response(exc, p, speed=speed)
    _assert_outputs_equal(modal, direct, 1e-7)


def test_rayleigh_damping_equals_modal_damping():
    """C = αM + βK is diagonalised by the undamped modes with ζ_k = (α/ω_k + βω_k)/2."""
    d = drive("spur-ch2")
    alpha, beta = 0.5, 2e-5
    md = d.modes(d.red.rigid_count + d.dof)
    w = md.frequencies_dimensionless
    zeta = np.where(md.rigid, 0.0, 0.5 * (alpha / np.where(w > 0, w, 1.0) + beta * w))
    assert zeta.max() < 1 and zeta[1] > 0.01  # damping that matters, within the accepted range
    p = np.linspace(5.0, 300.0, 41)
    modal = d.response(dd.STE(), p, damping=zeta).outputs
    f = d.red.T.T @ d.load_vector(dd.STE())
    rows, _ = d.output_rows()
    R = np.array(list(rows.values())) @ d.red.T
    C = alpha * d.M + beta * d.K
    direct = np.array([R @ np.linalg.solve(d.K - pk**2 * d.M + 1j * pk * C, f) for pk in p]).T
    _assert_outputs_equal(modal, {k: direct[j] for j, k in enumerate(rows)}, 1e-8)
