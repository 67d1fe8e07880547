"""Analytic eigenvalue sensitivities against central finite differences of eigenvalues."""

import numpy as np
import pytest

from drivedyn import BasisSizes, InputError
from drivedyn.study.batch import SystemSpec
from drivedyn.study.sensitivity import frequency_sensitivities

BASIS = BasisSizes(8, 6)
PARAMS = ("km", "K1", "K8", "m1", "L2")


def _fd(spec, name, count, speed, h=1e-5):
    """Fourth-order central difference of the eigenvalues λ(p) of freshly built drives."""
    p0 = spec.nominal(name)
    dh = h * abs(p0)
    lam = {k: spec.drive({name: p0 + k * dh}).modes(count, speed).eigenvalues for k in (-2, -1, 1, 2)}
    return (8 * (lam[1] - lam[-1]) - (lam[2] - lam[-2])) / (12 * dh)


def _clear_modes(s, name, count):
    """Modes well apart from their neighbours (finite differences are asymptotic there) that the
    parameter actually moves; the four most sensitive."""
    w = s.frequencies_dimensionless
    gap = np.full(count, np.inf)
    gap[1:] = np.minimum(gap[1:], np.diff(w) / w[1:])
    gap[:-1] = np.minimum(gap[:-1], np.diff(w) / w[1:])
    el = np.abs(s.elasticity(name))
    ok = np.flatnonzero((~s.degenerate) & (gap > 1e-4) & (el > 1e-3))
    return ok[np.argsort(-el[ok])][:4]


@pytest.mark.parametrize(("preset", "speed", "count"), [("spur-ch2", 0.0, 30), ("helical-ch3", 0.2, 16)])
def test_sensitivities_match_finite_differences(preset, speed, count):
    spec = SystemSpec.of(preset, basis=BASIS)
    s = frequency_sensitivities(spec, PARAMS, count=count, speed=speed)
    assert s.method["L2"] == "central-difference" and s.method["km"] == "linear"
    checked = 0
    for name in PARAMS:
        modes = _clear_modes(s, name, count)
        assert modes.size >= 1, name
        fd = _fd(spec, name, count + 1, speed)[:count]
        np.testing.assert_allclose(s.d_eigenvalue[name][modes].imag, fd[modes].imag, rtol=1e-6, err_msg=name)
        if speed:  # the inertial model stays on the imaginary axis: no growth rate to move
            np.testing.assert_allclose(s.d_eigenvalue[name][modes].real, 0.0, atol=1e-8)
        checked += modes.size
    assert checked >= 10


def test_hz_sensitivity_of_a_scale_parameter():
    # E1 is the reference rigidity: the dimensionless model changes AND the time scale does
    spec = SystemSpec.of("spur-ch2", basis=BASIS)
    s = frequency_sensitivities(spec, ("E1",), modes=[2, 3, 20])
    p0, h = spec.nominal("E1"), 1e-4 * spec.nominal("E1")
    f = {k: spec.drive({"E1": p0 + k * h}).modes(20).frequencies_hz[[1, 2, 19]] for k in (-2, -1, 1, 2)}
    fd = (8 * (f[1] - f[-1]) - (f[2] - f[-2])) / (12 * h)
    # mode 3 is a shaft-2 mode: in Hz it does not depend on shaft 1's modulus at all
    np.testing.assert_allclose(s.d_frequency_hz["E1"], fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())
    assert abs(fd[1]) < 1e-9 * np.abs(fd).max()


def test_mesh_stiffness_sensitivity_is_the_modal_mesh_energy():
    """Chapter 2's conjecture, exact: ∂(ω²)/∂km = δ² = 2·E_mesh/km for mass-normalised modes.

    Checked against finite differences of the eigenvalues and the strain energies that
    Drive.modes reports — neither goes through the sensitivity code."""
    spec = SystemSpec.of("spur-ch2", basis=BASIS)
    drive = spec.drive()
    kscale = drive.scales.translational_stiffness  # N/m per unit dimensionless km
    km_dimensionless = spec.nominal("km") / kscale
    md = drive.modes(31)
    w = md.frequencies_dimensionless
    p0, h = spec.nominal("km"), 1e-4 * spec.nominal("km")
    w2 = {k: spec.drive({"km": p0 + k * h}).modes(31).frequencies_dimensionless ** 2 for k in (-2, -1, 1, 2)}
    fd = (8 * (w2[1] - w2[-1]) - (w2[2] - w2[-2])) / (12 * h) * kscale  # per unit dimensionless km
    delta_sq = 2 * md.energies["mesh"] / km_dimensionless
    gap = np.minimum(np.r_[np.inf, np.diff(w)], np.r_[np.diff(w), np.inf]) / np.maximum(w, 1)
    ok = (gap > 1e-3) & ~md.rigid
    # atol: the eigen-solver's rounding (~1e-13·ω²) divided by the step
    np.testing.assert_allclose(fd[ok], delta_sq[ok], rtol=1e-6, atol=1e-8 * delta_sq.max())
    # the mesh-coupled modes 20, 22, 26 carry it, the analytic sensitivity says the same
    s = frequency_sensitivities(spec, ("km",), count=30)
    nd = ~s.degenerate  # (a repeated pair's per-mode energies depend on the basis chosen in it)
    np.testing.assert_allclose((s.d_omega_squared("km") * kscale)[nd], delta_sq[:30][nd], rtol=1e-9, atol=1e-8 * delta_sq.max())
    assert set(np.argsort(-delta_sq[:30])[:3] + 1) == {20, 22, 26}


def test_degenerate_pairs_split_into_branch_derivatives():
    # antisymmetric bending pairs (u and v planes of shaft 1) are exactly degenerate; K6 stiffens
    # only the u plane, so one branch moves and its partner does not
    spec = SystemSpec.of("spur-ch2", basis=BASIS)
    s = frequency_sensitivities(spec, ("K6",), count=30)
    pairs = np.flatnonzero(s.degenerate)
    assert pairs.size >= 2
    d = s.d_eigenvalue["K6"].imag[pairs].reshape(-1, 2)
    assert np.all(np.abs(d).min(axis=1) < 1e-8 * np.abs(d).max())
    p0, h = spec.nominal("K6"), 1e-4
    up = spec.drive({"K6": p0 + h}).modes(31).frequencies_dimensionless[:30]
    one_sided = (up - s.frequencies_dimensionless) / h  # sorted branches: the slow one stays below
    np.testing.assert_allclose(s.d_eigenvalue["K6"].imag[pairs], one_sided[pairs], rtol=1e-3, atol=1e-6)


def test_bad_parameter():
    with pytest.raises(InputError, match="did you mean"):
        frequency_sensitivities(SystemSpec.of("spur-ch2", basis=BASIS), ("kmm",))
