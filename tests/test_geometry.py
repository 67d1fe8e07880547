"""Gears, pulleys and belt spans by geometry; ISO 6336-1 mesh stiffness; pinned bearings; point disks.

Reference values are independent of the code: ISO/TR 6336-30:2017 example 1 (as tabulated in the
reference column of gfsReboucas/Drivetrain ISO_6336.m example_01, see docs/theory.md), the
standard's own constants, closed-form beam frequencies and hand formulas.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import drivedyn as dd
from drivedyn.config import parse_system_file
from drivedyn.errors import InputError
from drivedyn.geometry import Gear, Pulley, belt_free_length, belt_span_stiffness, gear_mesh, mesh_stiffness
from drivedyn.model import Disk, DriveSystem, Shaft

# ISO/TR 6336-30:2017, example 1: mn = 8 mm, αn = 20°, z = 17/103, b = 100 mm, x = 0.145/0, β = 15.8°,
# a_w = 500 mm, basic rack with hfP = 1.4 mn; reference values of its result table
TR_EXAMPLE = {"zn1": 18.905, "zn2": 114.543, "c_th": 17.85584, "c_prime": 12.37047, "c_gamma_alpha": 17.46485, "c_gamma_beta": 14.84512}


def _tr_pair():
    kw = {"pressure_angle_deg": 20.0, "helix_angle_deg": 15.8, "dedendum_coefficient": 1.4}
    return Gear(8e-3, 17, 0.1, profile_shift=0.145, **kw), Gear(8e-3, 103, 0.1, profile_shift=0.0, **kw)


def test_iso_tr_6336_30_example_1():
    g1, g2 = _tr_pair()
    s = mesh_stiffness(g1, g2, center_distance=0.5)
    assert g1.virtual_teeth == pytest.approx(TR_EXAMPLE["zn1"], rel=1e-4)
    assert g2.virtual_teeth == pytest.approx(TR_EXAMPLE["zn2"], rel=1e-4)
    assert s.single_theoretical == pytest.approx(TR_EXAMPLE["c_th"], rel=1e-5)  # printed to 7 digits
    assert s.single == pytest.approx(TR_EXAMPLE["c_prime"], rel=1e-5)
    # cγ carries εα, which depends on the example's tip diameters (not restated here): 0.1 %
    assert s.mesh_alpha == pytest.approx(TR_EXAMPLE["c_gamma_alpha"], rel=1e-3)
    assert s.mesh_beta == pytest.approx(TR_EXAMPLE["c_gamma_beta"], rel=1e-3)
    assert s.factors["CB"] == pytest.approx(0.9)  # [1 + 0.5(1.2 − 1.4)]·[1 − 0]


def test_iso_constants_for_standard_spur_steel_gears():
    """ISO 6336-1 9.3.1: c′ ≈ 14 and cγα ≈ 20 N/(mm·µm) for solid steel spur gears, standard rack."""
    # typical gearbox pairs (z1 = 25…40, u = 2…3); the constants are the standard's round figures:
    # c′ within 5 %, cγα (which grows with εα = 1.68…1.79 here) within 20 %
    for z1 in (25, 30, 40):
        for u in (2, 3):
            s = mesh_stiffness(Gear(3e-3, z1, 0.03), Gear(3e-3, z1 * u, 0.03))
            assert abs(s.single / 14.0 - 1) < 0.05, (z1, u, s.single)
            assert abs(s.mesh_alpha / 20.0 - 1) < 0.20, (z1, u, s.mesh_alpha)
    # the limit of very many teeth: q′ → C1, c′ → CM·CB/C1 = 0.8·0.975/0.04723
    s = mesh_stiffness(Gear(1e-3, 100000, 0.01), Gear(1e-3, 100000, 0.01))
    assert s.single == pytest.approx(0.8 * 0.975 / 0.04723, rel=1e-4)


def test_iso_factors_material_load_helix():
    spur = mesh_stiffness(Gear(3e-3, 30, 0.03), Gear(3e-3, 60, 0.03))
    # cast iron on steel: E_eq = 2·E1·E2/(E1 + E2) relative to 206 GPa
    ci = mesh_stiffness(Gear(3e-3, 30, 0.03), Gear(3e-3, 60, 0.03, youngs_modulus=118e9))
    assert ci.single / spur.single == pytest.approx(2 * 118 / (206 + 118), rel=1e-12)
    # a line load of 50 N/mm (< 100) scales c′ by (50/100)^0.25
    light = mesh_stiffness(Gear(3e-3, 30, 0.03), Gear(3e-3, 60, 0.03), line_load=50e3)
    assert light.single / spur.single == pytest.approx(0.5**0.25, rel=1e-12)
    assert mesh_stiffness(Gear(3e-3, 30, 0.03), Gear(3e-3, 60, 0.03), line_load=300e3).single == spur.single
    assert spur.mesh_beta == pytest.approx(0.85 * spur.mesh_alpha)
    assert spur.mesh_alpha == pytest.approx(spur.single * (0.75 * spur.contact_ratio + 0.25))
    # N/m: cγα [N/(mm·µm)] · b [mm] · 1e6
    assert spur.transverse_stiffness == pytest.approx(spur.mesh_alpha * 30 * 1e6)
    # spur contact ratio by hand (x = 0, a = (d1 + d2)/2): εα = (√(ra1² − rb1²) + √(ra2² − rb2²) − a sin α)/(π m cos α)
    a20 = math.radians(20)
    r = [(45e-3, 45e-3 + 3e-3), (90e-3, 90e-3 + 3e-3)]
    g = sum(math.sqrt(ra**2 - (rp * math.cos(a20)) ** 2) for rp, ra in r) - 135e-3 * math.sin(a20)
    assert spur.contact_ratio == pytest.approx(g / (math.pi * 3e-3 * math.cos(a20)), rel=1e-12)


def test_gear_geometry_and_blank_inertia():
    g = Gear(3e-3, 31, 0.03, helix_angle_deg=20.0, bore_diameter=0.03)
    d = 31 * 3e-3 / math.cos(math.radians(20))
    at = math.atan(math.tan(math.radians(20)) / math.cos(math.radians(20)))
    assert g.reference_diameter == pytest.approx(d)
    assert g.base_radius == pytest.approx(d * math.cos(at) / 2)
    assert g.tip_diameter - g.root_diameter == pytest.approx(2.25 * 2 * 3e-3)
    dm = d + (1.0 - 1.25) * 3e-3  # (da + df)/2
    mass = 7850 * math.pi / 4 * (dm**2 - 0.03**2) * 0.03
    m, ip, idia = g.inertia
    assert m == pytest.approx(mass)
    assert ip == pytest.approx(mass * (dm**2 + 0.03**2) / 8)
    assert idia == pytest.approx(mass * ((dm**2 + 0.03**2) / 16 + 0.03**2 / 12))
    disk = g.disk("g", "s", 0.1)
    assert (disk.thickness, disk.com_offset, disk.radius) == (0.03, 0.015, g.base_radius)
    assert g.disk("g", "s", 0.1, thickness=0.0).thickness == 0.0  # a point disk keeps its inertia


def test_helical_mesh_part():
    g1, g2 = Gear(3e-3, 25, 0.04, helix_angle_deg=20), Gear(3e-3, 75, 0.04, helix_angle_deg=20)
    s = mesh_stiffness(g1, g2)
    mesh = gear_mesh("mesh", "a", "b", g1, g2)
    bb = math.atan(math.tan(math.radians(20)) * math.cos(g1.transverse_pressure_angle))
    assert mesh.helix_angle_deg == pytest.approx(math.degrees(bb))
    # the model's δ carries cos βb of the transverse motion: k_n·cos²βb is the transverse stiffness
    assert mesh.stiffness * math.cos(bb) ** 2 == pytest.approx(s.transverse_stiffness)
    assert mesh.tilt_stiffness == pytest.approx(mesh.stiffness * 0.04**2 / 12)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Gear(3e-3, 4, 0.03), "teeth"),
        (lambda: Gear(3e-3, 31, -0.03), "face_width"),
        (lambda: Gear(-3e-3, 31, 0.03), "module"),
        (lambda: Gear(3e-3, 31, 0.03, bore_diameter=0.09), "bore_diameter"),
        (lambda: Gear(3e-3, 31, 0.03, pressure_angle_deg=50), "pressure_angle_deg"),
        (lambda: Pulley(0.1, 0.02, bore_diameter=0.1), "bore_diameter"),
        (lambda: mesh_stiffness(Gear(3e-3, 31, 0.03), Gear(2e-3, 31, 0.03)), "module"),
        (lambda: mesh_stiffness(Gear(3e-3, 31, 0.03), Gear(3e-3, 40, 0.03), center_distance=0.2), "contact_ratio"),
        (lambda: mesh_stiffness(Gear(3e-3, 31, 0.03, profile_shift=1.5), Gear(3e-3, 40, 0.03, profile_shift=1.0)), "profile_shift"),
        (lambda: belt_free_length(0.1, 0.06, 0.05, crossed=True), "center_distance"),
    ],
)
def test_bad_geometry_is_an_input_error(make, field):
    with pytest.raises(InputError) as e:
        make()
    assert field in e.value.field


def test_belt_span_stiffness():
    assert belt_free_length(0.5, 0.1, 0.05) == pytest.approx(math.sqrt(0.25 - 0.05**2))
    assert belt_free_length(0.5, 0.1, 0.05, crossed=True) == pytest.approx(math.sqrt(0.25 - 0.15**2))
    assert belt_span_stiffness(1e5, 0.4) == pytest.approx(2.5e5)
    p = Pulley(0.2, 0.03, 0.04, 2700)
    m = 2700 * math.pi / 4 * (0.2**2 - 0.04**2) * 0.03
    assert p.inertia[0] == pytest.approx(m)
    assert p.disk("p", "s", 0.1).radius == 0.1


GEAR_TOML = """
name = "geo"
[[shafts]]
name = "s1"
length = "400 mm"
diameter = "40 mm"
youngs_modulus = "206 GPa"
shear_modulus = "79 GPa"
density = "7850 kg/m^3"
left_bearing = "rigid"
right_bearing = "pinned"
[[shafts]]
name = "s2"
length = "400 mm"
diameter = "50 mm"
youngs_modulus = "206 GPa"
shear_modulus = "79 GPa"
density = "7850 kg/m^3"
[[disks]]
name = "pinion"
shaft = "s1"
position = "185 mm"
kind = "gear"
module = "3 mm"
teeth = 31
face_width = "30 mm"
pressure_angle = "20 deg"
helix_angle = "15 deg"
bore = "40 mm"
material = "steel"
[[disks]]
name = "wheel"
shaft = "s2"
position = "185 mm"
kind = "gear"
module = "3 mm"
teeth = 62
face_width = "30 mm"
helix_angle = "15 deg"
bore = "50 mm"
[[meshes]]
disk_1 = "pinion"
disk_2 = "wheel"
"""


def test_toml_gears_by_geometry_match_the_api():
    sf = parse_system_file(GEAR_TOML, "geo.toml")
    g1 = Gear(3e-3, 31, 0.03, helix_angle_deg=15, bore_diameter=0.04)
    g2 = Gear(3e-3, 62, 0.03, helix_angle_deg=15, bore_diameter=0.05)
    mesh = sf.system.couplings[0]
    ref = gear_mesh("mesh", "pinion", "wheel", g1, g2)
    assert (mesh.stiffness, mesh.helix_angle_deg, mesh.tilt_stiffness) == pytest.approx((ref.stiffness, ref.helix_angle_deg, ref.tilt_stiffness))
    assert sf.system.disk("pinion").mass == pytest.approx(g1.inertia[0])
    assert sf.system.disk("wheel").radius == pytest.approx(g2.base_radius)
    assert sf.system.shafts[0].right_bearing.kind == "pinned"
    f = dd.Drive(sf.system).modes(8).frequencies_hz
    assert f[0] == 0.0 and 50 < f[1] < 5000  # a steel drive: tens of Hz to kHz


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('teeth = 31', 'teeth = 4'), "disks[1].teeth: must be within [5, 100000]"),
        (('bore = "40 mm"', 'bore = "95 mm"'), "disks[1].bore: must be < the root diameter"),
        (('face_width = "30 mm"\npressure', 'face_width = "-30 mm"\npressure'), "disks[1].face_width: must be > 0"),
        (('material = "steel"', 'mass = 3'), "disks[1].mass: must be absent with kind = 'gear'"),
        (('disk_2 = "wheel"', 'disk_2 = "wheel"\nhelix_angle_deg = 10'), "meshes[1].helix_angle_deg: must be absent"),
        (('disk_2 = "wheel"', 'disk_2 = "wheel"\ncenter_distance = "200 mm"'), "meshes[1].contact_ratio: must be >= 1"),
    ],
)
def test_toml_bad_geometry_messages(edit, message):
    with pytest.raises(InputError) as e:
        parse_system_file(GEAR_TOML.replace(*edit), "geo.toml")
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_toml_belt_from_axial_rigidity_and_tangent_geometry():
    text = """
