"""Batched parametric solves against a fresh Drive at every point (an independent code path)."""

import numpy as np
import pytest

from drivedyn import BasisSizes, InputError
from drivedyn.study.batch import ParametricModel, SystemSpec, is_linear, solve_points

SMALL = BasisSizes(8, 6)


def _nondegenerate(f: np.ndarray, count: int, rtol: float = 1e-6) -> np.ndarray:
    """Modes (of the first ``count``) whose frequency is clear of both neighbours."""
    gap = np.diff(f) < rtol * np.maximum(f[1:], 1.0)
    ok = np.ones(f.size, dtype=bool)
    ok[1:] &= ~gap
    ok[:-1] &= ~gap
    return ok[:count]


def _compare(spec, names, points, count, speed=0.0):
    res = solve_points(spec, names, points, count=count, speed=speed, shapes=True)
    fr = res.energy_fractions()
    for i, p in enumerate(points):
        drive = spec.drive(dict(zip(names, p)))
        om = p[list(names).index("speed")] if "speed" in names else speed
        md = drive.modes(count + 1, om)
        f = md.frequencies_dimensionless
        np.testing.assert_allclose(res.frequencies_dimensionless[i], f[:count], rtol=1e-10, atol=1e-12)
        # a flutter quadruple gives two modes of one frequency (growth ±σ) in either order
        def pairs(fr, gr):
            return sorted(zip(np.round(fr, 8), np.round(gr, 8)))

        assert pairs(res.frequencies_dimensionless[i], res.growth_rates_dimensionless[i]) == pairs(f[:count], md.growth_rates_dimensionless[:count])
        ok_flutter = np.abs(md.growth_rates_dimensionless[:count]) < 1e-9
        ok = _nondegenerate(f, count) & ok_flutter
        for c, v in md.energy_fractions().items():
            np.testing.assert_allclose(fr[c][i][ok], v[:count][ok], atol=1e-8, err_msg=c)
        # shapes: the same vectors up to a unimodular factor, mass-normalised for the symmetric case
        S, Q, M = res.shapes[i], md.shapes[:, :count], drive.mats.M
        mac = np.abs(np.sum(S.conj() * (M @ Q), axis=0)) ** 2 / (
            np.sum(S.conj() * (M @ S), axis=0).real * np.sum(Q.conj() * (M @ Q), axis=0).real
        )
        np.testing.assert_allclose(mac[ok], 1.0, atol=1e-8)
        if om == 0.0:
            np.testing.assert_allclose(np.einsum("ik,ij,jk->k", S.conj(), M, S).real, 1.0, atol=1e-10)


def test_linear_classification():
    spec = SystemSpec.of("spur-ch2", basis=SMALL)
    for name in ("km", "K1", "K8", "m1", "Im2", "Icy1", "K3", "K5"):
        assert is_linear(spec, name), name
    # lengths, stations, diameters and the reference modulus/density move the geometry or scales
    for name in ("L2", "a", "b", "d2", "E1", "rho", "h1", "R1"):
        assert not is_linear(spec, name), name


def test_spur_batch_matches_drive_per_point():
    spec = SystemSpec.of("spur-ch2", basis=SMALL)
    pts = np.array([[47.0, 1.4, 3.0], [80.0, 1.0, 4.5], [10.0, 1.9, 2.0], [140.0, 0.4, 3.5]])
    _compare(spec, ("km", "K8", "m1"), pts, count=30)


def test_spur_blocks_split_the_uncoupled_plane():
    pm = ParametricModel(SystemSpec.of("spur-ch2", basis=SMALL), ("km",))
    # the uncoupled-plane bending of each shaft is its own block; torsion + coupled plane another
    assert len(pm.blocks(gyro=False)) == 3
    assert sum(b.dof for b in pm.blocks(gyro=False)) == pm.drive.dof
    # with speed, the disks' gyroscopic coupling ties the two tilt planes together
    assert len(pm.blocks(gyro=True)) == 1


def test_geometry_parameter_rebuilds_per_value():
    spec = SystemSpec.of("spur-ch2", basis=SMALL)
    pts = np.array([[1.0, 47.0], [0.9, 47.0], [0.9, 70.0], [0.8, 20.0]])
    _compare(spec, ("L2", "km"), pts, count=24)


