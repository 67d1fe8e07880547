"""Time-varying mesh stiffness: the stiffness waves, and the harmonic-balance steady state checked
against the constant-spring response (round-off), a direct solve with the damping matrix, and long
time integration of the linear time-periodic system (scipy DOP853, written here)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drivedyn.errors import InputError
from drivedyn.mesh_response import MeshModel, MeshWave, mesh_response


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    import drivedyn as dd
    from drivedyn.templates import TEMPLATES

    p = tmp_path_factory.mktemp("spur") / "spur.toml"
    p.write_text(TEMPLATES["spur"])
    return dd.Drive(p), p


# -- stiffness waves -------------------------------------------------------------------------------
def test_contact_ratio_wave_matches_sampled_trapezoid_and_iso_levels():
    ea, ramp = 1.462, 0.05
    w = MeshWave.contact_ratio(ea, smoothing=ramp, orders=200)
    # the same wave sampled independently: levels d (double, on [0, εα − 1)) and s, linear ramps of width
    # `ramp` centred on each step, normalised to mean 1
    s = 1 / (1 + 0.75 * (ea - 1))
    d = 1.75 * s
    x = np.arange(8192) / 8192
    knots = [-ramp / 2, ramp / 2, ea - 1 - ramp / 2, ea - 1 + ramp / 2, 1 - ramp / 2, 1 + ramp / 2]
    y = np.interp(x, knots, [s, d, d, s, s, d])
    y = np.where(x < ramp / 2, np.interp(x + 1, knots, [s, d, d, s, s, d]), y)
    c = np.fft.rfft(y) / x.size
    assert c[0].real == pytest.approx(1.0, abs=1e-6)  # mean 1 (to the sampling error of the kinks): ISO's cγ is the mean
    assert np.abs(2 * c[1:201] - np.array(w.orders)).max() < 1e-6
    # ISO 6336-1: the single-pair level is c′ and the mean cγ = c′(0.75εα + 0.25)
    from drivedyn.geometry import Gear, mesh_stiffness

    st = mesh_stiffness(Gear(4.5e-3, 16, 14e-3, 20.0, 0.0, 0.1817), Gear(4.5e-3, 24, 14e-3, 20.0, 0.0, 0.1715))
    wi = MeshWave.contact_ratio(st.contact_ratio, smoothing=0.05, orders=400)
    mid_single = 2 * math.pi * (st.contact_ratio - 1 + (2 - st.contact_ratio) / 2)
    assert wi.values(mid_single) == pytest.approx(st.single / st.mesh_alpha, rel=1e-4)


def test_table_round_trip_and_positivity():
    w = MeshWave.fourier([0.2, 0.05], [30.0, -60.0])
    th = 2 * math.pi * np.arange(32) / 32
    t = MeshWave.table(3.0e8 * w.values(th), orders=2)  # any unit: normalised by the mean
    assert np.abs(np.array(t.orders) - np.array(w.orders)).max() < 1e-12
    assert w.values(0.0) == pytest.approx(1 + 0.2 * math.cos(math.radians(30)) + 0.05 * math.cos(math.radians(-60)))
    with pytest.raises(InputError, match="positive"):
        MeshWave.fourier([0.7, 0.4], [0.0, 180.0])  # 1 − 0.7 − 0.4 at θ = π
    with pytest.raises(InputError, match="contact_ratio"):
        MeshWave.contact_ratio(2.3)


# -- harmonic balance ------------------------------------------------------------------------------
def test_zero_variation_is_the_constant_spring_response(drive):
    from drivedyn.analysis import STE

    d, _ = drive
    sc = d.scales
    for rpm in (1500.0, 4000.0, 9000.0):
        om = d.speed_of(f"{rpm} rpm")
        r = mesh_response(d, 16, [om], ste_m=[1e-6, 0.3e-6j], damping=0.0, harmonics=6)
        for order, amp in ((1, 1e-6), (2, 0.3e-6j)):
            ref = d.response(STE(amplitude_m=1.0), [order * 16 * om], damping=0.0, speed=om).outputs
            dref = d.direct_response(STE(amplitude_m=1.0), [order * 16 * om], speed=om)["mesh_deflection"][0]
            assert r.dte_m[0, order] == pytest.approx(amp * ref["mesh_deflection"][0] * sc.length, rel=1e-9)
            assert r.dte_m[0, order] == pytest.approx(amp * dref * sc.length, rel=1e-9)
            assert r.mesh_force_N[0, order] == pytest.approx(amp * ref["mesh_force"][0] * sc.force, rel=1e-9)
        assert np.abs(r.dte_m[0, 3:]).max() < 1e-12 * abs(r.dte_m[0, 1])  # nothing at other orders


def test_damped_constant_spring_matches_direct_solve_with_damping_matrix(drive):
    d, _ = drive
    zeta = 0.03
    model = MeshModel.of(d, damping=zeta)
    Cm = d.M @ model.X @ np.diag(2 * zeta * model.w) @ model.X.T @ d.M  # the modal damping as a matrix
    from drivedyn.analysis import STE

    f = d.red.T.T @ d.load_vector(STE(amplitude_m=1.0))
    from drivedyn.assemble import coupling_rows

    row = coupling_rows(d.disc, "mesh")["delta"] @ d.red.T
    om = d.speed_of("5200 rpm")
    r = mesh_response(d, 16, [om], ste_m=[2e-6], load_N=1500.0, damping=zeta, harmonics=3)
    p = 16 * om
    q = np.linalg.solve(d.stiffness_at(om) - p**2 * d.M + 1j * p * (d.damping_at(om) + Cm), f)
    assert r.dte_m[0, 1] == pytest.approx(2e-6 * (row @ q) * d.scales.length, rel=1e-9)
    # the static load: mean force W, mean deflection W/k̄
    assert r.mesh_force_N[0, 0].real == pytest.approx(1500.0, rel=1e-12)
    assert r.dte_m[0, 0].real == pytest.approx(1500.0 / d.system.couplings[0].stiffness, rel=1e-12)


def _integrate_ltp(model, speed, teeth, wave, ste, delta_s, periods, samples=256):
    """x'' + D x' + K x = c·(k̄[(1+κ)e − κ·δ_s] − k̄·κ·cᵀx), modal coordinates, from rest; the last
    period's mesh deflection (δ_s added) sampled at ``samples`` phases."""
    K, D = model.matrices(speed)
    c, kb = model.c, model.kbar
    wm = teeth * speed
    m = c.size

    def e(th):
        return sum((a * np.exp(1j * (n + 1) * th)).real for n, a in enumerate(ste))

    def rhs(t, y):
        th = wm * t
        kap = wave.values(th) - 1.0
        x, v = y[:m], y[m:]
        g = kb * ((1 + kap) * e(th) - kap * delta_s) - kb * kap * (c @ x)
        return np.concatenate([v, c * g - D @ v - K @ x])

    T = 2 * math.pi / wm
    ts = (periods - 1) * T + T * np.arange(samples) / samples
    sol = solve_ivp(rhs, (0, periods * T), np.zeros(2 * m), method="DOP853", t_eval=ts, rtol=1e-11, atol=1e-16,
                    max_step=T / 64)  # fmt: skip
    return c @ sol.y[:m] + delta_s


