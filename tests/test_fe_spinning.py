"""Chapters 3 and 4 (tip disks on spinning cantilevers) against independent references.

* The FE reference (tests/fe_reference.py), checked first against the exact solution of a
  spinning cantilever with a gyroscopic tip disk, in both formulations: ``inertial`` (fixed frame,
  disk gyroscopics Ip·σΩ between the tilts) and ``dissertation`` (rotating-frame equations as
  printed, Coriolis and centripetal terms, printed disk lever L + hc).
* With the coupling springs at zero stiffness the drive falls apart into two spinning shaft + tip
  disk systems whose frequencies the exact characteristic equation gives.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from fe_reference import (
    RefShaft,
    RefSystem,
    clamped_beam_roots,
    fe_gyroscopic,
    from_drive_system,
    match_eigenvalues,
    spinning_cantilever_frequencies,
    tip_torsion_frequencies,
)

import drivedyn as dd

SYSTEMS = {"helical-ch3": (dd.helical_pair_ch3, 20), "belt-ch4": (dd.belt_span_ch4, 12)}
SPEEDS = (0.0, 0.1, 0.3, 1.0)


@cache
def drive(name: str, formulation: str = "inertial", overrides: tuple = (), disk_lever: str = "printed") -> dd.Drive:
    return dd.Drive(SYSTEMS[name][0](**dict(overrides)), formulation=formulation, disk_lever=disk_lever)


def elastic(md: dd.Modes) -> np.ndarray:
    return md.eigenvalues[~md.rigid]


# --- the references themselves -----------------------------------------------------------------


def test_exact_spinning_cantilever_reduces_to_bare_cantilever():
    # no disk: each bending frequency twice (both whirl directions), whatever the spin
    w = spinning_cantilever_frequencies(1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.7, 8)
    np.testing.assert_allclose(w, np.repeat(clamped_beam_roots(4, "cantilever") ** 2, 2), rtol=1e-10)


def test_exact_gyroscopic_splitting_is_first_order_in_speed():
    """Forward and backward whirl split symmetrically about the non-spinning frequency to O(Ω)."""
    args = (1.0, 1.0, 1.0, 5.0, 0.4, 2.8, 5.6)
    w0 = spinning_cantilever_frequencies(*args, 0.0, 4)
    w1 = spinning_cantilever_frequencies(*args, 1e-4, 4)
    assert w0[1] - w0[0] < 1e-9 * w0[0]  # degenerate pair at rest
    split = w1[1] - w1[0]
    assert 1e-7 < split / w0[0] < 1e-3
    assert abs(0.5 * (w1[0] + w1[1]) - w0[0]) < 1e-3 * split


@pytest.mark.parametrize("speed", [0.0, 0.5, 2.0])
def test_fe_spinning_cantilever_against_exact(speed):
    """One shaft of Table 3.2 with its tip disk, inertial formulation, FE vs characteristic equation."""
    full = from_drive_system(dd.helical_pair_ch3())
    sh, d = full.shafts[0], full.disks[0]
    assert sh.ei_u == sh.ei_v and d.icy == d.icz  # isotropic: the complex-coordinate solution applies
    ref = RefSystem((sh,), (d,))
    count = 16
    lam, err = fe_gyroscopic(ref, speed, count, "inertial")
    bending = spinning_cantilever_frequencies(sh.length, sh.ei_v, sh.mass, d.m, d.hc, d.icy, d.im, speed, count)
    torsion = tip_torsion_frequencies(sh.length, sh.gj, sh.rho_j, d.im, count)
    exact = np.sort(np.concatenate([bending, torsion]))[:count]
    assert np.max(np.abs(lam.real)) < 1e-8 * np.abs(lam).max()
    np.testing.assert_allclose(lam.imag, exact, rtol=1e-8)
    assert np.max(err) < 1e-6


def test_fe_uniform_cantilever_both_formulations_at_rest():
    ref = RefSystem((RefShaft(1.0, 1.0, 1.0, 1.0, 1.0, 1e-3, True, False),))
    for formulation in ("inertial", "dissertation"):
        lam, _ = fe_gyroscopic(ref, 0.0, 6, formulation)
        np.testing.assert_allclose(lam.imag, np.repeat(clamped_beam_roots(3, "cantilever") ** 2, 2), rtol=1e-8)


# --- inertial formulation ----------------------------------------------------------------------


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_inertial_frequencies_match_fe(name, speed):
    builder, count = SYSTEMS[name]
    lam_fe, err = fe_gyroscopic(from_drive_system(builder()), speed, count, "inertial")
    assert np.max(err) < 1e-6
    md = drive(name).modes(count + 1, speed)
    assert md.rigid.sum() == 1
    lam = elastic(md)
    np.testing.assert_allclose(lam.imag, lam_fe.imag, rtol=1e-6)
    assert np.max(np.abs(lam.real)) < 1e-8 * np.abs(lam).max()


OTHER_PARAMETERS = [
    ("helical-ch3", (("beta_deg", 35.0), ("KT", 5e4))),
    ("helical-ch3", (("km", 4.7e8), ("hc1", 0.03), ("L2", 0.05))),
    ("belt-ch4", (("kb", 4.7e5), ("KTz", 1e4), ("hc2", 0.05))),
    ("belt-ch4", (("K8", 2.0), ("K6", 0.7), ("Icz1", 5e-3))),  # anisotropic shafts and disk
]


@pytest.mark.parametrize("name, overrides", OTHER_PARAMETERS)
def test_inertial_frequencies_match_fe_other_parameters(name, overrides):
    builder, count = SYSTEMS[name]
    speed = 0.3
    lam_fe, _ = fe_gyroscopic(from_drive_system(builder(**dict(overrides))), speed, count, "inertial")
    lam = elastic(drive(name, "inertial", overrides).modes(count + 1, speed))
    np.testing.assert_allclose(lam.imag, lam_fe.imag, rtol=1e-6)


def uncoupled(name: str) -> dd.DriveSystem:
    """The preset with its coupling replaced by a zero-stiffness belt (keeps the counter-rotation)."""
    s = SYSTEMS[name][0]()
    d1, d2 = s.disks
    return s.with_(couplings=(dd.BeltSpan("none", d1.name, d2.name, 0.0, 0.0),))


@pytest.mark.parametrize("speed", [0.3, 1.0])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_uncoupled_shafts_match_exact_spinning_cantilevers(name, speed):
    system = uncoupled(name)
    ref = from_drive_system(system)
    sigma = ref.sigma()
    assert sigma[0] == 1.0 and sigma[1] < 0  # shaft 2 counter-rotates
    count = SYSTEMS[name][1]
    exact = []
    for i, (sh, d) in enumerate(zip(ref.shafts, ref.disks)):
        exact.append(
            spinning_cantilever_frequencies(sh.length, sh.ei_v, sh.mass, d.m, d.hc, d.icy, d.im, sigma[i] * speed, count)
        )
        exact.append(tip_torsion_frequencies(sh.length, sh.gj, sh.rho_j, d.im, count))
    exact = np.sort(np.concatenate(exact))[:count]
    md = dd.Drive(system).modes(count + 2, speed)
    assert md.rigid.sum() == 2  # each shaft turns freely
    np.testing.assert_allclose(elastic(md).imag, exact, rtol=1e-8)


@pytest.mark.parametrize("formulation", ["inertial", "dissertation"])
def test_belt_without_springs_splits_into_two_single_shaft_systems(formulation):
    """kb = KTz = 0: the belt drive's spectrum is the union of the two shaft + pulley systems."""
    system = dd.belt_span_ch4(kb=0.0, KTz=0.0)
    (s1, s2), (p1, p2) = system.shafts, system.disks
    assert s1 == s2.with_(name=s1.name)  # identical shafts: both single systems share the scales
    speed, count = 0.4, 12
    both = dd.Drive(system, formulation=formulation).modes(count + 2, speed)
    one = dd.Drive(dd.DriveSystem("one", (s1,), (p1,)), formulation=formulation).modes(count, speed)
    two = dd.Drive(dd.DriveSystem("two", (s2,), (p2,)), formulation=formulation).modes(count, speed * p1.radius / p2.radius)
    union = np.sort(np.concatenate([elastic(one).imag, elastic(two).imag]))[:count]
    np.testing.assert_allclose(elastic(both).imag[:count], union, rtol=1e-10)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_undamped_inertial_system_never_flutters(name):
    d = drive(name)
    for speed in np.linspace(0.0, 2.0, 11):
        lam = elastic(d.modes(SYSTEMS[name][1] + 1, speed))
        assert np.max(np.abs(lam.real)) < 1e-8 * np.abs(lam).max(), speed


