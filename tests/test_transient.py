"""Run-up transient of the modal model: energy balance, slow run-up → steady state, fast run-up lag."""

from __future__ import annotations

import numpy as np
import pytest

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


# ------------------------------------------------------------------------------------------------
# STE: a spinning spur pair, mesh order N (the phase N·φ(t) integrated from the varying speed)
# ------------------------------------------------------------------------------------------------
ORDER, ZETA = 20, 0.05


def gear_pair(bearing_damping: float = 0.0) -> dd.Drive:
    """Undamped by default: ``damping=ZETA`` then damps every mode (it goes only to modes without damping of their own)."""
    b = dd.Bearing.flexible(2e8, damping=bearing_damping)
    s1 = dd.Shaft.circular("s1", 0.5, 0.05, E, G, RHO, left_bearing=b, right_bearing=b)
    s2 = dd.Shaft.circular("s2", 0.5, 0.06, E, G, RHO, left_bearing=b, right_bearing=b)
    p = dd.Disk("pinion", "s1", 0.25, 0.0, 0.0, 5.0, 0.02, 0.01, 0.01, 0.05)
    w = dd.Disk("wheel", "s2", 0.25, 0.0, 0.0, 15.0, 0.15, 0.08, 0.08, 0.1)
    return dd.Drive(dd.DriveSystem("gear pair", (s1, s2), (p, w), (dd.GearMesh("mesh", "pinion", "wheel", 3e8),)), dd.BasisSizes(6, 4))


def ste_steady_mesh_force(drive, ste, rpm) -> np.ndarray:
    """|km·(δ − E0)| (N) at p = N·Ω by a direct solve of the full reduced model, (K − p²M + ip(ΩG + C + Cζ)) q = f,
    the modal damping Cζ = MΦ diag(2ζω) ΦᵀM from every undamped mode (scipy's eigh, not the code under test)."""
    import scipy.linalg as sla

    from drivedyn.assemble import coupling_rows

    w2, Phi = sla.eigh(drive.K, drive.M)
    Cz = drive.M @ Phi @ np.diag(2 * ZETA * np.sqrt(w2)) @ Phi.T @ drive.M
    f = drive.red.T.T @ drive.load_vector(ste)
    row = coupling_rows(drive.disc, "mesh")["delta"] @ drive.red.T
    km = drive.system.couplings[0].stiffness / drive.scales.translational_stiffness
    out = []
    for n in rpm:
        w = n * np.pi / 30 * drive.scales.time
        p = ORDER * w
        q = np.linalg.solve(drive.K - p**2 * drive.M + 1j * p * (w * drive.G + drive.C + Cz), f)
        out.append(abs(km * (row @ q - ste.amplitude(drive.scales))) * drive.scales.force)
    return np.array(out)


def first_mode_runup(drive):
    """(critical speed in rpm of the lowest mode on the mesh order, its ω in rad/s)."""
    w = float(drive.modes(2).frequencies_hz[1]) * 2 * np.pi
    return w / ORDER * 30 / np.pi, w


def test_ste_modal_model_converges_to_the_full_steady_state():
    """The modal model's steady state (lowest modes + the static residual of the rest) → the direct solve as modes are added."""
    from drivedyn.analysis import STE

    drive = gear_pair()
    ste = STE("mesh", amplitude_m=1e-6)
    nc, _ = first_mode_runup(drive)
    sp = np.linspace(0.5 * nc, 1.3 * nc, 25)
    ref = ste_steady_mesh_force(drive, ste, sp)
    err = []
    for m in (12, 20, 30):
        model = runup_transient(drive, [], 0.5 * nc, 0.501 * nc, 1e4, modes=m, excitations=[(ste, ORDER)], damping=ZETA)
        err.append(np.abs(model.steady_state("mesh_force_N", sp) / ref - 1).max())
    assert err[0] > err[1] > err[2] and err[1] < 1e-2 and err[2] < 2e-3  # measured 8.0e-2, 7.5e-3, 1.1e-3


def test_ste_slow_runup_follows_the_steady_state_and_balances_energy():
    """A slow run-up below the first mesh-order critical speed: the envelope (largest value per revolution)
    follows the steady state of the same modal model at each speed; the STE's work is the energy."""
    from drivedyn.analysis import STE

    drive = gear_pair()
    ste = STE("mesh", amplitude_m=1e-6)
    nc, w = first_mode_runup(drive)
    # rate of the mesh frequency 0.15·(ζω)² (quasi-static when ≪ (ζω)²), in rpm/s of shaft 1
    rate = 0.15 * (ZETA * w) ** 2 / ORDER * 30 / np.pi
    slow = runup_transient(drive, [], 0.5 * nc, 0.85 * nc, rate, stations=["pinion"], modes=5, excitations=[(ste, ORDER)], damping=ZETA)
    assert slow.energy_error < 1e-6 and slow.work_in_J.max() > 0 and slow.dissipated_J[-1] > 0
    for name in ("mesh_force_N", "pinion", "disk1_torsion_rad"):
        sp, env = slow.envelope(name)
        keep = sp > 0.6 * nc  # after the start-up transient (decay time 1/ζω ≈ 0.02 s of a 2 s run)
        np.testing.assert_allclose(env[keep], slow.steady_state(name, sp[keep]), rtol=2e-2)  # measured 1.2e-2