@pytest.mark.parametrize("formulation", ["inertial", "dissertation"])
def test_helical_spinning_batch(formulation):
    spec = SystemSpec.of("helical-ch3", basis=BasisSizes(7, 5), formulation=formulation)
    pts = np.array([[47e6, 0.2], [30e6, 0.0], [60e6, 0.5], [47e6, 2.0]])
    _compare(spec, ("km", "speed"), pts, count=12)


def test_speed_as_fixed_argument():
    spec = SystemSpec.of("helical-ch3", basis=BasisSizes(7, 5))
    _compare(spec, ("KT",), np.array([[5e3], [2e4]]), count=10, speed=0.2)


def test_zero_belt_stiffness_falls_back_to_a_rebuild():
    # kb = 0 uncouples the shafts: a second rigid-body mode appears, which the affine model
    # (deflated for one) cannot hold; those points are rebuilt and agree with a fresh Drive
    spec = SystemSpec.of("belt-ch4", basis=BasisSizes(7, 5))
    res = solve_points(spec, ("kb",), np.array([[47e3], [0.0]]), count=8)
    assert list(res.rigid_count) == [1, 2]
    f = spec.drive({"kb": 0.0}).modes(8).frequencies_dimensionless
    np.testing.assert_allclose(res.frequencies_dimensionless[1], f, rtol=1e-10, atol=1e-12)


def test_bad_inputs():
    spec = SystemSpec.of("spur-ch2", basis=SMALL)
    with pytest.raises(InputError, match="linearly"):
        ParametricModel(spec, ("L2",))
    with pytest.raises(InputError, match="did you mean"):
        solve_points(spec, ("kmm",), np.array([[1.0]]))
    with pytest.raises(InputError, match="count"):
        ParametricModel(spec, ("km",)).solve(np.array([[47.0]]), count=10_000)


def test_frequencies_only_solve_agrees():
    pm = ParametricModel(SystemSpec.of("spur-ch2", basis=SMALL), ("km",))
    pts = np.array([[30.0], [60.0]])
    full = pm.solve(pts, 20).frequencies_dimensionless
    for method in ("lapack", "stack", "subset"):
        np.testing.assert_allclose(pm.solve(pts, 20, energies=False, method=method).frequencies_dimensionless, full, rtol=1e-12, atol=1e-12)


def test_batch_sensitivities_match_the_point_sensitivities():
    # away from the nominal point the condensed mass has Schur-complement derivative terms
    from drivedyn.study.sensitivity import frequency_sensitivities

    spec = SystemSpec.of("spur-ch2", basis=SMALL)
    names = ("km", "K8", "Im1", "speed")
    pts = np.array([[80.0, 1.1, 0.05, 0.0], [20.0, 1.7, 0.02, 0.0]])
    res = solve_points(spec, names, pts, count=24, sensitivities=True)
    for i, p in enumerate(pts):
        s = frequency_sensitivities(spec.with_fixed(dict(zip(names[:3], p[:3]))), names[:3], count=24)
        nd = ~s.degenerate
        for n in names[:3]:
            np.testing.assert_allclose(res.d_omega[n][i][nd], s.d_frequency_dimensionless(n)[nd], rtol=1e-7, atol=1e-9 * np.abs(s.d_frequency_dimensionless(n)).max())
    assert "speed" not in res.d_omega


def test_gyroscopic_methods_agree():
    pm = ParametricModel(SystemSpec.of("helical-ch3", basis=BasisSizes(7, 5)), ("speed",))
    s = np.array([[0.1], [0.7], [1.5]])
    a = pm.solve(s, 12, method="stack")
    b = pm.solve(s, 12, method="subset")
    np.testing.assert_allclose(a.frequencies_dimensionless, b.frequencies_dimensionless, rtol=1e-11)
    np.testing.assert_allclose(a.energy_fractions()["mesh"], b.energy_fractions()["mesh"], atol=1e-8)


@pytest.mark.parametrize("formulation, speeds", [("inertial", [0.0, 0.3, 1.1, 1.9]), ("dissertation", [0.2, 0.9, 2.5, 4.0])])
def test_speed_sweep_runs_on_the_campbell_solver(formulation, speeds):
    """A study of the speed alone is solved by the SpinSolver of Campbell diagrams (one Ritz
    subspace for all speeds, checked by backward error): the same modes as a fresh Drive."""
    from drivedyn.study.batch import parametric_model

    spec = SystemSpec.of("helical-ch3", basis=BasisSizes(9, 7), formulation=formulation)
    _compare(spec, ("speed",), np.array(speeds)[:, None], count=14)
    pm = parametric_model(spec, ("speed",))
    solver = pm._spin_solvers[14 - pm.rigid_count]
    assert solver.sub.size < pm.dof  # projected, not solved in full


