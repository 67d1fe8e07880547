"""Dynamic bearing loads in every forced response (Drive.response: force, torque, STE).

Checks: the static limit is the lever rule (a force at x on a shaft of length L loads the bearings
with F·(L − x)/L and F·x/L); at resonance and beyond, the loads equal (K + i·p·C)·w with w the
journal deflections of an independent direct solve (no modal expansion); on a spinning rotor on
cross-coupled coefficient bearings, the same.
"""

import numpy as np
import pytest

from drivedyn import Bearing, Disk, Drive, DriveSystem, Shaft
from drivedyn.analysis import ShaftForce
from drivedyn.model import BearingCoefficients

E, G, RHO = 211e9, 81.2e9, 7810.0


def rotor(left: Bearing, right: Bearing) -> Drive:
    sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=left, right_bearing=right)
    return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.3, 0.0, 0.0, 10.0, 0.2, 0.1, 0.1, 0.1),), ()))


def direct_loads(drive: Drive, excitation, hz: np.ndarray, rpm: float = 0.0) -> dict[str, np.ndarray]:
    """(K + i·p·C)·w at each journal from a direct solve (N)."""
    sc = drive.scales
    speed = drive.speed_of(rpm=rpm)
    p = np.asarray(drive.frequencies_of(",".join(f"{h:.17g}" for h in hz) + " Hz"))
    f = drive.red.T.T @ drive.load_vector(excitation)
    K, D = drive.stiffness_at(speed), drive.damping_at(speed)
    out = {}
    for name, i, b, rows in drive.mats.supports:
        k, c = (np.asarray(a) for a in b.matrices_at(drive.journal_rpm(i, speed)))
        F = []
        for pk, h in zip(p, hz, strict=True):
            w = rows @ drive.red.T @ np.linalg.solve(K - pk**2 * drive.M + 1j * pk * D, f) * sc.length
            F.append((k + 2j * np.pi * h * c) @ w)
        F = np.array(F).T
        stem = "bearing_" + name.replace(".", "_")
        out[f"{stem}_force_uncoupled_N"], out[f"{stem}_force_coupled_N"] = F
    return out


def test_static_limit_is_the_lever_rule():
    drive = rotor(Bearing.flexible(2e7, damping=300.0), Bearing.flexible(1e7, damping=100.0))
    si, units = drive.response(ShaftForce(1, "coupled", 0.3, amplitude_newton=100.0), "0.001 Hz", damping=0.0).si()
    assert units["bearing_s_left_force_coupled_N"] == "N"
    assert abs(si["bearing_s_left_force_coupled_N"][0]) == pytest.approx(70.0, rel=1e-6)
    assert abs(si["bearing_s_right_force_coupled_N"][0]) == pytest.approx(30.0, rel=1e-6)
    assert abs(si["bearing_s_left_force_uncoupled_N"][0]) < 1e-8  # the other plane carries nothing


@pytest.mark.parametrize(
    "bearings, rpm",
    [
        ((Bearing.flexible(2e7, damping=300.0), Bearing.flexible(1e7, damping=100.0)), 0.0),
        ((Bearing.by_coefficients(BearingCoefficients((0.0, 6000.0), (2e7, 3e7), (3e6, 5e6), (-4e6, -6e6), (1e7, 1.5e7), (2e3,), (1e2,), (-1e2,), (1.5e3,))),
          Bearing.by_coefficients(BearingCoefficients.constant(1.5e7, 0.8e7, 1e6, -2e6, 2e3, 1.5e3))), 3000.0),
    ],
)  # fmt: skip
def test_loads_equal_the_direct_solve(bearings, rpm):
    drive = rotor(*bearings)
    hz = np.array([5.0, 40.0, 47.0, 120.0, 300.0])
    for exc in (
        ShaftForce(1, "uncoupled", 0.7, amplitude_newton=50.0, phase_deg=30.0),
        ShaftForce(1, "coupled", 0.3, amplitude_newton=100.0),
    ):
        si, _ = drive.response(exc, ",".join(f"{h:g}" for h in hz) + " Hz", damping=0.0, rpm=rpm).si()
        ref = direct_loads(drive, exc, hz, rpm)
        scale = max(np.abs(v).max() for v in ref.values())
        for name, v in ref.items():
            np.testing.assert_allclose(si[name], v, rtol=0, atol=1e-8 * scale)