def test_ste_runup_on_a_damped_drive_adds_damping_as_drive_response():
    """Bearing dampers damp every mode the STE reaches: ``damping`` adds nothing to them, as in Drive.response,
    so the modal model's steady state is the full drive's steady response (its complex modes, not the code
    under test) at the mesh order, and a slow run-up follows it."""
    from drivedyn.analysis import STE

    drive = gear_pair(bearing_damping=2e5)  # own modal damping ratio 0.047 of the lowest mode
    ste = STE("mesh", amplitude_m=1e-6)
    nc, w = first_mode_runup(drive)
    sc = drive.scales
    sp = np.array([0.6, 0.8, 0.9]) * nc
    ref = np.array([abs(drive.response(ste, [ORDER * n * np.pi / 30 * sc.time], damping=ZETA, speed=n * np.pi / 30 * sc.time).outputs["mesh_force"][0])
                    for n in sp]) * sc.force  # fmt: skip
    model = runup_transient(drive, [], 0.5 * nc, 0.501 * nc, 1e4, modes=40, excitations=[(ste, ORDER)], damping=ZETA)
    np.testing.assert_allclose(model.steady_state("mesh_force_N", sp), ref, rtol=2e-3)  # measured 1.0e-3 (ζ added on every mode: 0.23)
    slow = runup_transient(drive, [], 0.5 * nc, 0.85 * nc, 0.15 * (0.04 * w) ** 2 / ORDER * 30 / np.pi, modes=8, excitations=[(ste, ORDER)],
                           damping=ZETA)  # fmt: skip
    sp, env = slow.envelope("mesh_force_N")
    keep = sp > 0.6 * nc
    np.testing.assert_allclose(env[keep], slow.steady_state("mesh_force_N", sp[keep]), rtol=2e-2)  # measured 1.6e-2


def test_ste_fast_runup_through_the_mesh_critical_peaks_late_and_low():
    from drivedyn.analysis import STE

    drive = gear_pair()
    ste = STE("mesh", amplitude_m=1e-6)
    nc, w = first_mode_runup(drive)
    fast = runup_transient(drive, [], 0.8 * nc, 1.3 * nc, 20 * (ZETA * w) ** 2 / ORDER * 30 / np.pi, modes=5,
                           excitations=[(ste, ORDER)], damping=ZETA)  # fmt: skip
    assert fast.energy_error < 1e-6
    sp = np.linspace(0.8 * nc, 1.3 * nc, 401)
    steady = fast.steady_state("mesh_force_N", sp)
    speed, amp = fast.peak("mesh_force_N")
    assert sp[np.argmax(steady)] == pytest.approx(nc, rel=1e-2)  # the steady peak is at the critical speed
    assert speed > sp[np.argmax(steady)] + 0.01 * nc and amp < 0.95 * steady.max()
    # the table in the units the figures and the other commands show (µm, mrad), not "um"
    rows = {line.split()[0]: line.split()[1:3] for line in fast.table().splitlines()[3:-1]}
    assert rows["mesh_force_N"][0] == "N" and float(rows["mesh_force_N"][1]) == pytest.approx(amp, rel=1e-4)
    unit, value = rows["mesh_deflection_m"]
    assert unit == "µm" and float(value) == pytest.approx(fast.peak("mesh_deflection_m")[1] * 1e6, rel=1e-4)
    assert rows["disk1_torsion_rad"][0] == "mrad"


def test_runup_transient_refuses_bad_excitations():
    from drivedyn.analysis import STE
    from drivedyn.errors import InputError

    drive = gear_pair()
    for kw, field in (({"excitations": [STE("mesh", amplitude_m=1e-6)]}, "excitations"), ({"excitations": [(STE("mesh", amplitude_m=1e-6), 0.0)]}, "order"),
                      ({"excitations": [("ste", 20)]}, "excitation"), ({}, "excitation"),
                      ({"excitations": [(STE("mesh", amplitude_m=1e-6), 20)], "damping": 1.5}, "damping")):  # fmt: skip
        with pytest.raises(InputError) as e:
            runup_transient(drive, [], 100.0, 200.0, 100.0, modes=4, **kw)
        assert e.value.field == field
    with pytest.raises(TypeError, match="start_rpm"):  # the speeds and the rate have no default to fail on later
        runup_transient(drive, [], excitations=[(STE("mesh", amplitude_m=1e-6), 20)])


