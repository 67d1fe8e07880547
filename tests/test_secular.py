"""The secular-equation path of rank-one blocks (drivedyn.study.secular) against independent solves:
exact rational arithmetic of the secular function, dense eigen-solves, Rayleigh quotients."""

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla

from drivedyn.study import batch, secular
from drivedyn.study.batch import ParametricModel, SystemSpec, _sygvd


def _f_exact(d, z, rho, mu) -> Fraction:
    """1/ρ + Σ z_i²/(d_i − μ) in exact rational arithmetic."""
    m = Fraction(mu)
    return 1 / Fraction(rho) + sum(Fraction(zi) ** 2 / (Fraction(di) - m) for zi, di in zip(z, d))


@pytest.fixture(scope="module")
def poles():
    rng = np.random.default_rng(7)
    d = np.sort(rng.uniform(1.0, 100.0, 30))
    z = rng.standard_normal(30) * np.exp(rng.uniform(-6, 0, 30))
    return d, z


@pytest.mark.parametrize("rho", [-50.0, -0.3, 1e-9, 0.7, 40.0, -1e6, 1e6])
def test_roots_match_a_dense_solve(poles, rho):
    """Both signs of ρ, a tiny and a huge one: the lowest roots equal eigvalsh of diag(d) + ρzzᵀ
    (to its own accuracy, ε‖A‖) and the eigenvectors (Λ − μ)⁻¹z are its eigenvectors."""
    d, z = poles
    mu, rd, res = secular.secular_roots(d, z**2, np.array([rho]), 20)
    A = np.diag(d) + rho * np.outer(z, z)
    w, V = np.linalg.eigh(A)
    scale = np.abs(w).max() * 1e-14
    np.testing.assert_allclose(mu[0], w[:20], rtol=1e-13, atol=scale)
    assert np.all(res <= 1e-14)
    y = z[None, :] * rd[0]  # (Λ − μ)⁻¹z
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    gap = np.minimum(np.abs(np.diff(w)[:20]), np.abs(np.diff(np.r_[-np.inf, w])[:20]))
    ok = gap > 1e-6 * np.abs(w[:20])
    mac = np.abs(np.sum(y.T * V[:, :20], axis=0)) ** 2
    np.testing.assert_allclose(mac[ok], 1.0, atol=1e-10)


@pytest.mark.parametrize("rho", [-50.0, 0.7, 1e6])
def test_roots_are_exact_to_round_off(poles, rho):
    """The secular function in exact arithmetic changes sign within one part in 1e14 of each
    computed root: the roots are exact to round-off (no reference eigen-solve needed)."""
    d, z = poles
    mu, _, _ = secular.secular_roots(d, z**2, np.array([rho]), 20)
    for m in mu[0, ::3]:
        h = 1e-14 * abs(m)
        lo, hi = _f_exact(d, z, rho, m - h), _f_exact(d, z, rho, m + h)
        assert lo * hi <= 0, (m, float(lo), float(hi))


def _pencil(rng, n, repeated=True):
    """K0, M0 (n × n, SPD) with known modes; an exactly repeated eigenvalue and a mode v misses."""
    lam = np.sort(rng.uniform(1.0, 50.0, n))
    if repeated:
        lam[5] = lam[4]
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    L = np.tril(rng.standard_normal((n, n))) + 3 * np.eye(n)
    Minv_half = np.linalg.inv(L)  # Φ = L⁻ᵀ Q is M-orthonormal for M = L Lᵀ
    Phi = Minv_half.T @ Q
    M0 = L @ L.T
    K0 = M0 @ Phi @ np.diag(lam) @ Phi.T @ M0
    zt = rng.standard_normal(n)
    zt[9] = 0.0  # mode 10 untouched by the term
    v = M0 @ Phi @ zt
    return 0.5 * (K0 + K0.T), M0, v / np.linalg.norm(v)


@pytest.mark.parametrize("dp", [-2.0, 0.05, 3.0, 1e4])
def test_rank_one_form_with_repeated_and_untouched_modes(dp):
    """An exactly repeated eigenvalue (rotated, one member deflated) and a mode with z_i = 0:
    eigenvalues equal the dense generalised solve, vectors satisfy K x = ω² M x."""
    rng = np.random.default_rng(11)
    K0, M0, v = _pencil(rng, 24)
    s = 2.5
    ro = secular.rank_one(M0, K0, s * np.outer(v, v), 1)
    assert ro is not None and ro.still.size >= 2  # the repeated pair's second member and mode 10
    w2, Y, res = secular.solve(ro, np.array([dp * s]), 12)
    assert np.all(res <= 1e-14)
    K = K0 + dp * s * np.outer(v, v)
    ref = sla.eigh(K, M0, eigvals_only=True)[:12]
    np.testing.assert_allclose(w2[0], ref, rtol=1e-12)
    X = ro.Phi @ Y[0]
    r = np.linalg.norm(K @ X - (M0 @ X) * w2[0], axis=0) / (w2[0] * np.linalg.norm(M0 @ X, axis=0))
    assert r.max() < 1e-11
    np.testing.assert_allclose(X.T @ M0 @ X, np.eye(12), atol=1e-10)


