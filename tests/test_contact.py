"""Contact loss with backlash: the linear regime equals the harmonic balance; the single-mesh model of
Kahraman & Singh (1990) — separation sets in where the linear amplitude reaches the static
deflection (closed form), the response jumps between two branches in a sweep up and down, and the
upper branch agrees with a first-harmonic describing-function balance (their analytical method)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from drivedyn.contact import integrate_contact
from drivedyn.mesh_response import MeshModel, MeshWave, mesh_response


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    import drivedyn as dd
    from drivedyn.templates import TEMPLATES

    p = tmp_path_factory.mktemp("spur") / "spur.toml"
    p.write_text(TEMPLATES["spur"])
    return dd.Drive(p)


def test_heavily_loaded_backlash_mesh_is_the_linear_harmonic_balance(drive):
    # the load keeps the teeth in contact: the piecewise-linear mesh never leaves its linear branch
    sc = drive.scales
    om = drive.speed_of("3000 rpm")
    wave = MeshWave.cosine(0.2)
    model = MeshModel.of(drive, modes=6, damping=0.05)
    W, ste = 5000.0, [1e-6]
    r = mesh_response(drive, 16, [om], wave=wave, ste_m=ste, load_N=W, damping=0.05, harmonics=30, modes=6)
    assert not r.contact_loss[0]
    st, _, _, x = integrate_contact(model, om, 16, wave=wave, ste=np.array(ste) / sc.length, delta_s=W / sc.force / model.kbar,
                                    backlash=50e-6 / sc.length, periods=60, record=1, samples=128, rtol=1e-10)  # fmt: skip
    assert st.separations == 0 and st.separated_fraction == 0
    ck = np.fft.rfft(x) / x.size
    hb = r.dte_m[0, :4] / sc.length - np.r_[0, ste[0] / sc.length, 0, 0]  # x = δ − e
    assert np.abs(np.r_[ck[0], 2 * ck[1:4]] - hb).max() < 1e-7 * np.abs(hb[1:]).max()


# -- Kahraman & Singh (1990), J. Sound Vib. 142(1) 49-75: the single-mesh torsional model with backlash --------
# m_e·p̈ + c·ṗ + k·f(p − e) = F_m with p the relative displacement along the line of action, e the STE;
# dimensionless (unit natural frequency, k = 1), x = p − e the deflection of the tooth spring:
#     x'' + 2ζx' + g(x) = F_m − e'' − 2ζe',   g = x (contact), 0 (apart), x + b (back side).
# K&S keep −e'' only (their internal excitation F_ah·Ω²·cos Ωt); here the damper also carries e.  In
# drivedyn's terms: one mode of unit frequency, k̄ = 1, δ_s = F_m, the STE E at mesh order 1.
ZETA, FM, E, B = 0.05, 0.1, 0.04, 2.0


def ks_amplitude(Om, y0=None, periods=60, record=3):
    st, y, _, x = integrate_contact(MeshModel.single_degree(damping=ZETA), Om, 1, ste=[E], delta_s=FM, backlash=B, periods=periods,
                                    record=record, y0=y0, samples=64, rtol=1e-9)  # fmt: skip
    return st, y, x


def linear_amplitude(Om):
    """Amplitude of x for the linear mesh (closed form)."""
    return E * abs(Om**2 - 2j * ZETA * Om) / abs(1 - Om**2 + 2j * ZETA * Om)


def test_single_mesh_linear_below_separation_closed_form():
    Om = 0.6
    assert linear_amplitude(Om) < FM
    st, _, x = ks_amplitude(Om, periods=150)
    assert st.separations == 0
    first = 2 * abs(np.fft.rfft(x)[3]) / x.size  # mesh order 1 over a record of 3 periods
    assert first == pytest.approx(linear_amplitude(Om), rel=1e-6)


def test_single_mesh_separation_threshold_and_jump():
    # the teeth separate where the linear amplitude reaches the static deflection F_m (closed form, the
    # lower root); sweeping up the response stays linear to there, sweeping down it stays separated below
    # it: two answers at one speed, the jump of K&S's softening frequency responses
    om_s = brentq(lambda w: linear_amplitude(w) - FM, 0.5, 1.0)
    speeds = np.r_[0.6, 0.7, om_s - 0.01, om_s + 0.01, np.arange(0.95, 1.26, 0.1)]
    up, down = [], []
    y = None
    for Om in speeds:
        st, y, _ = ks_amplitude(Om, y)
        up.append(st)
    for Om in speeds[::-1]:
        st, y, _ = ks_amplitude(Om, y)
        down.append(st)
    down = down[::-1]
    sep_up = [s.separations > 0 for s in up]
    sep_down = [s.separations > 0 for s in down]
    assert sep_up[:4] == [False, False, False, True] and all(sep_up[3:])  # beyond Ω_s: separated up to 1.25
    assert sep_down[2] and not sep_up[2]  # hysteresis: separated coming down, in contact going up
    pp_up, pp_down = (np.array([s.x_max - s.x_min for s in b]) for b in (up, down))
    assert pp_down[2] > 2 * pp_up[2]
    assert pp_up[0] == pytest.approx(pp_down[0], rel=1e-3) and pp_up[-1] == pytest.approx(pp_down[-1], rel=1e-3)


def describing_function(Om, guess):
    """First-harmonic balance x = x0 + a·cos ψ of x'' + 2ζx' + max(x, 0) = F_m + R·cos(ψ − φ) (one-sided
    contact, K&S's analytical method): the mean and the amplitude, φ eliminated, the clearance function
    averaged over a cycle."""
    psi = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    R = E * abs(Om**2 - 2j * ZETA * Om)

    def eqs(v):
        x0, a = v
        g = np.maximum(x0 + a * np.cos(psi), 0.0)
        g0, g1c = g.mean(), 2 * (g * np.cos(psi)).mean()
        return [g0 - FM, math.hypot(g1c - Om**2 * a, 2 * ZETA * Om * a) - R]

    sol, _, ok, _ = fsolve(eqs, guess, full_output=True)
    assert ok == 1
    return sol


def test_single_mesh_upper_branch_matches_describing_function():
    Om = 0.9
    st, _, x = ks_amplitude(Om, y0=[-0.3, 0.0], periods=200)  # from a large amplitude: the upper branch
    assert st.separations > 0 and st.impacts == 0
    x0, a = describing_function(Om, [np.mean(x), 0.5 * (st.x_max - st.x_min)])
    print("time integration", 0.5 * (st.x_max - st.x_min), np.mean(x), "describing function", a, x0)
    assert 0.5 * (st.x_max - st.x_min) == pytest.approx(a, rel=0.05)


def test_cli_backlash_sweep_where_linear_stops_holding(drive, tmp_path):
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main

    p = tmp_path / "spur.toml"
    from drivedyn.templates import TEMPLATES

    p.write_text(TEMPLATES["spur"])
    r = CliRunner().invoke(main, ["mesh-response", str(p), "--teeth", "16", "--speeds", "4000,6000 rpm", "--contact-ratio", "1.462",
                                  "--smoothing", "0.05", "--ste", "1 um", "--load", "2 kN", "--modes", "6", "--backlash", "40 um",
                                  "--json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    c = out["contact"]
    # at 4000 rpm the linear answer holds (no separation either way); at 6000 rpm the mesh-mode resonance
    # drives the force negative in the linear answer, and the time integration finds the teeth apart
    assert c["linear_predicts_contact_loss"] == [False, True] == out["contact_loss"]
    assert c["up"]["separated_fraction"][0] == 0 and c["down"]["separated_fraction"][0] == 0
    assert c["up"]["separated_fraction"][1] > 0 and c["down"]["separated_fraction"][1] > 0
    # where the teeth stay in contact, the integration's DTE is the harmonic balance's (6 modes each; the
    # integration's peak-to-peak from 64 samples a period of a wave with sharp steps: to 2 %)
    assert c["up"]["dte_peak_to_peak_m"][0] == pytest.approx(out["dte_peak_to_peak_m"][0], rel=2e-2)
    r = CliRunner().invoke(main, ["mesh-response", str(p), "--teeth", "16", "--speeds", "4000 rpm", "--backlash", "40 um"])
    assert r.exit_code == 2 and "--load" in r.stderr and len(r.stderr.strip().splitlines()) == 1