def test_runup_acceleration_command_matches_the_api_and_refuses_bad_input(tmp_path):
    """`drivedyn runup --acceleration` (unbalance as `unbalance` takes it): the API's numbers, JSON with units, a figure."""
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.config import system_toml

    path = tmp_path / "rotor.toml"
    path.write_text(system_toml(rotor().system))
    drive = dd.load(str(path))
    nc = first_critical_rpm(drive)
    lo, hi = round(0.8 * nc), round(1.2 * nc)
    args = ["runup", str(path), "--acceleration", "6000 rpm/s", "--speeds", f"{lo},{hi} rpm", "--disk", "rotor", "--amount", "10 g*mm",
            "--phase", "30", "--modes", "6"]  # fmt: skip
    r = CliRunner().invoke(main, [*args, "--json", "--plot", str(tmp_path / "r.png")])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    api = runup_transient(drive, Unbalance(1e-5, disk="rotor", phase_deg=30.0), lo, hi, 6000.0, modes=6)
    sp, env = api.envelope("rotor")
    assert out["damping_ratio"] == 0.0  # a drive with bearing dampers keeps its own damping, as `unbalance`
    np.testing.assert_allclose(out["speeds_rpm"], sp, rtol=1e-12)
    np.testing.assert_allclose(out["stations"]["rotor"]["envelope"], env, rtol=1e-9)
    assert out["stations"]["rotor"]["unit"] == "m" and out["steady_state"]["units"] == {"rotor": "m"}
    assert out["energy_balance_error"] < 1e-6
    assert out["outputs"] == {} and (tmp_path / "r.png").stat().st_size > 0  # the torsion is not reached by an unbalance
    (peak,) = out["peaks"]
    assert peak["unit"] == "m" and peak["amplitude"] == pytest.approx(env.max(), rel=1e-9)
    assert peak["lag_rpm"] > 0 and peak["amplitude_ratio"] < 1  # fast: later and lower than the steady state
    steady = unbalance_response(drive, Unbalance(1e-5, disk="rotor", phase_deg=30.0), out["steady_state"]["speeds_rpm"], stations=["rotor"])
    # 6 modes (+ the static residual of the rest) vs the direct solve: measured 2.0e-2 (10 modes: 4.5e-3)
    np.testing.assert_allclose(out["steady_state"]["values"]["rotor"], steady.orbit("rotor")["major_m"], rtol=2.5e-2)
    for bad, field in ((["--acceleration", "0 rpm/s"], "--acceleration"), (["--acceleration", "500 Hz"], "--acceleration"),
                       (["--acceleration", "fast"], "--acceleration"), (["--station", "nowhere"], "--station"),
                       (["--modes", "999"], "--modes"), (["--out", str(tmp_path / "x.nc")], "--out"), (["--amount", "-1 g*mm"], "--amount")):  # fmt: skip
        r = CliRunner().invoke(main, [*args, *bad])
        assert r.exit_code == 2 and field in r.output and "Traceback" not in r.output, (bad, r.output)
    r = CliRunner().invoke(main, ["runup", str(path), "--speeds", f"{lo}:{hi}:3 rpm", "--disk", "rotor", "--amount", "10 g*mm"])
    assert r.exit_code == 2 and "--disk" in r.output and "--acceleration" in r.output
    from drivedyn.errors import InputError
    from drivedyn.transient import parse_acceleration
    from drivedyn.units import strict_units

    assert parse_acceleration("6000") == 6000.0 and parse_acceleration("10 rad/s^2") == pytest.approx(300 / np.pi, rel=1e-12)
    with strict_units(), pytest.raises(InputError, match="--acceleration"):
        parse_acceleration("6000")  # a bare rate under --strict-units


def test_bearings_by_coefficients_tabulated_once_are_exact_and_balance_energy():
    """Speed-dependent bearings: the modal matrices, piecewise linear in speed between the tables' speeds, are
    tabulated at those knots once; between them they equal the projection ΦᵀK(Ω)Φ, ΦᵀD(Ω)Φ of the drive's own
    full matrices at that speed (Drive.stiffness_at, damping_at: their table look-up) to round-off."""
    from pathlib import Path

    drive = dd.load(str(Path(__file__).resolve().parent.parent / "examples" / "gear-pair-fluid-film.toml"))
    run = runup_transient(drive, Unbalance(1.66e-4, disk="pinion"), 2900.0, 3100.0, 4000.0, modes=8)  # a table speed inside
    model = run._model
    w_knot = 3000.0 * np.pi / 30 * drive.scales.time  # the pinion bearings' 3000 rpm row
    assert np.any(np.isclose(model.knots, w_knot, rtol=1e-12, atol=0))
    for w in np.linspace(model.knots[0], model.knots[-1], 9):
        D, K = model.matrices(w)
        K_ref, D_ref = (model.Phi.T @ A @ model.Phi for A in (drive.stiffness_at(w), drive.damping_at(w)))  # no --damping here
        np.testing.assert_allclose(K, K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
        np.testing.assert_allclose(D, D_ref, rtol=0, atol=1e-12 * np.abs(D_ref).max())
    assert run.energy_error < 1e-6
