"""Axial (bar) shaft fields, axial bearings and the helical mesh's axial component (issue 16 item 2).

Checked against closed forms of the bar ρA ä = EA a'' (characteristic equations solved here by
bracketing, independent of the basis and the assembly) and, for the helical coupling, against the
finite-element reference of tests/fe_reference.py.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import drivedyn as dd
from drivedyn.errors import InputError
from drivedyn.model import Bearing, Disk, DriveSystem, Shaft
from drivedyn.presets import PRESETS

E, G, RHO, D, L = 206e9, 79.3e9, 7850.0, 0.05, 0.8
C = math.sqrt(E / RHO)  # bar wave speed, m/s
EA = E * math.pi * D**2 / 4


def roots(f, count: int, top: float, step: float) -> np.ndarray:
    """The first ``count`` sign changes of f on (0, top) that are roots, not poles (|f| small at the root)."""
    out, x = [], step * 1e-3
    fx = f(x)
    while len(out) < count and x < top:
        y = x + step
        fy = f(y)
        if np.sign(fx) != np.sign(fy):
            r = brentq(f, x, y, xtol=1e-15, rtol=4 * np.finfo(float).eps)
            if abs(f(r)) < 1e-6 * (1 + abs(fx) + abs(fy)):
                out.append(r)
        x, fx = y, fy
    assert len(out) == count
    return np.array(out)


def bar(left: Bearing, right: Bearing | None, disks=(), basis=None) -> dd.Drive:
    shaft = Shaft.circular("s", L, D, E, G, RHO, left_bearing=left, right_bearing=right, clamped_right=right is not None, axial=True)
    return dd.Drive(DriveSystem("bar", (shaft,), tuple(disks)), basis)


def axial_frequencies(drive: dd.Drive, count: int, cat: str = "axial_1") -> np.ndarray:
    m = drive.modes(drive.dof + drive.red.rigid_count)
    fr = m.energy_fractions()
    axial = sum(v for c, v in fr.items() if "axial" in c)
    return m.frequencies_hz[axial > 0.5][:count]


HELD = Bearing().with_axial("rigid")


@pytest.mark.parametrize(
    ("left", "right", "exact"),
    [
        (HELD, Bearing(), [(2 * n - 1) * C / (4 * L) for n in range(1, 7)]),  # held–free
        (HELD, HELD, [n * C / (2 * L) for n in range(1, 7)]),  # held–held
        (Bearing(), HELD, [(2 * n - 1) * C / (4 * L) for n in range(1, 7)]),  # free–held
    ],
)
def test_bar_modes_match_the_closed_form(left, right, exact):
    f = axial_frequencies(bar(left, right), 6)
    np.testing.assert_allclose(f, exact, rtol=1e-9)


def test_thrust_spring_bar_matches_its_characteristic_equation():
    """Held at x = 0, thrust spring k at x = L: EA·β·cos βL + k·sin βL = 0 (a = sin βx)."""
    k = 3e8  # N/m, a rolling-element thrust bearing
    drive = bar(HELD, Bearing().with_axial("flexible", k))
    beta = roots(lambda b: EA * b * math.cos(b * L) + k * math.sin(b * L), 5, 40 / L, 0.05 / L)
    np.testing.assert_allclose(axial_frequencies(drive, 5), beta * C / (2 * math.pi), rtol=1e-9)


def test_bar_with_a_mid_span_disk_matches_its_characteristic_equation():
    """Held–held bar with a rigid disk (mass m, thickness h) at a: m·ω² = EA·β·(cot βl1 + cot βl2),
    l1 = a and l2 = L − a − h (the shaft under the disk carries nothing, as in the model)."""
    a, h, m = 0.3, 0.04, 12.0
    disk = Disk("g", "s", a, h, 0.02, m, 0.05, 0.03, 0.03, 0.1)
    drive = bar(HELD, HELD, [disk])
    l1, l2 = a, L - a - h
    rhoA = RHO * math.pi * D**2 / 4

    def f(b):  # multiplied by sin βl1·sin βl2 to remove the poles
        w2 = (b * C) ** 2
        return m * w2 * math.sin(b * l1) * math.sin(b * l2) - EA * b * math.sin(b * (l1 + l2))

    assert rhoA > 0
    beta = roots(f, 5, 60 / L, 0.02 / L)
    np.testing.assert_allclose(axial_frequencies(drive, 5), beta * C / (2 * math.pi), rtol=1e-8)


def test_axial_basis_converges():
    """Held–free bar: the error of the first five bar modes falls with the axial basis size to round-off."""
    exact = np.array([(2 * n - 1) * C / (4 * L) for n in range(1, 6)])
    errs = []
    for size in (6, 8, 10, 12, 14, 18):
        f = axial_frequencies(bar(HELD, Bearing(), basis=dd.BasisSizes(axial=size)), 5)
        errs.append(np.max(np.abs(f - exact) / exact))
    assert all(b < a or b < 1e-13 for a, b in itertools.pairwise(errs)), errs
    assert errs[0] > 1e-4 and errs[-1] < 1e-12, errs


def _helical_axial(beta_deg: float, thrust: float | None = None) -> DriveSystem:
    """The Chapter 3 helical drive with axial fields: each cantilever held axially at its bearing
    (rigidly, or by a thrust spring ``thrust`` N/m)."""
    s = PRESETS["helical-ch3"].build()
    ei = s.shafts[0].bending_rigidity_coupled
    d = (64 * ei / (math.pi * E)) ** 0.25  # the round steel shaft of that rigidity
    ea = 16 * ei / d**2  # E·A = 16·E·I/d²
    held = Bearing().with_axial("rigid") if thrust is None else Bearing().with_axial("flexible", thrust)
    shafts = tuple(sh.with_(axial_rigidity=ea, left_bearing=held) for sh in s.shafts)
    return s.with_(shafts=shafts, couplings=tuple(c.__class__(**{**c.__dict__, "helix_angle_deg": beta_deg}) for c in s.couplings))


def test_spur_mesh_leaves_the_axial_fields_uncoupled_exactly():
    """β = 0: every mode is purely axial or has no axial energy; the other frequencies are those of
    the drive without axial fields, the axial ones those of each clamped bar with its tip gear
    (βL·tan βL = ρAL/m)."""
    s = _helical_axial(0.0)
    drive = dd.Drive(s)
    m = drive.modes(60)
    fr = m.energy_fractions()
    ax = fr["axial_1"] + fr["axial_2"]
    el = ~m.rigid
    assert np.all((ax[el] < 1e-13) | (ax[el] > 1 - 1e-13)), ax[el]
    plain = dd.Drive(PRESETS["helical-ch3"].build().with_(couplings=s.couplings)).modes(60)
    other = m.frequencies_hz[el & (ax < 0.5)]
    np.testing.assert_allclose(other[:30], plain.frequencies_hz[~plain.rigid][:30], rtol=1e-11)
    got = np.sort(m.frequencies_hz[el & (ax > 0.5)])[:4]
    exact = []
    for sh in s.shafts:
        disk = s.disks_on(sh.name)[0]
        ratio = sh.mass_per_length * sh.length / disk.mass
        c = math.sqrt(sh.axial_rigidity / sh.mass_per_length)
        exact += list(roots(lambda x, q=ratio: x * math.sin(x) - q * math.cos(x), 2, 10.0, 0.01) * c / sh.length / (2 * math.pi))
    np.testing.assert_allclose(got, np.sort(exact)[:4], rtol=1e-9)


def test_helical_mesh_couples_the_axial_fields():
    m = dd.Drive(_helical_axial(20.0, thrust=2e8)).modes(30)
    fr = m.energy_fractions()
    ax = fr["axial_1"] + fr["axial_2"]
    mixed = (ax > 1e-3) & (ax < 0.999)
    assert mixed.sum() >= 3, ax


def test_axial_inputs_are_checked():
    with pytest.raises(InputError, match="bearing.axial_stiffness"):
        Bearing(axial="flexible")
    with pytest.raises(InputError, match="bearing.axial_damping"):
        Bearing(axial_damping=5.0)
    with pytest.raises(InputError, match="bearing.axial"):
        Bearing(axial="clamped")
    with pytest.raises(InputError, match=r"shafts\.s\.bearings"):
        Shaft.circular("s", L, D, E, G, RHO, axial=True)  # nothing holds it axially
    with pytest.raises(InputError, match=r"shafts\.s\.axial_rigidity"):
        Shaft.circular("s", L, D, E, G, RHO, left_bearing=HELD)  # held, but no axial field


def test_axial_parts_round_trip_through_toml(tmp_path):
    from drivedyn.config import load_system_file, system_toml

    s = _helical_axial(20.0)
    shafts = (s.shafts[0].with_(length=0.09, right_bearing=Bearing.flexible(2e8).with_axial("flexible", 4e8, 1e3)),) + s.shafts[1:]
    s = s.with_(shafts=shafts, disks=tuple(d if d.shaft != "shaft1" else d.__class__(**{**d.__dict__, "position": 0.03}) for d in s.disks))
    dd.Drive(s)  # a valid drive
    p = tmp_path / "ax.toml"
    p.write_text(system_toml(s))
    assert load_system_file(p).system == s


def test_axial_bearing_tables_in_a_system_file(tmp_path):
    from drivedyn.config import ConfigError, load_system_file

    text = f"""