@pytest.mark.parametrize("wave", [MeshWave.cosine(0.3), MeshWave.contact_ratio(1.46, smoothing=0.1, orders=8)])
def test_harmonic_balance_matches_long_time_integration(drive, wave):
    d, _ = drive
    sc = d.scales
    om = d.speed_of("3000 rpm")
    model = MeshModel.of(d, modes=6, damping=0.05)
    W, ste = 2000.0, [1e-6, 0.4e-6]
    r = mesh_response(d, 16, [om], wave=wave, ste_m=ste, load_N=W, damping=0.05, harmonics=40, modes=6)
    x = _integrate_ltp(model, om, 16, wave, np.array(ste) / sc.length, W / sc.force / model.kbar, periods=60)
    ck = np.fft.rfft(x) / x.size
    one_sided = np.r_[ck[0], 2 * ck[1:6]] * sc.length
    err = np.abs(one_sided - r.dte_m[0, :6]).max() / np.abs(r.dte_m[0, 1:]).max()
    print(f"HB vs DOP853: {err:.2e}")
    assert err < 1e-9
    assert r.convergence[0] < 1e-5


def test_mean_mesh_force_is_the_load_under_a_varying_stiffness(drive):
    # torsion is free at the bearings: the mesh alone carries the torque, so over a cycle the mean mesh
    # force is the static load W whatever the stiffness wave does (exact with every mode of the basis)
    d, _ = drive
    for rpm in (2000.0, 6000.0):
        r = mesh_response(d, 16, [d.speed_of(f"{rpm} rpm")], wave=MeshWave.contact_ratio(1.462, smoothing=0.05), ste_m=[1e-6],
                          load_N=2000.0, harmonics=16)  # fmt: skip
        assert r.mesh_force_N[0, 0] == pytest.approx(2000.0, rel=1e-9)
        assert r.dynamic_factor[0] == pytest.approx(r.mesh_force_max_N[0] / 2000.0) and r.dynamic_factor[0] > 1