# --- dissertation (rotating-frame) formulation ------------------------------------------------


@pytest.mark.parametrize("speed", [0.1, 0.3, 1.0, 2.0])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_dissertation_eigenvalues_match_fe(name, speed):
    builder, count = SYSTEMS[name]
    lam_fe, _ = fe_gyroscopic(from_drive_system(builder()), speed, count + 2, "dissertation")
    lam = elastic(drive(name, "dissertation").modes(count + 1, speed))
    # flutter pairs ±σ + iω share Im λ, so their order is arbitrary: pair eigenvalues by distance
    _, dist = match_eigenvalues(lam, lam_fe)
    assert np.max(dist) < 1e-6
    np.testing.assert_allclose(np.sort(lam.imag), np.sort(lam_fe.imag[:count]), rtol=1e-6)


def test_dissertation_flutter_at_high_speed_matches_fe():
    """Ch. 3, Ω = 2: the printed rotating-frame model flutters (growth ≈ 0.248); the FE agrees."""
    lam_fe, _ = fe_gyroscopic(from_drive_system(dd.helical_pair_ch3()), 2.0, 22, "dissertation")
    md = drive("helical-ch3", "dissertation").modes(21, 2.0)
    growth = md.growth_rates_dimensionless.max()
    assert growth == pytest.approx(lam_fe.real.max(), rel=1e-6)
    assert growth == pytest.approx(0.248, abs=5e-4)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_dissertation_rigid_lever_matches_fe(name):
    builder, count = SYSTEMS[name]
    speed = 0.3
    lam_fe, _ = fe_gyroscopic(from_drive_system(builder()), speed, count + 2, "dissertation", "rigid")
    lam = elastic(drive(name, "dissertation", (), "rigid").modes(count + 1, speed))
    _, dist = match_eigenvalues(lam, lam_fe)
    assert np.max(dist) < 1e-6