def test_not_rank_one_is_refused():
    rng = np.random.default_rng(2)
    K0, M0, v = _pencil(rng, 10, repeated=False)
    u = rng.standard_normal(10)
    assert secular.rank_one(M0, K0, np.outer(v, v) + 1e-6 * np.outer(u, u), 1) is None


def _rayleigh_reference(pm, b, coef, k):
    """ω² of each block by two dense solves (K factored, as the engine, and M factored), each
    refined to the Rayleigh quotient of its vector on the block's full matrices; per mode the
    one of the smaller residual (factoring K loses ε·ω²/ω_1² on the high modes of a soft mesh,
    factoring M loses ε·ω_max²/ω² on the low ones)."""
    M, K = pm.mass(b, coef), pm.stiffness(b, coef)
    _, X1 = _sygvd(M, K, k, True)
    X2 = np.array([sla.eigh(K[i], M[i], subset_by_index=(0, k - 1))[1] for i in range(K.shape[0])])
    out = []
    for X in (X1, X2):
        MX, KX = M @ X, K @ X
        rq = np.einsum("nik,nik->nk", X, KX) / np.einsum("nik,nik->nk", X, MX)
        res = np.linalg.norm(KX - MX * rq[:, None, :], axis=1) / (rq * np.linalg.norm(MX, axis=1))
        out.append((rq, res, X))
    (rq1, r1, X1), (rq2, r2, X2) = out
    first = r1 <= r2
    return np.where(first, rq1, rq2), np.where(first[:, None, :], X1, X2), M


@pytest.mark.parametrize(
    "preset, name",
    [("spur-ch2", "km"), ("helical-ch3", "km"), ("helical-ch3", "KT"), ("belt-ch4", "kb"), ("gear-train-2stage", "km1")],
)
def test_blocks_equal_the_dense_solve(preset, name):
    """Every rank-one block (mesh stiffness, mesh tilt stiffness, belt span spring) at points on
    both sides of the nominal value, near zero and 50× beyond: frequencies equal the Rayleigh
    quotients of the dense solve to 1e-12, shapes by MAC, energies and ∂ω/∂p as the dense path."""
    pm = ParametricModel(SystemSpec.of(preset), (name,))
    p0 = pm.nominal[0]
    v = np.array([0.02, 0.5, 0.9, 1.0, 1.3, 2.0, 50.0]) * p0
    coef = pm.coefficients(v[:, None])
    used = 0
    for b in pm.blocks(False):
        if not b.varies:
            continue
        ro = pm._rank_one(b)
        assert ro is not None
        used += 1
        k = min(30, b.dof)
        ev, X, e, d, _, _ = pm._secular_points(b, ro, coef, k, True, True, True, False)
        w2 = -(ev**2).real
        rq, Xd, M = _rayleigh_reference(pm, b, coef, k)
        # 1e-12 around the nominal value; the pencils 50× softer are worse conditioned (a belt
        # span at 0.02×: ω_1² = 2e-5 beside ω_max² = 6e7), and 50× stiffer the reference's matrix
        # carries Δp × the round-off of the split's finite-difference derivative (the secular
        # path takes the term as exactly rank one: see the fresh-Drive check below)
        rtol = 1e-12 * np.maximum.reduce([np.ones_like(v), np.abs(v / p0 - 1), p0 / v])[:, None]
        assert np.all(np.abs(w2 - rq) <= rtol * rq), np.max(np.abs(w2 - rq) / rq)
        # vectors, energies and sensitivities where the frequency is clear of its neighbours: the
        # helical pair 17/18 (gap 1e-6) is determined only to ~1e-7 (two dense solves differ by that)
        gap = np.diff(rq, axis=1) > 1e-4 * rq[:, 1:]
        ok = np.ones(rq.shape, bool)
        ok[:, 1:] &= gap
        ok[:, :-1] &= gap
        ok[:, -1] = False  # its upper neighbour is not computed
        mac = np.einsum("nik,nik->nk", X, M @ Xd) ** 2
        np.testing.assert_allclose(mac[ok], 1.0, atol=1e-9)
        ed = b.energies(coef, Xd, pm.categories)  # of the reference vectors
        for c in e:
            np.testing.assert_allclose(e[c][ok] / w2[ok], ed[c][ok] / w2[ok], atol=1e-10, err_msg=c)
        dd = pm._d_omega(b, coef, pm.linear.index(name) + 1, Xd, rq)
        np.testing.assert_allclose(d[name][ok], dd[ok], rtol=1e-8, atol=1e-10 * np.abs(dd[ok]).max())
    assert used


