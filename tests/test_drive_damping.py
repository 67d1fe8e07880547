"""Damping of the whole drive (``[damping]``, drivedyn.DriveDamping): modal and Rayleigh.

Closed forms: at rest, modal damping alone gives every elastic mode λ = −ζω ± iω√(1 − ζ²) with ω
the undamped frequency; Rayleigh damping C = αM + βK gives ζ = α/(2ω) + βω/2 on the same modes.
Spinning, the roots equal those of the first-order pencil built here by hand from the undamped
drive's M, G, K and C = MΦ diag(2ζω) ΦᵀM.  The unbalance peak of a lightly damped rotor has the
half-power amplification factor 1/(2ζ).  Shaft Rayleigh damping and drive Rayleigh damping are
distinct and add (no double counting).
"""

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from click.testing import CliRunner

from drivedyn import Bearing, Disk, Drive, DriveDamping, DriveSystem, InputError, Shaft
from drivedyn.analysis import ShaftForce
from drivedyn.cli import main
from drivedyn.logdec import logdec_map
from drivedyn.study.campbell import campbell
from drivedyn.unbalance import Unbalance, unbalance_response

E, G, RHO = 211e9, 81.2e9, 7810.0


def system(damping=None, left="pinned", right="pinned", disk=True, at=0.4, **shaft) -> DriveSystem:
    sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=Bearing(left), right_bearing=Bearing(right)).with_(**shaft)
    disks = (Disk("disk", "s", at, 0.0, 0.0, 10.0, 0.15, 0.1, 0.06, 0.06),) if disk else ()
    return DriveSystem("rotor", (sh,), disks, (), damping=damping)


def undamped_modes(drive: Drive) -> tuple[np.ndarray, np.ndarray]:
    """Undamped ω² (ascending) and mass-normalised modes, by a dense solve of M x = μ K x (K is
    the well-conditioned matrix of the energy bases; M's condition number grows with the basis)."""
    mu, X = sla.eigh(drive.M, drive.K)
    mu, X = mu[::-1], X[:, ::-1]
    return 1.0 / mu, X / np.sqrt(mu)


def undamped_roots(drive: Drive, count: int) -> np.ndarray:
    """Undamped ω (dimensionless) of the elastic modes."""
    return np.sqrt(undamped_modes(drive)[0][:count])


def test_modal_damping_at_rest_is_exact():
    ratios = (0.01, 0.02, 0.3)
    drive = Drive(system(DriveDamping(modal_ratio=0.05, modal_ratios=ratios)))
    w = undamped_roots(Drive(system()), 10)
    z = np.array([*ratios, *[0.05] * 7])
    lam = drive.modes(11).eigenvalues[1:]  # after the rigid-body rotation
    exact = -z * w + 1j * w * np.sqrt(1 - z**2)
    np.testing.assert_allclose(lam, exact, rtol=1e-10)
    md = drive.modes(11)
    np.testing.assert_allclose(md.damping_ratios[1:], z, rtol=1e-9)
    np.testing.assert_allclose(md.log_decrements[1:], 2 * np.pi * z / np.sqrt(1 - z**2), rtol=1e-9)
    assert md.damping_ratios[0] == 0.0  # the rigid-body rotation is left undamped


def test_rayleigh_damping_at_rest_is_exact():
    alpha, beta = 3.0, 2e-5  # 1/s, s
    drive = Drive(system(DriveDamping(mass_proportional=alpha, stiffness_proportional=beta)))
    w = undamped_roots(Drive(system()), 8)
    w_si = w / drive.scales.time
    z = alpha / (2 * w_si) + beta * w_si / 2
    lam = drive.modes(9).eigenvalues[1:]
    np.testing.assert_allclose(lam, -z * w + 1j * w * np.sqrt(1 - z**2), rtol=1e-10)


