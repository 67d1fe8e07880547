"""Campbell diagrams of damped drives whose matrices change with speed (bearings by coefficients,
internal shaft damping): the same roots as Drive.modes at every speed, and 1× critical speeds on
the damped branches refined to round-off."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from drivedyn import BasisSizes, Bearing, Disk, Drive, DriveSystem, Shaft
from drivedyn.logdec import logdec_map
from drivedyn.model import BearingCoefficients
from drivedyn.study.campbell import campbell


def rotor() -> Drive:
    brg = Bearing.by_coefficients(
        BearingCoefficients((0.0, 6000.0), (5e6, 8e6), (1e6, 2e6), (-1e6, -2e6), (4e6, 6e6), (2e3,), (0.0,), (0.0,), (2e3,))
    )
    sh = Shaft.circular("s", 1.0, 0.05, 211e9, 81.2e9, 7810.0, left_bearing=brg, right_bearing=brg).with_(internal_damping=2e-6)
    return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.5, 0.0, 0.0, 20.0, 0.2, 0.1, 0.1, 0.15),), ()))


def test_campbell_of_a_drive_on_coefficient_bearings_matches_drive_modes():
    drive = rotor()
    rpm = np.linspace(0.0, 6000.0, 7)
    res = campbell(drive, rpm * math.pi / 30 * drive.scales.time, 6)
    for j, n in enumerate(rpm):
        lam = drive.modes(6, rpm=n).eigenvalues
        np.testing.assert_allclose(res.eigenvalues[j, :6], lam, rtol=0, atol=1e-12 * np.abs(lam).max())
    crit = [c for c in res.critical_speeds if c.kind == "1x"]
    assert crit
    for c in crit:  # the damped frequency of the mode equals the speed there
        lam = drive.modes(c.mode + 1, speed=c.speed_dimensionless).eigenvalues
        assert np.min(np.abs(np.abs(lam.imag) - c.speed_dimensionless)) <= 1e-9 * c.speed_dimensionless


def rotor_of(mass: float = 20.0) -> DriveSystem:
    system = rotor().system
    return system.with_(disks=(dataclasses.replace(system.disks[0], mass=mass),))


def test_sensitivities_of_a_drive_on_coefficient_bearings_match_finite_differences():
    """The disk mass (not a reference scale: the bearing tables' dimensionless values stay put)."""
    from drivedyn.study.batch import SystemSpec
    from drivedyn.study.sensitivity import frequency_sensitivities

    spec = SystemSpec(preset=None, builder=rotor_of, nominal_values=(("mass", 20.0),))
    s = frequency_sensitivities(spec, ("mass",), modes=[2, 3, 4, 5], speed=3.0)
    h = 1e-4
    lo, hi = (Drive(rotor_of(20.0 + d)).modes(5, speed=3.0).eigenvalues[1:] for d in (-h, h))
    fd = (hi - lo) / (2 * h)
    np.testing.assert_allclose(
        s.d_eigenvalue["mass"], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max()
    )  # modes 4, 5: a node at the disk


# ------------------------------------------------------------------------------------------------
# the damped solve on a Ritz subspace: the roots of Drive.modes, never a full solve per speed
# ------------------------------------------------------------------------------------------------
FLUID_FILM = Path(__file__).resolve().parents[1] / "examples" / "gear-pair-fluid-film.toml"


def _modes_agree(drive: Drive, res, rpm: np.ndarray, count: int) -> None:
    """Every root of the diagram within 1e-9 (relative) of Drive.modes' full QZ at that speed, and the
    log decrements within 1e-9 (absolute)."""
    for j, n in enumerate(rpm):
        md = drive.modes(count, rpm=float(n))
        np.testing.assert_allclose(res.eigenvalues[j], md.eigenvalues, rtol=1e-9, atol=0)
        np.testing.assert_allclose(res.log_decrements[j], md.log_decrements, rtol=0, atol=1e-9)


@pytest.mark.parametrize("basis", [None, BasisSizes(30, 8)])
def test_campbell_of_bearings_by_coefficients_on_the_ritz_subspace_matches_drive_modes(basis):
    """The fluid-film gear pair (eight coefficients against speed on four journals) and the rotor
    with internal damping (Ω·Kq) at basis 30: the tables' journal terms are projected on the
    subspace (no full solve at any speed) and the roots are those of the full first-order problem."""
    drive = Drive(FLUID_FILM) if basis is None else Drive(rotor().system, basis)
    rpm = np.linspace(0.0, 6000.0, 5)
    res = campbell(drive, rpm * math.pi / 30 * drive.scales.time, 10)
    assert res.exact_speeds == 0 and res.ritz_size < 0.5 * drive.dof, (res.exact_speeds, res.ritz_size, drive.dof)
    assert res.backward_error <= 1e-8
    _modes_agree(drive, res, rpm, 10)


def test_logdec_map_equals_drive_modes_at_every_speed():
    drive = Drive(FLUID_FILM)
    rpm = np.linspace(0.0, 9000.0, 7)
    ld = logdec_map(drive, rpm, 8)
    r = drive.red.rigid_count
    for j, n in enumerate(rpm):
        md = drive.modes(8 + r, rpm=float(n))
        np.testing.assert_allclose(ld.frequencies_hz[j], md.frequencies_hz[r:], rtol=1e-9, atol=0)
        np.testing.assert_allclose(ld.log_decrements[j], md.log_decrements[r:], rtol=0, atol=1e-9)
        assert list(ld.whirl[j]) == [w or "" for w in md.whirl[r:]]


def test_serpentine_campbell_is_solved_on_its_subspace():
    """The damped serpentine preset (tensioner arm damper, 349 coordinates): every speed on a Ritz
    subspace of a fifth of the size, none solved again in full; the top speed against Drive.modes."""
    drive = Drive("serpentine")
    rpm = np.array([0.0, 1500.0, 3000.0])
    res = campbell(drive, rpm * math.pi / 30 * drive.scales.time, 12)
    assert drive.damped and res.exact_speeds == 0 and res.ritz_size < 0.25 * drive.dof, (res.ritz_size, drive.dof)
    md = drive.modes(12, rpm=3000.0)
    np.testing.assert_allclose(res.eigenvalues[-1], md.eigenvalues, rtol=1e-9, atol=0)
    np.testing.assert_allclose(res.log_decrements[-1], md.log_decrements, rtol=0, atol=1e-9)


def test_largest_root_for_the_accuracy_estimate_equals_the_full_spectrum():
    """The accuracy estimate's max |λ| by Arnoldi (no full eigen-solve) against all eigenvalues."""
    from drivedyn.solve import first_order_eigenvalues

    drive = Drive(FLUID_FILM)
    w = float(drive.speed_of(rpm=6000.0))
    full = np.abs(first_order_eigenvalues(drive.M, drive.damping_at(w), drive.stiffness_at(w))).max()
    assert drive._largest_root(w) == pytest.approx(full, rel=1e-6)


def test_damped_study_points_on_the_block_subspace_match_drive_modes():
    """A sweep of the serpentine's tensioner spring (damped: every point first order): the points are
    solved on the block's damped Ritz subspace, each pair checked on the block's own matrices, and
    give Drive.modes' roots and energies at each point (the drive rebuilt there)."""
    from drivedyn.study.batch import ParametricModel, SystemSpec

    spec = SystemSpec.of("serpentine")
    pm = ParametricModel(spec, ("k_arm",))
    values = np.array([[10.0], [60.0]])
    res = pm.solve(values, count=12)
    assert any(V is not None and V.shape[1] < 0.25 * b.dof for b in pm.blocks(True) for V in b.ritz.values())
    for j, (k_arm,) in enumerate(values):
        md = spec.drive({"k_arm": float(k_arm)}).modes(12)
        np.testing.assert_allclose(res.eigenvalues[j], md.eigenvalues, rtol=1e-9, atol=0)
        total = sum(np.abs(e).max() for e in md.energies.values())
        for c, e in res.energies.items():
            np.testing.assert_allclose(e[j], md.energies[c], rtol=0, atol=1e-9 * total)
    # spinning too: the speed beside the parameter (Ω·G + C per point on the same subspace)
    pm = ParametricModel(spec, ("k_arm", "speed"))
    w = float(pm.drive.speed_of(rpm=3000.0))
    values = np.array([[15.0, w], [45.0, 0.5 * w]])
    res = pm.solve(values, count=12)
    for j, (k_arm, speed) in enumerate(values[:1]):
        lam = spec.drive({"k_arm": float(k_arm)}).modes(12, speed=float(speed)).eigenvalues
        np.testing.assert_allclose(res.eigenvalues[j], lam, rtol=1e-9, atol=0)


def test_study_of_a_drive_with_bearing_tables_rebuilds_each_point():
    """The affine split of a study has no bearing tables: a linear parameter of the fluid-film pair
    (its mesh stiffness) was a TypeError in the block model; each point is now rebuilt and solved
    as Drive.modes, at rest and spinning."""
    from drivedyn.config import load_system_file
    from drivedyn.study.batch import ParametricModel, SystemSpec

    base = load_system_file(FLUID_FILM).system

    def build(km: float = 5e8):
        return base.with_(couplings=(dataclasses.replace(base.couplings[0], stiffness=km),))

    spec = SystemSpec(preset=None, builder=build, nominal_values=(("km", 5e8),))
    pm = ParametricModel(spec, ("km",))
    values = np.array([[4e8], [6e8]])
    for speed in (0.0, float(Drive(build()).speed_of(rpm=3000.0))):
        res = pm.solve(values, count=6, speed=speed)
        for j, (km,) in enumerate(values):
            lam = Drive(build(float(km))).modes(6, speed=speed).eigenvalues
            np.testing.assert_allclose(res.eigenvalues[j], lam, rtol=1e-12, atol=0)


def test_campbell_with_drive_level_damping_matches_drive_modes():
    """Modal damping of the whole drive (C = MΦ diag(2ζω) ΦᵀM, dense) on helical-ch3: the roots of
    Drive.modes at every speed, the speeds solved on the Ritz subspace."""
    from drivedyn import get_preset
    from drivedyn.model import DriveDamping

    drive = Drive(get_preset("helical-ch3").build().with_(damping=DriveDamping(modal_ratio=0.02)))
    speeds = np.linspace(0.0, 2.0, 5)
    res = campbell(drive, speeds, 12)
    assert res.exact_speeds == 0 and res.ritz_size < drive.dof, (res.exact_speeds, res.ritz_size)
    for j, w in enumerate(speeds):
        md = drive.modes(12, speed=float(w))
        np.testing.assert_allclose(res.eigenvalues[j], md.eigenvalues, rtol=1e-9, atol=0)
        np.testing.assert_allclose(res.log_decrements[j], md.log_decrements, rtol=0, atol=1e-9)