def test_count_below_is_the_inertia():
    from drivedyn.study.batch import _count_below

    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 60):
        for _ in range(10):
            A = rng.standard_normal((n, n))
            A = A + A.T  # indefinite: dsytrf takes 2 × 2 pivots
            assert _count_below(A) == int(np.sum(np.linalg.eigvalsh(A) < 0))


@pytest.mark.parametrize("name, lo, hi, path", [("km", 20.0, 80.0, "secular"), ("K8", 0.4, 1.8, "ritz"), ("Im2", None, None, "ritz")])
def test_ritz_blocks_equal_the_full_solve(name, lo, hi, path):
    """Non-spinning blocks are solved on a Ritz subspace of the nominal point (checked by residual
    and inertia), or by the secular equation where the parameter is a rank-one stiffness (km):
    the same modes as the full dsygvd of every block at every point."""
    from drivedyn.study.batch import parametric_model

    spec = SystemSpec.of("spur-ch2")
    pm = parametric_model(spec, (name,))
    p0 = pm.nominal[0]
    v = np.linspace(lo or 0.5 * p0, hi or 2.0 * p0, 24)[:, None]
    a = pm.solve(v, 38, method="auto")
    b = pm.solve(v, 38, method="lapack")  # every block in full
    if path == "ritz":
        assert any(R is not None for blk in pm.blocks(False) for R in blk.ritz.values())
    else:
        assert any(blk.secular.get("form") is not None for blk in pm.blocks(False))
    np.testing.assert_allclose(a.frequencies_dimensionless, b.frequencies_dimensionless, rtol=1e-11, atol=1e-14)
    fa, fb = a.energy_fractions(), b.energy_fractions()
    f = b.frequencies_dimensionless
    ok = np.ones(f.shape, bool)
    ok[:, 1:] &= np.diff(f, axis=1) > 1e-6 * f[:, 1:]
    ok[:, :-1] &= np.diff(f, axis=1) > 1e-6 * f[:, 1:]
    for c in fb:
        np.testing.assert_allclose(fa[c][ok], fb[c][ok], atol=1e-8, err_msg=c)


def test_a_ritz_subspace_that_misses_a_mode_falls_back():
    """Residuals cannot see a mode the subspace lacks; the inertia count does: on a subspace of
    exact eigenvectors 2..k+1 (residuals at round-off) the points are solved in full."""
    import scipy.linalg as sla

    from drivedyn.study.batch import RitzBasis, _ritz_symmetric, _sygvd

    pm = ParametricModel(SystemSpec.of("spur-ch2"), ("km",))
    b = max(pm.blocks(False), key=lambda blk: blk.dof)
    coef = pm.coefficients(np.array([[pm.nominal[0]]]))
    M, K = pm.mass(b, coef), pm.stiffness(b, coef)
    k = 12
    _, X = sla.eigh(K[0], M[0], subset_by_index=(1, k + 1))  # modes 2 … k+1: mode 1 missing
    V, _ = np.linalg.qr(X)
    KV, MV = b.K @ V, M[0] @ V
    w2, _, bad = _ritz_symmetric(RitzBasis(V, V.T @ KV, KV, V.T @ MV, MV), M, K, coef, k, False)
    assert bad.tolist() == [0]  # rejected by the inertia count
    ref, _ = _sygvd(M, K, k, False)
    np.testing.assert_allclose(w2, ref, rtol=1e-12)


def test_blas_threads_limits_and_restores():
    """blas_threads(n) sets every loaded BLAS to n threads inside and restores it after, whether
    BLAS was already at n (the command line's setting: nothing to do) or not."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from drivedyn.study.batch import blas_threads

    def counts():
        return {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    assert counts()
    for outer in (1, 2):
        with threadpool_limits(limits=outer, user_api="blas"):
            for _ in range(2):  # (the second time with the controller kept)
                with blas_threads(1):
                    assert set(counts().values()) == {1}
                assert set(counts().values()) == {outer}
