"""Shaft damping: internal (material, rotating) against stationary (external, Rayleigh) damping.

Closed form: a uniform pinned–pinned shaft.  Its bending modes diagonalise M and K_b together, so
with Rayleigh α·M + β·K_b (stationary) and internal damping β_i (rotating, Kelvin–Voigt) the
complex whirl coordinate r = u + i·v of mode n obeys exactly

    r̈ + (α + (β + β_i)·ω²)·ṙ + ω²·(1 − i·Ω·β_i)·r = 0        (forward; + i·Ω·β_i backward)

so λ solves a quadratic, and the forward mode loses stability at Ω_th = ω·(1 + α/(β_i·ω²)) (with
β = 0): internal damping destabilises above a critical speed, external damping raises the onset.
"""

import math

import numpy as np
import pytest

from drivedyn import Bearing, Drive, DriveSystem, Shaft
from drivedyn.errors import InputError

E, G, RHO, L, D = 211e9, 81.2e9, 7810.0, 1.0, 0.05
A, I = math.pi * D**2 / 4, math.pi * D**4 / 64
W1 = math.pi**2 * math.sqrt(E * I / (RHO * A * L**4))  # first bending frequency (rad/s)


def pinned(**damping) -> Drive:
    sh = Shaft.circular("s", L, D, E, G, RHO, left_bearing=Bearing("pinned"), right_bearing=Bearing("pinned")).with_(**damping)
    return Drive(DriveSystem("pinned shaft", (sh,), (), ()))


def exact_roots(rpm: float, alpha=0.0, beta=0.0, beta_i=0.0, w=W1) -> np.ndarray:
    om = rpm * math.pi / 30
    c = alpha + (beta + beta_i) * w**2
    out = []
    for sense in (1, -1):
        r = np.roots([1.0, c, w**2 * (1 - sense * 1j * om * beta_i)])
        out.append(r[np.argmax(np.abs(r.imag))])
    return np.array([x if x.imag > 0 else x.conjugate() for x in out])


def first_pair(drive: Drive, rpm: float) -> np.ndarray:
    md = drive.modes(4, rpm=rpm)
    return md.eigenvalues[~md.rigid][:2] / drive.scales.time


@pytest.mark.parametrize("rpm", [0.0, 3000.0, 9000.0, 12000.0])
def test_internal_and_external_damping_match_the_closed_form(rpm):
    drive = pinned(internal_damping=2e-6, rayleigh_alpha=0.5)
    got = first_pair(drive, rpm)
    ex = exact_roots(rpm, alpha=0.5, beta_i=2e-6)
    for x in ex:
        assert np.min(np.abs(got - x)) <= 1e-9 * abs(x)


def test_internal_damping_destabilises_forward_whirl_above_the_threshold():
    alpha, beta_i = 0.5, 2e-6
    drive = pinned(internal_damping=beta_i, rayleigh_alpha=alpha)
    th = W1 * (1 + alpha / (beta_i * W1**2)) * 30 / math.pi  # 9846 rpm
    below, above = first_pair(drive, th * (1 - 1e-4)), first_pair(drive, th * (1 + 1e-4))
    assert below.real.max() < 0 < above.real.max()
    # the unstable one is the forward mode (its frequency is the spin's sense)
    md = drive.modes(4, rpm=th * 1.2)
    k = int(np.argmax(md.eigenvalues.real))
    assert md.whirl[k] == "forward"
    # the stability map finds the onset (interpolated between its speeds)
    from drivedyn.logdec import logdec_map

    smap = logdec_map(drive, np.linspace(0.0, 20000.0, 201), count=2)
    assert smap.first_unstable_rpm == pytest.approx(th, rel=1e-3)


def test_internal_damping_alone_is_unstable_right_above_the_critical_speed():
    drive = pinned(internal_damping=2e-6)
    crit = W1 * 30 / math.pi
    assert first_pair(drive, crit * 0.999).real.max() < 0 < first_pair(drive, crit * 1.001).real.max()


