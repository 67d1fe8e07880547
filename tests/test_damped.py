"""Damped modes against closed forms: the generalized eigen-solve keeps its accuracy at any basis size.

Reference: an Euler–Bernoulli beam on two translational spring–damper supports, whose complex
roots λ solve a 4×4 characteristic determinant (written here, independently of drivedyn's
discretisation) refined by a secant iteration from drivedyn's own eigenvalue.
"""

from __future__ import annotations

import cmath

import numpy as np
import pytest
from scipy.optimize import newton

import drivedyn as dd

E, G, RHO, D = 2.0e11, 8.0e10, 7800.0, 0.05


def damped_beam(k_dimensionless: float, c_dimensionless: float) -> dd.DriveSystem:
    def system(k, c):
        b = dd.Bearing.flexible(k, damping=c)
        return dd.DriveSystem("damped beam", (dd.Shaft.circular("s", 1.0, D, E, G, RHO, left_bearing=b, right_bearing=b),), ())

    sc = dd.Scales.of(system(1.0, 0.0))
    return system(k_dimensionless * sc.translational_stiffness, c_dimensionless * sc.translational_stiffness * sc.time)


def exact_root(system: dd.DriveSystem, guess: complex) -> complex:
    """Root λ (1/s) of the beam on spring–dampers k + cλ nearest to ``guess``.

    W = a cos βx + b sin βx + c cosh βx + d sinh βx with β⁴ = −ρAλ²/EI; W'' = 0 at both ends,
    EI W'''(0) = −(k + cλ) W(0), EI W'''(L) = (k + cλ) W(L).
    """
    shaft = system.shafts[0]
    b = shaft.left_bearing
    EI, rA, L = shaft.bending_rigidity_coupled, shaft.mass_per_length, shaft.length

    def det(lam):
        beta = (-rA * lam**2 / EI) ** 0.25
        kk = b.stiffness_coupled + b.damping_coupled * lam

        def rows(x):
            c, s, ch, sh = cmath.cos(beta * x), cmath.sin(beta * x), cmath.cosh(beta * x), cmath.sinh(beta * x)
            return [c, s, ch, sh], [-c, -s, ch, sh], [s, -c, sh, ch]  # W, W''/β², W'''/β³

        W0, W20, W30 = rows(0.0)
        WL, W2L, W3L = rows(L)
        g = kk / (EI * beta**3)
        m = np.array([W20, W2L, [p + g * q for p, q in zip(W30, W0)], [p - g * q for p, q in zip(W3L, WL)]])
        return np.linalg.det(m) / cmath.cosh(beta * L)

    return complex(newton(det, guess, tol=1e-10 * abs(guess), maxiter=100))


def bending_roots(drive: dd.Drive, count: int) -> np.ndarray:
    """One root per u/v pair of the damped bending modes (λ in 1/s)."""
    md = drive.modes(2 * count + 6)
    fr = md.energy_fractions()
    lam = [md.eigenvalues[j] for j in range(md.count) if not md.rigid[j] and fr["torsion_1"][j] < 0.5]
    return np.array(lam[::2][:count]) / drive.scales.time


@pytest.mark.parametrize("bending", [12, 18, 30])
def test_damped_roots_match_closed_form_at_every_basis_size(bending):
    """Frequencies to 1e-12 and decay rates to 1e-9 (relative) whatever the basis size.

    cond(M) grows from 5e7 (12 functions) to 6e10 (30); with M inverted explicitly the decay
    rate of the lightly damped first mode (ζ ≈ 9e-4) was off by 5e-7 at 30 functions.
    """
    system = damped_beam(300.0, 0.5)
    drive = dd.Drive(system, dd.BasisSizes(bending, 8))
    assert np.linalg.cond(drive.M) > 1e7  # the test is about an ill-conditioned M
    ours = bending_roots(drive, 2)
    exact = np.array([exact_root(system, lam) for lam in ours])
    zeta = -exact.real / np.abs(exact)
    assert 5e-4 < zeta[0] < 2e-3 and zeta[1] > 5e-3  # a lightly and a moderately damped mode
    np.testing.assert_allclose(ours.imag, exact.imag, rtol=1e-12)
    np.testing.assert_allclose(ours.real, exact.real, rtol=1e-9)
    # the reported per-mode quantities follow from the same roots
    md = drive.modes(8)
    k = np.argmin(np.abs(md.eigenvalues / drive.scales.time - exact[0]))
    delta = -2 * np.pi * exact[0].real / exact[0].imag
    np.testing.assert_allclose(md.damping_ratios[k], zeta[0], rtol=1e-9)
    np.testing.assert_allclose(md.log_decrements[k], delta, rtol=1e-9)


def test_damped_response_superposition_equals_direct_solve_to_round_off():
    """Modal superposition from the generalized solve's left eigenvectors (no M⁻¹) = direct solve."""
    beam = damped_beam(300.0, 0.5)
    disk = dd.Disk("rotor", "s", 0.4, 0.05, 0.025, 8.0, 0.05, 0.03, 0.03, 0.12)
    drive = dd.Drive(dd.DriveSystem("damped rotor", beam.shafts, (disk,)), dd.BasisSizes(30, 8))
    force = dd.ShaftForce(1, "coupled", 0.37)
    p = np.linspace(1.0, 40.0, 23)
    modal = drive.response(force, p, damping=0.0)
    direct = drive.direct_response(force, p)
    scale = max(np.abs(v).max() for v in direct.values())
    for key in direct:
        np.testing.assert_allclose(modal.outputs[key], direct[key], rtol=0, atol=1e-9 * scale)
