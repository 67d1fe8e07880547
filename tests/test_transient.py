"""Run-up transient of the modal model: energy balance, slow run-up → steady state, fast run-up lag."""

from __future__ import annotations

import numpy as np

import drivedyn as dd
from drivedyn.transient import runup_transient
from drivedyn.unbalance import Unbalance, unbalance_response

E, G, RHO, D = 2.0e11, 8.0e10, 7800.0, 0.05


def rotor() -> dd.Drive:
    sc = dd.Scales.of(dd.DriveSystem("p", (dd.Shaft.circular("s", 1.0, D, E, G, RHO),), ()))
    b = dd.Bearing.flexible(300.0 * sc.translational_stiffness, damping=5.0 * sc.translational_stiffness * sc.time)
    shaft = dd.Shaft.circular("s", 1.0, D, E, G, RHO, left_bearing=b, right_bearing=b)
    disk = dd.Disk("rotor", "s", 0.4, 0.05, 0.025, 8.0, 0.05, 0.03, 0.03, 0.12)
    return dd.Drive(dd.DriveSystem("rotor", (shaft,), (disk,)), dd.BasisSizes(12, 6))


def first_critical_rpm(drive) -> float:
    res = unbalance_response(drive, Unbalance(1e-5, disk="rotor"), np.linspace(100.0, 30000.0, 600), stations=["rotor"])
    return res.peaks()[0].speed_rpm


def test_energy_balance_and_fast_runup_peaks_late_and_low():
    drive = rotor()
    nc = first_critical_rpm(drive)
    steady = unbalance_response(drive, Unbalance(1e-5, disk="rotor"), np.linspace(0.5 * nc, 1.5 * nc, 401), stations=["rotor"])
    ss_peak = steady.orbit("rotor")["major_m"].max()
    fast = runup_transient(drive, Unbalance(1e-5, disk="rotor"), 0.5 * nc, 1.5 * nc, 20.0 * nc, stations=["rotor"], modes=6)
    # the work of the unbalance = kinetic + strain energy + dissipated energy, to the integration error
    assert fast.energy_error < 1e-6
    assert fast.work_in_J.max() > 0 and fast.dissipated_J[-1] > 0
    speed, amp = fast.peak("rotor")
    assert speed > 1.005 * nc and amp < ss_peak  # a fast run-up peaks later and lower


def test_slow_runup_follows_the_steady_state():
    drive = rotor()
    nc = first_critical_rpm(drive)
    slow = runup_transient(drive, Unbalance(1e-5, disk="rotor", phase_deg=40.0), 0.6 * nc, 0.95 * nc, 0.02 * nc, stations=["rotor"], modes=6)
    sp, env = slow.envelope("rotor")
    keep = sp > 0.7 * nc  # after the start-up transient has decayed
    steady = unbalance_response(drive, Unbalance(1e-5, disk="rotor", phase_deg=40.0), sp[keep], stations=["rotor"])
    np.testing.assert_allclose(env[keep], steady.orbit("rotor")["major_m"], rtol=2e-2)