def test_km_sweep_equals_the_full_solve_and_falls_back():
    """Through ParametricModel.solve: the secular path equals every block's full dsygvd; a point
    that fails its check is solved densely (forced here), giving the same modes; km → 0 adds a
    rigid-body mode and is rebuilt per point like the dense path."""
    pm = ParametricModel(SystemSpec.of("spur-ch2"), ("km",))
    p0 = pm.nominal[0]
    v = np.linspace(0.5 * p0, 2.0 * p0, 17)[:, None]
    a = pm.solve(v, 38, signatures=True, sensitivities=True)
    b = pm.solve(v, 38, method="lapack", signatures=True, sensitivities=True)
    np.testing.assert_allclose(a.frequencies_dimensionless, b.frequencies_dimensionless, rtol=1e-12, atol=1e-14)
    for c in a.energies:
        np.testing.assert_allclose(a.energies[c], b.energies[c], rtol=1e-9, atol=1e-10 * np.abs(b.energies[c]).max(), err_msg=c)
    blk = next(blk for blk in pm.blocks(False) if blk.secular.get("form") is not None)
    before = blk.secular["fallback"]
    tol = batch.SECULAR_TOL
    try:
        batch.SECULAR_TOL = -1.0  # every point fails its check
        c = pm.solve(v, 38, signatures=True, sensitivities=True)
    finally:
        batch.SECULAR_TOL = tol
    assert blk.secular["fallback"] - before == v.shape[0]
    np.testing.assert_allclose(c.frequencies_dimensionless, a.frequencies_dimensionless, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.abs(np.sum(c.signatures * a.signatures, axis=1)), 1.0, atol=1e-9)
    # km → 0 (the shafts uncouple, ω_1 → 0) and the stiff meshes of the command-line sweep
    # (0.5e8…2e8 N/m against 47 nominal): against a fresh Drive at each value.  (The affine split's
    # dense solve is off by Δp × the round-off of its finite-difference derivative there: 2e-8
    # at 0.5e8, 8e-8 at 2e8; the mesh term taken as exactly rank one is not.)
    spec = SystemSpec.of("spur-ch2")
    # (at km·1e-6, ω_1² = 1e-7·ω_2²: both solves carry ε·ω_2²/ω_1² there)
    for km, rtol in ((1e-6 * p0, 1e-8), (1e-3 * p0, 1e-11), (0.5e8, 1e-11), (2e8, 1e-11)):
        z = pm.solve(np.array([[km]]), 12)
        md = spec.drive({"km": km}).modes(12)
        assert z.rigid_count[0] == int(md.rigid.sum()) == 1
        np.testing.assert_allclose(z.frequencies_dimensionless[0], md.frequencies_dimensionless, rtol=rtol, err_msg=str(km))


def flexible_spur(kbc: float = 100.0):
    """spur-ch2 with a flexible bearing at the left end of shaft 1 (its "coupled" spring swept)."""
    import dataclasses

    import drivedyn as dd
    from drivedyn.model import Bearing

    s = dd.spur_pair_ch2()
    shafts = list(s.shafts)
    shafts[0] = dataclasses.replace(shafts[0], left_bearing=Bearing("flexible", stiffness_uncoupled=300.0, stiffness_coupled=kbc))
    return dataclasses.replace(s, shafts=tuple(shafts))


def test_a_bearing_spring_equals_fresh_drives():
    """A bearing spring in one direction is a rank-one stiffness too: frequencies at values from
    1/50 to 50× nominal equal a fresh Drive's (an independent assembly and solve) to 1e-12."""
    spec = SystemSpec(preset=None, builder=flexible_spur, nominal_values=(("kbc", 100.0),))
    pm = ParametricModel(spec, ("kbc",))
    v = np.array([[2.0], [50.0], [100.0], [400.0], [5000.0]])
    res = pm.solve(v, 30)
    assert any(b.secular.get("form") is not None for b in pm.blocks(False))
    for i, kb in enumerate(v[:, 0]):
        md = spec.drive({"kbc": kb}).modes(30)
        np.testing.assert_allclose(res.frequencies_dimensionless[i], md.frequencies_dimensionless, rtol=1e-12, err_msg=str(kb))


