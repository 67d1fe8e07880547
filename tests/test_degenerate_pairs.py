"""Degenerate pairs (equal to round-off) come out in one deterministic basis: the one diagonalising the
uncoupled-plane projection, so a u/v bending pair reads 0.0/1.0 in modes, sweeps, tables and bars."""

from __future__ import annotations

import numpy as np
import pytest

from drivedyn.analysis import Drive
from drivedyn.presets import PRESETS
from drivedyn.solve import canonical_degenerate
from drivedyn.study.sweep import preset_factory, sweep

U = ("bending_1_uncoupled", "bending_2_uncoupled")


def _pairs(w, rtol=1e-9):
    return [(k, k + 1) for k in range(w.size - 1) if abs(w[k + 1] - w[k]) <= rtol * w[k]]


@pytest.fixture(scope="module")
def variant():
    # not the nominal data: shorter shafts and a stiffer shaft 1 (the disks stay mid-span, planes equal)
    return Drive(preset_factory(PRESETS["spur-ch2"], lengths_scale=0.9, K1=1.1)())


def test_pairs_read_one_and_zero_on_a_variant(variant):
    m = variant.modes(30)
    w = m.frequencies_dimensionless
    fr = m.energy_fractions()
    pairs = _pairs(w)
    assert len(pairs) >= 3  # the antisymmetric u/v bending pairs
    for a, b in pairs:
        u = [sum(float(fr[c][k]) for c in U) for k in (a, b)]
        assert u == pytest.approx([0.0, 1.0], abs=1e-9), (a + 1, b + 1, u)
    # still mass-normalised eigenvectors of the reduced problem
    X = np.real(np.linalg.lstsq(variant.red.T, m.shapes[:, variant.red.rigid_count :], rcond=None)[0])
    assert np.allclose(X.T @ variant.M @ X, np.eye(X.shape[1]), atol=1e-9)
    w2 = (w[variant.red.rigid_count :]) ** 2
    assert np.allclose(variant.K @ X, variant.M @ X * w2, atol=1e-7 * w2.max())


def test_rotation_is_independent_of_the_basis_lapack_returned():
    # an arbitrary rotation of a degenerate group maps back to the same canonical vectors
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    M = A @ A.T + 6 * np.eye(6)
    Lm = np.linalg.cholesky(M)
    X = np.linalg.solve(Lm.T, np.eye(6))  # Xᵀ M X = I
    w2 = np.array([1.0, 2.0, 2.0, 3.0, 5.0, 5.0])
    P = np.diag(rng.uniform(0.1, 1.0, 6))
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.eye(6)
    R[1:3, 1:3] = [[c, -s], [s, c]]
    R[4:6, 4:6] = [[s, c], [c, -s]]  # a reflection too
    ref = canonical_degenerate(w2, X, P)
    assert np.allclose(canonical_degenerate(w2, X @ R, P), ref, atol=1e-12)
    assert np.allclose(ref.T @ M @ ref, np.eye(6), atol=1e-12)
    G = ref.T @ P @ ref
    assert abs(G[1, 2]) < 1e-12 and abs(G[4, 5]) < 1e-12 and G[1, 1] <= G[2, 2] and G[4, 4] <= G[5, 5]
    assert np.allclose(ref[:, [0, 3]], X[:, [0, 3]])  # simple modes untouched


def test_sweep_bars_read_one_and_zero():
    r = sweep(preset_factory(PRESETS["spur-ch2"]), "K1", np.array([0.8, 1.0, 1.2]), count=26, progress=False)
    for b in (24, 25):
        f = r.branch_fractions(b)
        u = f["bending_2_uncoupled"][1]
        assert u == pytest.approx(0.0 if b == 24 else 1.0, abs=1e-9)