def test_spinning_modal_damping_equals_the_hand_built_pencil():
    dd = DriveDamping(modal_ratio=0.03)
    drive, bare = Drive(system(dd)), Drive(system())
    w2, Phi = undamped_modes(bare)
    C = bare.M @ Phi @ np.diag(2 * 0.03 * np.sqrt(w2)) @ Phi.T @ bare.M
    np.testing.assert_allclose(drive.C, C, atol=1e-10 * np.abs(C).max())
    speed = bare.speed_of(rpm=6000.0)
    n = bare.dof
    # M q̈ + (ΩG + C) q̇ + K q = 0 as the pencil A ẋ = B x, x = (q, q̇)
    A = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), bare.M]])
    B = np.block([[np.zeros((n, n)), np.eye(n)], [-bare.K, -(speed * bare.G + C)]])
    ref = sla.eig(B, A, right=False)
    ref = ref[ref.imag > 0]
    ref = ref[np.argsort(ref.imag)][:8]
    lam = drive.modes(9, speed=speed).eigenvalues[1:]
    lam = lam[np.argsort(lam.imag)]
    np.testing.assert_allclose(lam, ref, rtol=1e-9)
    assert not np.allclose(lam, drive.modes(9).eigenvalues[1:])  # the speed moved them (gyroscopic)


def test_campbell_and_logdec_carry_the_drive_damping():
    drive = Drive(system(DriveDamping(modal_ratio=0.04, stiffness_proportional=1e-6)))
    rpm = np.array([0.0, 3000.0, 6000.0])
    res = campbell(drive, rpm * math.pi / 30 * drive.scales.time, 6)
    ld = logdec_map(drive, rpm, 5)
    for j, n in enumerate(rpm):
        md = drive.modes(6, rpm=n)
        np.testing.assert_allclose(res.eigenvalues[j, :6], md.eigenvalues, rtol=0, atol=1e-9 * np.abs(md.eigenvalues).max())
        np.testing.assert_allclose(ld.log_decrements[j], md.log_decrements[1:6], rtol=1e-9)
    assert np.all(ld.log_decrements > 2 * np.pi * 0.04 * 0.999)  # modal 0.04 plus stiffness-proportional


def test_forced_response_uses_the_drive_damping():
    drive = Drive(system(DriveDamping(modal_ratio=0.02)))
    exc = ShaftForce(1, "coupled", 0.6, amplitude_newton=100.0)
    w1 = drive.modes(2).frequencies_hz[1]
    hz = np.array([0.3, 0.9, 1.0, 1.1, 2.5]) * w1
    p = drive.frequencies_of(",".join(f"{h:.17g}" for h in hz) + " Hz")
    r = drive.response(exc, p, damping=0.0)  # the drive's own damping, nothing added
    ref = drive.direct_response(exc, p)
    scale = max(np.abs(v).max() for v in ref.values())
    for k, v in ref.items():  # deflections (L1; the twist is zero up to round-off)
        if r.units[k] == "L1":
            np.testing.assert_allclose(r.outputs[k], v, rtol=0, atol=1e-9 * scale)
    # at resonance the single-mode response is the static one × 1/(2ζ)
    static = drive.direct_response(exc, [1e-6])["disk1_deflection_coupled"]
    assert abs(r.outputs["disk1_deflection_coupled"][2]) == pytest.approx(abs(static[0]) / (2 * 0.02), rel=0.03)


def test_unbalance_peak_amplification_factor_is_one_over_two_zeta():
    zeta = 0.01
    drive = Drive(system(DriveDamping(modal_ratio=zeta), at=0.5))  # mid-span: the first mode does not tilt the disk
    crit = drive.modes(2).frequencies_hz[1] * 60.0 / math.sqrt(1 - 2 * zeta**2)  # rough, a little above ω
    res = unbalance_response(drive, Unbalance(1e-4, disk="disk"), np.linspace(0.9 * crit, 1.1 * crit, 2001), stations=["disk"])
    peaks = res.peaks()
    assert len(peaks) == 1
    # (the unbalance force grows as Ω²: the half-power AF of a one-mode r²/|1 − r² + 2iζr| is 49.98 for ζ = 0.01)
    assert peaks[0].amplification_factor == pytest.approx(1 / (2 * zeta), rel=1e-3)