def test_loaded_ste_reading_of_the_dissertation_misses_the_parametric_sidebands(drive):
    # §2.3 keeps the spring constant and puts the stiffness variation into the loaded STE: the same
    # load-induced force, no parametric coupling.  Off resonance that is close; where a mesh order
    # meets the mesh mode (order 3 at 6000 rpm, mode 6 at 4.9 kHz) it misses the sidebands
    d, _ = drive
    w = MeshWave.contact_ratio(1.462, smoothing=0.05)
    sp = [d.speed_of("3000 rpm"), d.speed_of("6000 rpm")]
    full = mesh_response(d, 16, sp, wave=w, load_N=2000.0, harmonics=24)
    lste = mesh_response(d, 16, sp, wave=w, load_N=2000.0, harmonics=24, parametric=False)
    assert lste.mesh_force_N[0, 0] == pytest.approx(2000.0, rel=1e-9)
    r = np.abs(lste.dte_m[:, 1:4]) / np.abs(full.dte_m[:, 1:4])
    assert np.all(np.abs(r[0] - 1) < 0.1)  # 3000 rpm: within 10 % at orders 1-3
    assert r[1, 1] < 0.2 and r[1, 2] < 0.8  # 6000 rpm: order 2 a tenth, order 3 two thirds of the full answer
    same = mesh_response(d, 16, sp[:1], ste_m=[1e-6], load_N=2000.0, harmonics=8, parametric=False)
    ref = mesh_response(d, 16, sp[:1], ste_m=[1e-6], load_N=2000.0, harmonics=8)
    assert np.abs(same.mesh_force_N - ref.mesh_force_N).max() < 1e-9 * np.abs(ref.mesh_force_N).max()  # constant: one answer


def test_rectangular_wave_converges_in_harmonics(drive):
    d, _ = drive
    om = d.speed_of("3000 rpm")
    w = MeshWave.contact_ratio(1.462, orders=200)
    conv = [mesh_response(d, 16, [om], wave=w, load_N=2000.0, harmonics=H, modes=20).convergence[0] for H in (8, 32, 128)]
    assert conv[0] > conv[1] > conv[2]
    assert conv[2] < 1e-2


# -- command line ------------------------------------------------------------------------------------
def test_cli_mesh_response_json_and_plot(drive, tmp_path):
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main

    _, path = drive
    png = tmp_path / "order-map.png"
    r = CliRunner().invoke(main, ["mesh-response", str(path), "--teeth", "16", "--speeds", "2000:6000:3 rpm", "--contact-ratio", "1.462",
                                  "--smoothing", "0.05", "--ste", "1 um", "--load", "2 kN", "--harmonics", "8", "--modes", "30",
                                  "--json", "--plot", str(png)])  # fmt: skip
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["speeds_rpm"] == pytest.approx([2000, 4000, 6000])
    assert out["mesh_frequency_hz"] == pytest.approx([2000 * 16 / 60, 4000 * 16 / 60, 6000 * 16 / 60])
    F = np.array(out["mesh_force_amplitude_N"])
    assert F.shape == (3, 9) and F[:, 0] == pytest.approx([2000.0] * 3, rel=1e-3)  # the load (30 of 189 modes: to 1e-3)
    assert np.array(out["dynamic_factor"]) == pytest.approx(np.array(out["mesh_force_max_N"]) / 2000.0)
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("args,field", [
    (["--variation", "0.1", "--contact-ratio", "1.5"], "--contact-ratio"),
    (["--contact-ratio", "2.5"], "--contact-ratio"),
    (["--smoothing", "0.1"], "--smoothing"),
    (["--load", "3 m"], "--load"),
    (["--ste", "1 N"], "--ste"),
    (["--ste", "1 um", "--ste-phases", "0,90"], "--ste-phases"),
    (["--stiffness-table", "/nonexistent/table.txt"], "--stiffness-table"),
    (["--speeds", "0:100:3 rpm"], "--speeds"),
    (["--damping", "1.5"], "--damping"),
])  # fmt: skip
def test_cli_mesh_response_bad_input_one_line(drive, args, field):
    from click.testing import CliRunner

    from drivedyn.cli import main

    _, path = drive
    r = CliRunner().invoke(main, ["mesh-response", str(path), "--teeth", "16", "--speeds", "2000:3000:2 rpm", *args])
    assert r.exit_code == 2
    assert field in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_time_varying_mesh_doc_runs_as_written(tmp_path, monkeypatch):
    """Every command of docs/time-varying-mesh.md, in order; each output shown must be what the command prints."""
    from test_api import run_doc_commands

    monkeypatch.chdir(tmp_path)
    assert run_doc_commands("time-varying-mesh.md", skip_elided=False) == 2


def test_internal_shaft_damping_enters_the_harmonic_balance(drive):
    # material damping of the shafts: a damping matrix and the circulatory stiffness Ω·Kq of the
    # rotating frame; at zero variation the harmonic balance is the direct solve with both (round-off)
    import dataclasses

    import drivedyn as dd
    from drivedyn.analysis import STE
    from drivedyn.config import load_system_file

    _, path = drive
    sys = load_system_file(path).system
    d = dd.Drive(dataclasses.replace(sys, shafts=tuple(dataclasses.replace(s, internal_damping=2e-5) for s in sys.shafts)))
    assert d.Kq is not None
    om = d.speed_of("4000 rpm")
    r = mesh_response(d, 16, [om], ste_m=[1e-6], damping=0.0, harmonics=3)
    ref = d.direct_response(STE(amplitude_m=1e-6), [16 * om], speed=om)["mesh_deflection"][0] * d.scales.length
    assert r.dte_m[0, 1] == pytest.approx(ref, rel=1e-9)