def test_stationary_rayleigh_damping_never_destabilises():
    drive = pinned(rayleigh_alpha=0.5, rayleigh_beta=2e-6)
    for rpm in (0.0, 20000.0, 60000.0):
        got = first_pair(drive, rpm)
        assert got.real.max() < 0
        for x in exact_roots(rpm, alpha=0.5, beta=2e-6):
            assert np.min(np.abs(got - x)) <= 1e-9 * abs(x)


def test_shaft_damping_from_a_file_and_bad_values(tmp_path):
    from drivedyn.config import load_system_file

    f = tmp_path / "s.toml"
    f.write_text(
        'name = "damped shaft"\n[[shafts]]\nname = "s"\nlength = "1 m"\ndiameter = "50 mm"\n'
        'youngs_modulus = "211 GPa"\nshear_modulus = "81.2 GPa"\ndensity = "7810 kg/m^3"\n'
        'left_bearing = "pinned"\nright_bearing = "pinned"\ninternal_damping = "2 us"\nrayleigh_alpha = "0.5 1/s"\n'
    )
    sh = load_system_file(f).system.shafts[0]
    assert sh.internal_damping == pytest.approx(2e-6) and sh.rayleigh_alpha == pytest.approx(0.5)
    with pytest.raises(InputError, match="internal_damping"):
        Shaft.circular("s", L, D, E, G, RHO).with_(internal_damping=-1.0)


def test_transient_energy_balance_with_internal_damping():
    """The circulatory force does work: the energy balance must still close."""
    from drivedyn import Disk
    from drivedyn.transient import runup_transient
    from drivedyn.unbalance import Unbalance

    sh = Shaft.circular("s", L, D, E, G, RHO, left_bearing=Bearing.flexible(5e6, damping=500.0),
                        right_bearing=Bearing.flexible(5e6, damping=500.0)).with_(internal_damping=1e-4)  # fmt: skip
    system = DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.5, 0.0, 0.0, 10.0, 0.1, 0.05, 0.05, 0.1),), ())
    run = runup_transient(Drive(system), Unbalance(1e-4, disk="disk"), 0.0, 3000.0, 3000.0, modes=6)
    assert run.energy_error < 1e-6


def test_logdec_command_json_plot_and_errors(tmp_path):
    """`drivedyn logdec` gives the same numbers as the API, with the onset of the internal-damping instability."""
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.config import system_toml
    from drivedyn.logdec import logdec_map

    drive = pinned(internal_damping=2e-6, rayleigh_alpha=0.5)
    path = tmp_path / "shaft.toml"
    path.write_text(system_toml(drive.system))
    args = ["logdec", str(path), "--speeds", "0:20000:41 rpm", "--modes", "2"]
    r = CliRunner().invoke(main, [*args, "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    api = logdec_map(drive, np.linspace(0.0, 20000.0, 41), 2)
    assert out["speeds_rpm"] == api.speeds_rpm.tolist() and [m["mode"] for m in out["modes"]] == [2, 3]  # mode 1: the rigid-body rotation
    np.testing.assert_allclose(out["modes"][0]["log_decrement"], api.log_decrements[:, 0], rtol=1e-12)
    th = W1 * (1 + 0.5 / (2e-6 * W1**2)) * 30 / math.pi
    assert out["first_unstable_rpm"] == pytest.approx(th, rel=2e-3)
    r = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "ld.png")])
    assert r.exit_code == 0 and (tmp_path / "ld.png").stat().st_size > 0 and "first unstable speed" in r.output
    for bad, field in ((["--speeds", "0:9000:5 Hz"], "--speeds"), (["--modes", "0"], "--modes")):
        r = CliRunner().invoke(main, [*args, *bad])
        assert r.exit_code == 2 and field in r.output and "Traceback" not in r.output