def test_shaft_and_drive_rayleigh_damping_are_distinct_and_add():
    alpha, beta = 2.0, 3e-6
    on_shaft = Drive(system(disk=False, left="rigid", right="rigid", rayleigh_alpha=alpha, rayleigh_beta=beta))
    on_drive = Drive(system(DriveDamping(mass_proportional=alpha, stiffness_proportional=beta), disk=False, left="rigid", right="rigid"))
    both = Drive(system(DriveDamping(mass_proportional=alpha, stiffness_proportional=beta), disk=False, left="rigid", right="rigid",
                        rayleigh_alpha=alpha, rayleigh_beta=beta))  # fmt: skip
    # a bare shaft: the drive's M and K are the shaft's own, so the two are the same C
    np.testing.assert_allclose(on_drive.C, on_shaft.C, rtol=0, atol=1e-12 * np.abs(on_shaft.C).max())
    np.testing.assert_allclose(both.C, 2 * on_shaft.C, rtol=0, atol=1e-12 * np.abs(on_shaft.C).max())
    # with a disk, the drive's α·M also damps the disk's inertia; the shaft's does not
    d1 = Drive(system(DriveDamping(mass_proportional=alpha)))
    d2 = Drive(system(rayleigh_alpha=alpha))
    assert np.abs(d1.C - d2.C).max() > 0.1 * np.abs(d2.C).max()


def test_dissertation_formulation_refuses_drive_damping():
    with pytest.raises(InputError, match=r"damping\.modal_ratio"):
        Drive(system(DriveDamping(modal_ratio=0.02)), formulation="dissertation")


@pytest.mark.parametrize(
    "kw, field",
    [({"modal_ratio": -0.1}, "damping.modal_ratio"), ({"modal_ratio": 1.0}, "damping.modal_ratio"),
     ({"modal_ratios": (0.1, 1.5)}, r"damping.modal_ratios\[2\]"), ({"mass_proportional": -1.0}, "damping.mass_proportional"),
     ({"stiffness_proportional": math.nan}, "damping.stiffness_proportional")],
)  # fmt: skip
def test_bad_drive_damping_names_the_field(kw, field):
    with pytest.raises(InputError, match=field):
        DriveDamping(**kw)


def test_damping_table_in_a_file(tmp_path):
    from drivedyn.config import load_system_file, system_toml

    text = (Path(__file__).resolve().parents[1] / "examples" / "spur_custom.toml").read_text()
    path = tmp_path / "d.toml"
    path.write_text(text + '\n[damping]\nmodal_ratio = 0.03\nmodal_ratios = [0.01]\nstiffness_proportional = "1 us"\n')
    sf = load_system_file(path)
    assert sf.system.damping == DriveDamping(0.03, (0.01,), 0.0, 1e-6)
    again = tmp_path / "again.toml"
    again.write_text(system_toml(sf.system))
    assert load_system_file(again).system.damping == sf.system.damping
    for bad, msg in (("modal_ratio = 1.2", "damping.modal_ratio: must be within [0, 1)"),
                     ("modal_ratios = [0.1, -0.2]", "damping.modal_ratios[2]: must be within [0, 1)"),
                     ("rayleigh_alpha = 2.0", "damping.rayleigh_alpha: unknown key")):  # fmt: skip
        path.write_text(text + f"\n[damping]\n{bad}\n")
        out = CliRunner().invoke(main, ["modes", str(path)])
        assert out.exit_code == 2
        assert msg in out.stderr and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1


def modal_rotor(mass: float = 10.0) -> DriveSystem:
    """A builder for the studies: the rotor with modal damping, its disk mass a parameter."""
    sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=Bearing("pinned"), right_bearing=Bearing("pinned"))
    return DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.4, 0.0, 0.0, mass, 0.15, 0.1, 0.06, 0.06),), (), damping=DriveDamping(modal_ratio=0.03))


def test_studies_of_a_modally_damped_drive_follow_its_modes():
    """Modal damping follows the modes, so it is not affine in any parameter: a study rebuilds each
    point, and the sensitivities are central differences that equal those of Drive.modes."""
    from drivedyn.study.batch import SystemSpec, is_linear
    from drivedyn.study.sensitivity import frequency_sensitivities

    spec = SystemSpec(preset=None, builder=modal_rotor, nominal_values=(("mass", 10.0),))
    assert not is_linear(spec, "mass")
    s = frequency_sensitivities(spec, ("mass",), modes=[2, 3, 4, 5], speed=0.5)
    h = 1e-4
    lo, hi = (Drive(modal_rotor(10.0 + d)).modes(5, speed=0.5).eigenvalues[1:] for d in (-h, h))
    fd = (hi - lo) / (2 * h)
    np.testing.assert_allclose(s.d_eigenvalue["mass"], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