[[shafts]]
name = "a"
length = "300 mm"
diameter = "30 mm"
youngs_modulus = "206 GPa"
shear_modulus = "79 GPa"
density = "7850 kg/m^3"
right_bearing = "free"
[[shafts]]
name = "b"
length = "300 mm"
diameter = "30 mm"
youngs_modulus = "206 GPa"
shear_modulus = "79 GPa"
density = "7850 kg/m^3"
right_bearing = "free"
[[disks]]
shaft = "a"
name = "p1"
position = "tip"
kind = "pulley"
diameter = "120 mm"
width = "25 mm"
material = "aluminium"
[[disks]]
shaft = "b"
name = "p2"
position = "tip"
kind = "disk"
outer_diameter = "200 mm"
inner_diameter = "30 mm"
width = "25 mm"
[[belts]]
disk_1 = "p1"
disk_2 = "p2"
axial_rigidity = "120 kN"
center_distance = "400 mm"
counter_rotating = false
"""
    s = parse_system_file(text).system
    free = math.sqrt(0.4**2 - (0.06 - 0.1) ** 2)
    assert s.couplings[0].stiffness == pytest.approx(120e3 / free)
    assert s.disk("p1").mass == pytest.approx(2700 * math.pi / 4 * 0.12**2 * 0.025)
    with pytest.raises(InputError, match="belts\\[1\\].stiffness: must be absent"):
        parse_system_file(text.replace('axial_rigidity = "120 kN"', 'axial_rigidity = "120 kN"\nstiffness = 1e6'))


# --------------------------------------------------------------------------------------------
# pinned bearings and point disks against closed forms
# --------------------------------------------------------------------------------------------
E, G, RHO, D, L = 206e9, 79e9, 7850.0, 0.04, 1.0
EI, MA = E * math.pi * D**4 / 64, RHO * math.pi * D**2 / 4


def _hz(beta_l: float, length: float = L) -> float:
    return (beta_l / length) ** 2 / (2 * math.pi) * math.sqrt(EI / MA)


def _bending(freqs, count):
    """Bending frequencies appear in pairs (two planes); drop the rigid rotation and torsion (G·J)."""
    f = np.asarray(freqs)
    pairs = [x for i, x in enumerate(f[:-1]) if x > 0 and math.isclose(x, f[i + 1], rel_tol=1e-9)]
    return np.array(pairs[:count])


def _shaft(left, right, theory="euler-bernoulli"):
    return Shaft.circular("s", L, D, E, G, RHO, left_bearing=dd.Bearing(left), right_bearing=dd.Bearing(right), theory=theory)


@pytest.mark.parametrize("family", ["energy", "l2"])
def test_pinned_pinned_shaft_is_exact(family):
    drive = dd.Drive(DriveSystem("pp", (_shaft("pinned", "pinned"),), ()), basis=dd.BasisSizes(family=family))
    got = _bending(drive.modes(14).frequencies_hz, 5)
    want = [_hz(n * math.pi) for n in range(1, 6)]
    np.testing.assert_allclose(got, want, rtol=1e-8)


def test_clamped_pinned_shaft():
    got = _bending(dd.Drive(DriveSystem("cp", (_shaft("rigid", "pinned"),), ())).modes(10).frequencies_hz, 4)
    # roots of tan βL = tanh βL
    roots = [brentq(lambda x: math.tan(x) - math.tanh(x), (n + 0.25) * math.pi - 0.3, (n + 0.25) * math.pi + 0.3) for n in range(1, 5)]
    np.testing.assert_allclose(got, [_hz(r) for r in roots], rtol=1e-8)
    got_pc = _bending(dd.Drive(DriveSystem("pc", (_shaft("pinned", "rigid"),), ())).modes(10).frequencies_hz, 4)
    np.testing.assert_allclose(got_pc, got, rtol=1e-9)


def test_point_disk_on_pinned_shaft_matches_the_frequency_equation():
    """A point mass M at mid-span of a simply supported beam.

    Symmetric modes: each half w = A sin βx + B sinh βx, w'(L/2) = 0 and −2EI w'''(L/2) = Mω² w(L/2).
    Antisymmetric modes (a node at the mass, negligible disk tilt inertia) are those of the
    pinned-pinned beam of length L/2.
    """
    mass = 5.0
    disk = Disk("m", "s", L / 2, 0.0, 0.0, mass, 1e-3, 1e-12, 1e-12, 0.05)
    got = _bending(dd.Drive(DriveSystem("pm", (_shaft("pinned", "pinned"),), (disk,))).modes(16).frequencies_hz, 5)
    a = L / 2

    def det(b):
        w2m = mass * b**4 * EI / MA
        m = [[math.cos(b * a), math.cosh(b * a)],
             [2 * EI * b**3 * math.cos(b * a) - w2m * math.sin(b * a), -2 * EI * b**3 * math.cosh(b * a) - w2m * math.sinh(b * a)]]  # fmt: skip
        return np.linalg.det(m) / math.cosh(b * a)

    grid = np.linspace(0.1, 30, 8000)
    vals = [det(b) for b in grid]
    sym = [_hz(brentq(det, grid[i], grid[i + 1]) * L) for i in range(len(grid) - 1) if np.sign(vals[i]) != np.sign(vals[i + 1])]
    anti = [_hz(2 * math.pi * k) for k in (1, 2)]
    want = sorted(sym + anti)[:5]
    np.testing.assert_allclose(got, want, rtol=1e-7)


def test_pinned_timoshenko_shaft():
    """Simply supported Timoshenko beam: sin(nπx/L) exactly, ω the lower root of the 2×2 determinant."""
    shaft = _shaft("pinned", "pinned", "timoshenko")
    drive = dd.Drive(DriveSystem("pt", (shaft,), ()))
    got = _bending(drive.modes(12).frequencies_hz, 3)
    kga, ri = shaft.shear_rigidity, shaft.rotary_inertia_per_length
    want = []
    for n in range(1, 4):
        k = n * math.pi / L
        # [κGA k² − ρA ω², κGA k; κGA k, EI k² + κGA − ρI ω²] singular: a quadratic in ω²
        a2, a1, a0 = MA * ri, -(MA * (EI * k**2 + kga) + ri * kga * k**2), kga * k**2 * (EI * k**2 + kga) - (kga * k) ** 2
        want.append(math.sqrt((-a1 - math.sqrt(a1**2 - 4 * a2 * a0)) / (2 * a2)) / (2 * math.pi))
    np.testing.assert_allclose(got, want, rtol=1e-7)


def test_pinned_free_shaft_is_refused():
    with pytest.raises(InputError, match="pinned-free"):
        Shaft.circular("s", L, D, E, G, RHO, left_bearing=dd.Bearing("pinned"), clamped_right=False)
    with pytest.raises(InputError, match="0 for a pinned bearing"):
        dd.Bearing("pinned", stiffness_coupled=1e6)


# --------------------------------------------------------------------------------------------
# drivedyn init: realistic steel drives from the geometry inputs
# --------------------------------------------------------------------------------------------
def _cli(*args: str):
    import json

    from click.testing import CliRunner

    from drivedyn.cli import main

    r = CliRunner().invoke(main, list(args))
    assert r.exit_code == 0, r.output
    return json.loads(r.output) if "--json" in args else r.output


@pytest.mark.parametrize(("kind", "source"), [("spur", "ISO 14635-1"), ("helical", "ISO/TR 6336-30"), ("belt", "SYNCHROFLEX")])
def test_init_templates_are_realistic_steel_drives(tmp_path, kind, source):
    text = _cli("init", kind)
    assert source in text and "kind = " in text and "50 kPa" not in text
    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    assert "OK" in _cli("check", str(path))
    hz = [m["frequency_hz"] for m in _cli("modes", str(path), "--count", "10", "--json")["modes"]]
    assert hz[0] == 0.0  # the drive's rigid rotation
    assert 50.0 < hz[1] < 3000.0 and hz[-1] < 20000.0, hz  # tens of Hz to kHz
    doc = _cli("campbell", str(path), "--rpm", "0:3000:3", "--count", "6", "--json")
    assert doc  # runs through the Campbell engine
    # --dissertation keeps the dissertation's data
    assert "Chowdhury" in _cli("init", "--dissertation", kind)


def test_helical_template_mesh_is_the_tr_example():
    sf = parse_system_file(_cli("init", "helical"), "helical.toml")
    g1, g2 = _tr_pair()
    ref = gear_mesh("mesh", "pinion", "wheel", g1, g2, center_distance=0.5)
    assert sf.system.couplings[0].stiffness == pytest.approx(ref.stiffness, rel=1e-12)
    s = mesh_stiffness(g1, g2, center_distance=0.5)
    assert (round(s.single, 2), round(s.mesh_alpha, 2)) == (12.37, 17.47)  # as the template's comment says


def test_check_prints_what_the_geometry_gave(tmp_path):
    path = tmp_path / "helical.toml"
    path.write_text(_cli("init", "helical"))
    out = _cli("check", str(path))
    assert "c' = 12.37, c_gamma_alpha = 17.47 N/(mm um)" in out and "a_w = 500 mm" in out
    assert "disks[2] wheel: gear z = 103" in out


def test_point_disk_in_a_file():
    text = GEAR_TOML.replace('position = "185 mm"\nkind = "gear"\nmodule = "3 mm"\nteeth = 31',
                             'position = "185 mm"\nthickness = 0\nkind = "gear"\nmodule = "3 mm"\nteeth = 31')  # fmt: skip
    s = parse_system_file(text).system
    assert s.disk("pinion").thickness == 0.0 and s.disk("pinion").com_offset == 0.0
    thick = parse_system_file(GEAR_TOML).system
    assert s.disk("pinion").mass == thick.disk("pinion").mass  # the inertia is kept, only the span changes
    assert dd.Drive(s).modes(6).frequencies_hz[1] > 0


@pytest.mark.parametrize(
    ("left", "right"),
    [("pin", "pin"), ("pin", "free"), ("free", "pin"), ("pin", "clamp"), ("clamp", "pin")],
)
@pytest.mark.parametrize("family", ["energy", "l2"])
def test_pinned_bases_satisfy_their_conditions(left, right, family):
    from drivedyn.basis import SegmentBasis

    b = SegmentBasis(0.3, 0.7, 12, left == "clamp", right == "clamp", 2, family, pin_left=left == "pin", pin_right=right == "pin")
    grid = np.linspace(0.3, 1.0, 101)
    scale = [np.abs(b.values(grid, d)).max() for d in (0, 1)]  # round-off relative to the functions' size
    for x, end in ((0.3, left), (1.0, right)):
        if end != "free":
            assert np.abs(b.at(x)).max() < 1e-13 * scale[0]
        if end == "clamp":
            assert np.abs(b.at(x, 1)).max() < 1e-13 * scale[1]
        if end == "pin":
            assert np.abs(b.at(x, 1)).max() > 1e-3  # the slope stays free
    if family == "energy":
        g2 = b.gram(2)
        elastic = np.abs(np.diag(g2)) > 1e-12
        np.testing.assert_allclose(g2[np.ix_(elastic, elastic)], np.eye(elastic.sum()), atol=1e-12)
    else:
        np.testing.assert_allclose(b.gram(0), np.eye(12), atol=1e-11)


def test_pinned_frequencies_never_rise_with_the_basis():
    """Assumed modes are Rayleigh–Ritz upper bounds: a larger (nested) basis never raises a frequency."""
    disk = Disk("m", "s", 0.37, 0.0, 0.0, 5.0, 1e-3, 2e-3, 2e-3, 0.05)
    system = DriveSystem("pm", (_shaft("pinned", "rigid"),), (disk,))
    prev = None
    for n in (4, 6, 8, 12, 16):
        f = np.asarray(dd.Drive(system, basis=dd.BasisSizes(bending=n, torsion=6)).modes(8).frequencies_hz)
        if prev is not None:
            assert np.all(f <= prev * (1 + 1e-12))
        prev = f


def test_api_takes_quantity_strings():
    a = Gear("3 mm", 31, "30 mm", "20 deg", "15 deg", bore_diameter="40 mm", youngs_modulus="206 GPa")
    assert a == Gear(3e-3, 31, 0.03, 20.0, 15.0, bore_diameter=0.04)
    b = Gear("3 mm", 62, "30 mm", helix_angle_deg="15 deg")
    s = mesh_stiffness(a, b, line_load="60 N/mm", center_distance="141.3 mm")
    assert s == mesh_stiffness(a, b, line_load=60e3, center_distance=0.1413)
    assert belt_span_stiffness("4 MN", "625 mm") == pytest.approx(6.4e6)
    assert Pulley("79.58 mm", "110 mm").diameter == pytest.approx(0.07958)
    with pytest.raises(InputError, match="disks.gear.face_width"):
        Gear("3 mm", 31, "30 kg")


def test_cli_refuses_a_pinned_free_shaft_in_one_line(tmp_path):
    from click.testing import CliRunner

    from drivedyn.cli import main

    path = tmp_path / "pf.toml"
    path.write_text(_cli("init", "spur").replace('right_bearing = "pinned"', 'right_bearing = "free"', 1))
    r = CliRunner().invoke(main, ["check", str(path)])
    assert r.exit_code == 2
    assert r.output.strip().count("\n") == 0 and "shafts[1].left_bearing: must be 'rigid' or 'flexible'" in r.output