name = "bar"
[[shafts]]
name = "s"
length = "{L} m"
diameter = "{D} m"
youngs_modulus = "{E} Pa"
shear_modulus = "{G} Pa"
density = "{RHO} kg/m^3"
axial = true
left_bearing = {{ kind = "rigid", axial_stiffness = "300 MN/m" }}
right_bearing = {{ kind = "pinned", axial = "rigid" }}
"""
    p = tmp_path / "bar.toml"
    p.write_text(text)
    s = load_system_file(p).system
    assert s.shafts[0].left_bearing == Bearing("rigid").with_axial("flexible", 3e8)
    assert s.shafts[0].right_bearing == Bearing("pinned").with_axial("rigid")
    assert s.shafts[0].axial_rigidity == pytest.approx(EA, rel=1e-14)
    p.write_text(text.replace('axial = "rigid"', 'axial = "flexible"'))
    with pytest.raises(ConfigError, match=r"right_bearing\.axial_stiffness"):
        load_system_file(p)
    p.write_text(text.replace('kind = "pinned", axial = "rigid"', 'kind = "pinned", stiffness = "1 GN/m"'))
    with pytest.raises(ConfigError, match=r"right_bearing\.stiffness"):
        load_system_file(p)


@pytest.mark.parametrize("beta_deg", [0.0, 20.0, 35.0])
def test_helical_axial_drive_matches_the_finite_element_reference(beta_deg):
    """Coupled bending–torsion–axial drive (thrust springs at the bearings) against the independent
    FE discretisation of tests/fe_reference.py (Hermite/quadratic elements, Richardson-extrapolated)."""
    from fe_reference import fe_static, from_drive_system

    s = _helical_axial(beta_deg, thrust=2e8)
    count = 16
    w_fe, err, fr_fe = fe_static(from_drive_system(s), count + 2)
    assert np.max(err[:count]) < 1e-6
    m = dd.Drive(s).modes(count)
    el = ~m.rigid
    np.testing.assert_allclose(m.frequencies_dimensionless[el], w_fe[:count][el], rtol=1e-8)  # measured 2.9e-9
    fr = m.energy_fractions()
    # summed over the two shafts: their bar modes are degenerate at β = 0 (equal shafts), any split valid
    for cats in (("axial_1", "axial_2"), ("bearing_1_left_axial", "bearing_2_left_axial"), ("mesh",)):
        np.testing.assert_allclose(sum(fr[c] for c in cats)[el], sum(fr_fe[c] for c in cats)[:count][el], atol=1e-6)


def test_rigid_axial_bearing_load_matches_the_closed_form():
    """Bar held at x = 0, harmonic axial force F at the free end x = L: the bearing carries
    F/cos(βL), β = ω/c (a = F·sin βx / (EA·β·cos βL)); modal superposition and the direct solve."""
    drive = bar(HELD, Bearing())
    F = 1000.0  # N
    hz = np.array([50.0, 700.0, 1500.0, 2500.0, 6000.0])
    resp = drive.response(dd.ShaftForce(1, "axial", L, amplitude_newton=F), ",".join(f"{f:g}" for f in hz) + " Hz", damping=0.0)
    si, units = resp.si()
    assert units["bearing_s_left_force_axial_N"] == "N"
    beta = 2 * math.pi * hz / C
    exact = F / np.cos(beta * L)
    np.testing.assert_allclose(si["bearing_s_left_force_axial_N"].real, exact, rtol=1e-7)
    a_tip = F * np.sin(beta * L) / (EA * beta * np.cos(beta * L))
    direct = drive.direct_response(dd.ShaftForce(1, "axial", L, amplitude_newton=F), resp.frequencies_dimensionless)
    np.testing.assert_allclose(direct["bearing_s_left_force_axial"].real * drive.scales.force, exact, rtol=1e-7)
    assert a_tip.size == hz.size


def test_thrust_spring_load_and_damper():
    """Held bar end on a thrust spring k and damper c, quasi-static (50 Hz ≪ the bar modes): the
    spring and damper carry the whole force, (k + iωc)·a = F with a = F/(k + iωc + EA/L·…) → load ≈ F."""
    k, c = 2e8, 5e3
    drive = bar(Bearing().with_axial("flexible", k, c), Bearing())
    F, f = 1000.0, 20.0
    si, _ = drive.response(dd.ShaftForce(1, "axial", L, amplitude_newton=F), f"{f} Hz", damping=0.0).si()
    # quasi-static: the bar is a spring EA/L in series with the bearing; its inertia ~ (ω/ω1)² ~ 1e-4
    w = 2 * math.pi * f
    kb = k + 1j * w * c
    a_end = F / kb
    np.testing.assert_allclose(si["axial_deflection_s_left_m"][0], a_end, rtol=2e-3)
    np.testing.assert_allclose(si["bearing_s_left_force_axial_N"][0], F, rtol=2e-3)
    assert abs(si["bearing_s_left_force_axial_N"][0].imag) > 0  # the damper's share is in the load


def test_helical_mesh_axial_force_reaches_the_thrust_bearings():
    """Slow harmonic torque on a helical drive (the pair turns freely: the mesh carries what
    accelerates gear 2): each shaft's axial bearing carries the mesh force's axial component,
    ∓sinβ·F_mesh (axial equilibrium of the shaft; the axial inertia is ~ (p/ω)² of it)."""
    s = _helical_axial(20.0, thrust=2e8)
    s = s.with_(shafts=(s.shafts[0].with_(left_bearing=HELD),) + s.shafts[1:])  # shaft 1 held rigidly, shaft 2 on a thrust spring
    drive = dd.Drive(s)
    f1 = drive.modes(3).frequencies_hz[1]
    torque = dd.ShaftTorque(1, 0.0, amplitude_newton_metre=10.0)
    resp = drive.response(torque, f"{1e-3 * f1} Hz", damping=0.0)
    si, _ = resp.si()
    sb = math.sin(math.radians(20.0))
    fm = si["mesh_force_N"][0]
    assert abs(fm) > 10.0
    np.testing.assert_allclose(si["bearing_shaft1_left_force_axial_N"][0], -sb * fm, rtol=1e-5)
    np.testing.assert_allclose(si["bearing_shaft2_left_force_axial_N"][0], sb * fm, rtol=1e-5)
    spur = dd.Drive(_helical_axial(0.0, thrust=2e8)).response(torque, f"{1e-3 * f1} Hz")
    assert np.abs(spur.si()[0]["bearing_shaft2_left_force_axial_N"]).max() == 0.0  # β = 0: no axial load at all


def _template(tmp_path, beta_deg: float | None = None) -> dd.Drive:
    from drivedyn.config import load_system_file
    from drivedyn.templates import TEMPLATES

    p = tmp_path / "ha.toml"
    p.write_text(TEMPLATES["helical-axial"])
    f = load_system_file(p)
    if beta_deg is None:
        return dd.Drive(f)
    s = f.system
    return dd.Drive(s.with_(couplings=tuple(c.__class__(**{**c.__dict__, "helix_angle_deg": beta_deg}) for c in s.couplings)), speed=f.speed())


def test_helical_axial_template_runs_every_output(tmp_path):
    from click.testing import CliRunner

    from drivedyn.cli import main
    from drivedyn.unbalance import Unbalance, unbalance_response

    drive = _template(tmp_path)
    m = drive.modes(12)
    fr = m.energy_fractions()
    assert {"axial_1", "axial_2", "bearing_1_left_axial", "bearing_2_left_axial"} <= set(fr)
    ax = sum(v for c, v in fr.items() if "axial" in c)
    assert np.sum((ax > 0.05) & (ax < 0.95)) >= 3  # coupled axial–bending–mesh modes
    m.plot(tmp_path / "shapes.png", kind="shapes", modes=[2, 3])
    r = CliRunner().invoke(main, ["response", str(tmp_path / "ha.toml"), "--frequencies", "100:1000:4 Hz", "--damping", "0.02", "--json"])
    assert r.exit_code == 0, r.output
    import json

    out = json.loads(r.stdout)["outputs"]
    assert out["bearing_input_left_force_axial_N"]["unit"] == "N" and max(out["bearing_input_left_force_axial_N"]["amplitude"]) > 1.0
    ub = unbalance_response(drive, Unbalance(disk="pinion", amount=1e-4), np.linspace(100, 3000, 5))
    assert np.abs(ub.axial_loads_N["bearing_input_left_force_axial"]).max() > 0
    assert "axial_bearing_loads_N" in ub.to_dict() and "axial bearing loads" in ub.table()
    spur = unbalance_response(_template(tmp_path, 0.0), Unbalance(disk="pinion", amount=1e-4), np.linspace(100, 3000, 5))
    # β = 0: none but the round-off of the reduced coordinates (which mix all fields)
    assert np.abs(spur.axial_loads_N["bearing_input_left_force_axial"]).max() < 1e-12 * np.abs(ub.axial_loads_N["bearing_input_left_force_axial"]).max()


def test_the_axial_basis_of_a_file_reaches_the_cli_and_the_report_check(tmp_path):
    from drivedyn.cli import resolve_setup
    from drivedyn.report import _larger_basis
    from drivedyn.templates import TEMPLATES

    p = tmp_path / "ha.toml"
    p.write_text(TEMPLATES["helical-axial"] + "\n[basis]\naxial = 10\n")
    setup = resolve_setup(str(p), bending=20)
    assert (setup.basis.bending, setup.basis.axial) == (20, 10)
    assert _larger_basis(setup.basis).axial == 14


def test_mode_shape_plots_draw_the_axial_field(tmp_path):
    from drivedyn.plot.modeshape import mode_shape_lines

    m = _template(tmp_path).modes(4)
    L = m.drive.scales.length
    n = max(range(2, 5), key=lambda k: m.energy_fractions(k)["axial_2"] + m.energy_fractions(k)["bearing_2_left_axial"])
    lines = mode_shape_lines(m, n)
    # independently of the plot's scaling: its axial line is the field itself, on the scale of u and v
    x = np.linspace(0, m.drive.system.shafts[1].length, 241)
    a = np.real(m.field(n, 2, "axial", x / L, dimensionless=True)) * L
    v = np.real(m.field(n, 2, "v", x / L, dimensionless=True)) * L
    assert "axial_mm" in lines[1] and np.abs(lines[1]["axial_mm"]).max() > 0.5  # the wheel's axial mode shows
    k = np.argmax(np.abs(a))
    assert lines[1]["axial_mm"][k] * v[k] == pytest.approx(lines[1]["v_mm"][k] * a[k], rel=1e-9, abs=1e-12)
