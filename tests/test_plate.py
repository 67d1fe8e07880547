"""Annular Kirchhoff plate (a flexible gear body): Rayleigh–Ritz against the exact Bessel solution.

Clamped at the bore, free at the rim; radius ratios 0.1 … 0.7, 0 … 3 nodal diameters, the first
four modes of each (0 … 3 nodal circles).  The two solutions share nothing but the physics: one is
the root of a 4 × 4 determinant of Jn, Yn, In, Kn, the other an eigenproblem on polynomials.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from drivedyn.errors import InputError
from drivedyn.plate import AnnularPlate, exact_frequency_parameters, radial_matrices, ritz_frequency_parameters

RATIOS = (0.1, 0.3, 0.5, 0.7)


@pytest.mark.parametrize("ratio", RATIOS)
@pytest.mark.parametrize("n", range(4))
def test_ritz_matches_bessel_to_1e6(ratio, n):
    exact = exact_frequency_parameters(ratio, n, 4)
    ritz = ritz_frequency_parameters(ratio, n, 20)[:4]
    assert np.all(np.abs(ritz / exact - 1) < 1e-6), (ratio, n, ritz, exact)


@pytest.mark.parametrize("ratio", (0.1, 0.5))
def test_ritz_converges_from_above(ratio):
    """Rayleigh–Ritz on nested bases: every frequency an upper bound, the error falling with size."""
    exact = exact_frequency_parameters(ratio, 2, 3)
    errors = []
    for size in (5, 7, 9, 11):
        ritz = ritz_frequency_parameters(ratio, 2, size)[:3]
        assert np.all(ritz >= exact * (1 - 1e-10))
        errors.append(np.max(ritz / exact - 1))
    assert all(b < a / 3 for a, b in itertools.pairwise(errors)), errors


def test_exact_roots_are_ordered_and_distinct():
    lam = exact_frequency_parameters(0.3, 1, 6)
    assert np.all(np.diff(lam) > 1.0)
    # the higher roots approach the beam-like spacing (k(b − a) ≈ (j + ½)π for the clamped–free strip)
    k = np.sqrt(lam) * (1 - 0.3)
    assert np.all(np.abs(np.diff(k[-3:]) - np.pi) < 0.05)


def test_matrices_symmetric_definite():
    m, k = radial_matrices(0.02, 0.1, 1, 10, 0.3, flexural_rigidity=2.0, mass_per_area=3.0)
    for a in (m, k):
        np.testing.assert_allclose(a, a.T, atol=1e-14 * np.abs(a).max())
        np.linalg.cholesky(a)


def test_dimensional_plate_frequencies_scale():
    """λ² = ω b²√(ρh/D): doubling all lengths halves the frequency (h/b kept), E·4 doubles it."""
    base = AnnularPlate("g", 0.02, 0.1, 0.005, 206e9, 0.3, 7850)
    f = base.exact_frequencies_hz(0, 2)
    big = AnnularPlate("g", 0.04, 0.2, 0.01, 206e9, 0.3, 7850)
    stiff = AnnularPlate("g", 0.02, 0.1, 0.005, 4 * 206e9, 0.3, 7850)
    np.testing.assert_allclose(big.exact_frequencies_hz(0, 2), f / 2, rtol=1e-12)
    np.testing.assert_allclose(stiff.exact_frequencies_hz(0, 2), f * 2, rtol=1e-12)


@pytest.mark.parametrize(
    ("field", "kw"),
    [
        ("plates.g.inner_radius", {"inner_radius": 0.2}),
        ("plates.g.thickness", {"thickness": -1.0}),
        ("plates.g.poisson_ratio", {"poisson_ratio": 0.7}),
        ("plates.g.nodal_diameters", {"nodal_diameters": 2.5}),
        ("plates.g.radial_size", {"radial_size": 1}),
    ],
)
def test_bad_plate_inputs_name_the_field(field, kw):
    args = {"disk": "g", "inner_radius": 0.02, "outer_radius": 0.1, "thickness": 0.005, "youngs_modulus": 206e9,
            "poisson_ratio": 0.3, "density": 7850.0} | kw  # fmt: skip
    with pytest.raises(InputError, match=field):
        AnnularPlate(**args)
