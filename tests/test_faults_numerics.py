"""Fault tests of the numerics: inputs that used to give silently wrong numbers, nameless
messages or unbounded work.  Every expected value comes from a closed form, an independent
solve or a property (monotonicity, limits), never from the code under test."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

import drivedyn as dd
from drivedyn.cli import main as cli_main

E, G, RHO, D, L = 200e9, 80e9, 7800.0, 0.045, 0.8


def _beam(k: float, kt: float = 0.0) -> dd.DriveSystem:
    b = dd.Bearing.flexible(k, kt)
    return dd.DriveSystem("beam", (dd.Shaft.circular("s", L, D, E, G, RHO, left_bearing=b, right_bearing=b),), ())


@pytest.mark.parametrize(
    ("kt", "beta_l"),
    [(0.0, [math.pi, 2 * math.pi, 3 * math.pi]), (1e20, [4.730040744862704, 7.853204624095838, 10.995607838001671])],
    ids=["pinned", "clamped"],
)
def test_very_stiff_bearings_give_the_closed_form_support_limit(kt, beta_l):
    """Bearings 1e15 times stiffer than the shaft: the pinned-pinned (no tilt spring) or
    clamped-clamped (stiff tilt spring) beam, ω = (βL)²·sqrt(EI/ρA)/L², in both planes."""
    modes = dd.Drive(_beam(1e20, kt)).modes(7)
    ei, ra = E * math.pi * D**4 / 64, RHO * math.pi * D**2 / 4
    ref = np.asarray(beta_l) ** 2 / L**2 * math.sqrt(ei / ra) / (2 * math.pi)
    bending = modes.frequencies_hz[1:7]  # mode 1: free torsion rotation
    np.testing.assert_allclose(bending, np.repeat(ref, 2), rtol=1e-9)
    assert modes.rigid.sum() == 1


def _spur_on_flexible_bearings(k: float) -> dd.DriveSystem:
    system = dd.get_preset("spur-ch2").build()
    b = dd.Bearing.flexible(k)
    return system.with_(shafts=tuple(s.with_(left_bearing=b, right_bearing=b) for s in system.shafts))


def test_spur_template_on_stiff_bearings_converges_and_never_falls():
    """Four bearings of 1e13 N/m (5e14 × the shaft scale) used to give two rigid-body modes and
    mode 4 = 7.373 against the converged 8.1645; frequencies must rise with the stiffness and
    reach their limit (the pinned supports, solved as constraints by null-space elimination)."""
    ks = [1e3, 1e6, 1e9, 1e11, 1e13, 1e14]
    f = np.array([dd.Drive(_spur_on_flexible_bearings(k)).modes(10).frequencies_dimensionless for k in ks])
    assert np.all(np.diff(f, axis=0) >= -1e-11 * f[-1])  # stiffer never lower
    # the pinned limit as an independent formulation: the bearing rows as exact constraints
    drive = dd.Drive(_spur_on_flexible_bearings(1e13))
    mats = drive.mats
    bearing = [c for c in mats.K_parts if c.startswith("bearing")]
    rows = np.vstack([mats.factors[c] for c in bearing])
    Dn = sla.null_space(np.vstack([mats.constraints, rows / np.linalg.norm(rows, axis=1, keepdims=True)]))
    K = Dn.T @ sum(A for c, A in mats.K_parts.items() if c not in bearing) @ Dn
    Mn = Dn.T @ mats.M @ Dn
    # M is the ill-conditioned one of the energy bases: factor K + M (μ = 1/(ω² + 1))
    mu = sla.eigh(Mn, K + Mn, eigvals_only=True)[::-1][:10]
    limit = np.sqrt(np.abs(1 / mu - 1))
    limit[0] = 0.0  # the rigid rotation of the gear pair
    np.testing.assert_allclose(f[-2], limit, rtol=1e-8, atol=1e-8)
    assert f[-2][3] == pytest.approx(8.16452912, rel=1e-8)
    assert drive.modes(5).rigid.sum() == 1


def test_stiff_bearing_energy_fractions_stay_at_round_off():
    """A 1e14 N/m bearing stores ~1/k of a mode's energy; the split must not report percents."""
    md = dd.Drive(_spur_on_flexible_bearings(1e14)).modes(6)
    fr = md.energy_fractions()
    bearing = sum(v for c, v in fr.items() if c.startswith("bearing"))
    assert np.all(bearing[1:] < 1e-10)
    np.testing.assert_allclose(sum(fr.values())[1:], 1.0, rtol=1e-12)


def test_pair_split_keeps_slow_precession_beside_fast_modes():
    """At Ω = 10000 the slow precession modes (ω ~ 1e-5) sit beside eigenvalues of 1e5 and more:
    a cut relative to the largest |λ| dropped them from `modes` while campbell kept them."""
    drive = dd.Drive(dd.get_preset("helical-ch3").build())
    speed = 1e4
    md = drive.modes(12, speed)
    # reference: every eigenvalue of the first-order companion matrix with Im λ > 0
    m = drive.dof
    Minv = np.linalg.inv(drive.M)
    H = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ drive.K, -speed * Minv @ drive.G]])
    lam = np.linalg.eigvals(H)
    ref = np.sort(lam.imag[lam.imag > 0])[:11]
    assert ref[0] < 1e-3  # the slow modes exist
    np.testing.assert_allclose(md.frequencies_dimensionless[1:], ref, rtol=1e-6, atol=1e-12)
    from drivedyn.study.campbell import campbell

    cb = campbell(drive, [speed - 1.0, speed], count=12)
    np.testing.assert_allclose(cb.frequencies_dimensionless[-1], md.frequencies_dimensionless, rtol=1e-6, atol=1e-12)


def run_cli(args: list[str]) -> tuple[int, str]:
    from click.testing import CliRunner

    res = CliRunner().invoke(cli_main, args)
    return res.exit_code, res.output


def test_cli_stiff_bearing_file(tmp_path):
    """`drivedyn init spur` with four bearings of 1e13 N/m: mode 4 at the converged 8.1645."""
    code, text = run_cli(["init", "spur"])
    assert code == 0
    text = text.replace('= "rigid" ', '= { stiffness = "1e13 N/m" } ')
    (tmp_path / "d.toml").write_text(text)
    code, out = run_cli(["modes", str(tmp_path / "d.toml"), "--count", "5", "--json"])
    assert code == 0, out
    import json

    f = [m["frequency_dimensionless"] for m in json.loads(out)["modes"]]
    assert f[1] > 1.0 and f[3] == pytest.approx(8.16452912, rel=1e-8)