def test_solve_merges_the_deflated_pairs_in_ascending_order():
    """secular.solve on Λ + ρuuᵀ with untouched modes (u_i = 0) and a moving pole tied with a
    deflated one, ρ of both signs, zero and huge in one call, fewer and more pairs asked than
    the block has: eigenvalues equal a dense eigvalsh, vectors are orthonormal eigenvectors, and
    at ρ = 0 the nominal pairs come back in a stable order (the moving member of a tie first)."""
    rng = np.random.default_rng(5)
    n = 30
    lam = np.sort(rng.uniform(1.0, 50.0, n))
    lam[5] = lam[4]
    u = rng.standard_normal(n)
    u[[2, 5, 11, 12, 29]] = 0.0
    mv, st = np.flatnonzero(u != 0), np.flatnonzero(u == 0)
    ro = secular.RankOne(1, 1.0, lam, np.eye(n), u, mv, st, 0.0, 0.0, 0.0)
    rho = np.array([0.0, 0.3, -0.3, 40.0, -40.0, 1e6, -1e6, 1e-9, 0.0, -2.0])
    for count in (1, 4, 12, n):
        w, Y, res = secular.solve(ro, rho, count)
        assert w.shape == (rho.size, count) and Y.shape == (rho.size, n, count)
        for i, r in enumerate(rho):
            A = np.diag(lam) + r * np.outer(u, u)
            ref = np.linalg.eigvalsh(A)[:count]
            np.testing.assert_allclose(w[i], ref, rtol=1e-13, atol=1e-14 * np.abs(np.linalg.eigvalsh(A)).max())
            np.testing.assert_allclose(Y[i].T @ Y[i], np.eye(count), atol=1e-12)
            assert np.linalg.norm(A @ Y[i] - Y[i] * w[i], axis=0).max() <= 1e-12 * np.abs(A).max()
        assert np.all(res <= 64 * np.finfo(float).eps)  # the convergence test's bound (dlaed4's)
        # ρ = 0: the unit vectors of the nominal pairs, ascending, the tie (4 moving, 5 not) as sorted
        order = np.argsort(lam, kind="stable")[:count]
        np.testing.assert_array_equal(Y[0], np.eye(n)[:, order])
        np.testing.assert_array_equal(w[0], lam[order])


def test_roots_of_both_signs_in_one_call_equal_separate_calls(poles):
    """A call mixing ρ > 0 and ρ < 0 (solved as two orientations) gives each point what a call
    of its own gives, roots and 1/δ, to round-off."""
    d, z = poles
    rho = np.array([3.0, -0.2, 1e5, -7.0, 0.01])
    mu, rd, res = secular.secular_roots(d, z**2, rho, 12)
    for i, r in enumerate(rho):
        m1, r1, _ = secular.secular_roots(d, z**2, np.array([r]), 12)
        np.testing.assert_allclose(mu[i], m1[0], rtol=1e-15, atol=0)
        np.testing.assert_allclose(rd[i], r1[0], rtol=1e-14, atol=0)
        assert np.all(res[i] <= 1e-14)


@pytest.mark.parametrize("rho", [1e7, -1e7, 1e10, -3.0])
def test_roots_are_exact_to_their_conditioning(poles, rho):
    """ρ‖z‖² ≫ λ (a mesh spring against the block's modes: the start from the roots' limits as
    ρ → ∞) and a soft term (dlaed4's two-pole start): the secular function in exact arithmetic
    changes sign within h = 2ε·(8Σ|terms| + 1/|ρ|)/f'(μ) + 2ε|μ| of every root (twice what
    dlaed4's stopping test admits, |f| ≤ ε·(8Σ|terms| + 1/|ρ| + |τ|f'))."""
    d, z = poles
    mu, rd, res = secular.secular_roots(d, z**2, np.array([rho]), 20)
    assert np.all(res <= 8 * np.finfo(float).eps)
    for m, r in zip(mu[0], rd[0]):
        terms = z**2 * r
        h = 2 * np.finfo(float).eps * ((8 * np.abs(terms).sum() + 1 / abs(rho)) / np.sum(terms * r) + abs(m))
        assert _f_exact(d, z, rho, m - h) * _f_exact(d, z, rho, m + h) <= 0, m


def test_a_point_gets_the_same_bits_in_any_chunk():
    """secular.solve of a chunk of points equals, bit for bit, each point solved alone (the
    back-ends and --chunk split a study differently; the results must not move)."""
    pm = ParametricModel(SystemSpec.of("spur-ch2"), ("km",))
    b = next(b for b in pm.blocks(False) if b.varies)
    ro = pm._rank_one(b)
    rho = ro.s * np.r_[np.linspace(-0.9, 3.0, 23), 0.0, 1e3, -1e-4] * pm.nominal[0]
    w, Y, res = secular.solve(ro, rho, 20)
    for i in (0, 5, 11, 22, 23, 24, 25):
        wi, Yi, ri = secular.solve(ro, rho[i : i + 1], 20)
        assert np.array_equal(wi[0], w[i]) and np.array_equal(Yi[0], Y[i]) and np.array_equal(ri[0], res[i], equal_nan=True)
