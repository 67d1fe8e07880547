"""A flexible gear body in a drive: the annular plate coupled to the shaft and the mesh.

Checks that need no second model of the coupled drive: in a spur drive the plate families with
0, 2 and 3 nodal diameters do not couple to the shaft (no inertia coupling, no axial mesh force), so
they sit exactly at the Bessel frequencies at rest and at ω₀ ± nΩ when spinning (fixed frame); the
stiff-plate limit is the rigid-disk drive, approached like 1/E; the rigid parts of the plate's
kinematics agree with the mesh's and the disk's own (contact point, gyroscopic sign).
"""

from __future__ import annotations

import itertools
import math
from functools import cache

import numpy as np
import pytest

import drivedyn as dd
from drivedyn.assemble import Discretization, coupling_rows
from drivedyn.config import parse_system_file
from drivedyn.errors import InputError
from drivedyn.model import AnnularPlate
from drivedyn.plate import PlateCoordinates, contact_angles
from drivedyn.templates import template


@cache
def rigid_system(kind: str):
    return parse_system_file(template(kind)).system


def with_plates(kind: str, scale: float = 1.0, size: int = 16, thickness: float = 0.014):
    system = rigid_system(kind)
    bore = 0.02 if kind == "spur" else 0.06
    plates = tuple(AnnularPlate(d.name, bore, 0.95 * d.radius, thickness, 206e9 * scale, 0.3, 7850.0, 3, size) for d in system.disks)
    return system.with_(plates=plates)


def nearest(values, targets):
    values = np.asarray(values)
    return np.array([values[np.argmin(np.abs(values - t))] for t in targets])


@pytest.mark.parametrize("n", [0, 2, 3])
def test_spur_plate_families_uncoupled_are_exact_bessel(n):
    system = with_plates("spur", size=20)
    f = dd.Drive(system).modes(60).frequencies_hz
    for p in system.plates:
        exact = p.exact_frequencies_hz(n, 1)
        if exact[0] < f[-1]:
            np.testing.assert_allclose(nearest(f, exact), exact, rtol=1e-6)


def test_spinning_plate_splits_into_travelling_waves():
    """Fixed frame: the n-diameter pair of a spinning plate at ω₀ − nΩ and ω₀ + nΩ."""
    system = with_plates("spur")
    drive = dd.Drive(system)
    rpm = 3000.0
    f = drive.modes(40, rpm=rpm).frequencies_hz
    wheel = system.plates[1]
    spin = rpm / 60 * abs(drive.speed_ratios[1])
    for n in (2, 3):
        f0 = wheel.exact_frequencies_hz(n, 1)[0]
        targets = np.array([f0 - n * spin, f0 + n * spin])
        np.testing.assert_allclose(nearest(f, targets), targets, rtol=1e-8)


@pytest.mark.parametrize("kind", ["spur", "helical"])
def test_stiff_plate_limit_is_the_rigid_disk_drive(kind):
    f0 = dd.Drive(rigid_system(kind)).modes(14).frequencies_hz[1:]
    err = [np.max(np.abs(dd.Drive(with_plates(kind, scale)).modes(14).frequencies_hz[1:] / f0 - 1)) for scale in (1e4, 1e6)]
    assert err[1] < 1e-4, err
    assert 0.5e-2 < err[1] / err[0] < 2e-2, err  # the plate's inertia coupling falls like 1/E


def test_flexible_plates_lower_the_coupled_modes():
    """Rayleigh: freeing coordinates (the plate deflection) can only lower every frequency."""
    f0 = dd.Drive(rigid_system("helical")).modes(10).frequencies_hz[1:]
    f = dd.Drive(with_plates("helical")).modes(10).frequencies_hz[1:]
    assert np.all(f <= f0 * (1 + 1e-10))
    assert f[0] < 0.5 * f0[0]  # the thin (14 mm) web of a 0.4 m wheel is far softer than its shafts


def test_plate_kinematics_agree_with_the_mesh_and_the_disk():
    system = with_plates("helical")
    disc = Discretization(system)
    mesh = system.couplings[0]
    b = mesh.helix_angle
    d1, d2 = (system.disk(mesh.disk_1), system.disk(mesh.disk_2))
    L = disc.scales.length
    rng = np.random.default_rng(1)
    q = rng.standard_normal(disc.n)
    phi1, phi2 = contact_angles(mesh.line_angle_deg)
    axial = []
    for d, phi in ((d1, phi1), (d2, phi2)):
        r, R = disc.disk_rows(d), d.radius / L
        pc = disc.plates_of(d.name)[0]
        rigid = -R * (math.cos(phi) * r["psi"] + math.sin(phi) * r["gamma"])  # X = −(yψ + zγ) at the contact
        axial.append((rigid + pc.rim_rows(disc.n, R, phi)) @ q)
    rigid_disc = Discretization(rigid_system("helical"))
    n0 = rigid_disc.n
    assert np.all([pc.slices[k].start >= n0 for pc in disc.plates for k in pc.slices])  # plate coordinates follow the shafts'
    rigid_rows = coupling_rows(rigid_disc, mesh.name)["delta"]
    # the tangential part: the same mesh with β = 0
    spur = Discretization(rigid_system("helical").with_(couplings=(dd.GearMesh(mesh.name, mesh.disk_1, mesh.disk_2, mesh.stiffness),)))
    tangential = coupling_rows(spur, mesh.name)["delta"] @ q[:n0]
    delta = coupling_rows(disc, mesh.name)["delta"] @ q
    np.testing.assert_allclose(delta, math.sin(b) * (axial[0] - axial[1]) + math.cos(b) * tangential, rtol=1e-12)
    # the rigid parts alone are the rigid-disk mesh: the contact points are where the mesh has them
    rigid_axial = [a - disc.plates_of(d.name)[0].rim_rows(disc.n, d.radius / L, phi) @ q for a, d, phi in zip(axial, (d1, d2), (phi1, phi2), strict=True)]
    np.testing.assert_allclose(rigid_rows @ q[:n0], math.sin(b) * (rigid_axial[0] - rigid_axial[1]) + math.cos(b) * tangential, rtol=1e-12)


def test_plate_rigid_tilt_gyroscopics_have_the_disk_sign():
    """The hub's rigid part of ½ρh∫(DX/Dt)² gives Ω·Id·(ψ̇γ − γ̇ψ), the disk's ½·Ip·Ω·(ψ̇γ − γ̇ψ)
    with Ip = 2·Id: the sense of spin in the plate's φ is the disk's."""
    p = AnnularPlate("g", 0.02, 0.1, 0.01, 2e11, 0.3, 7850.0, 2, 6)
    pc = PlateCoordinates(p, 0, 1.0, 2)
    psi, gamma = np.eye(pc.stop)[0], np.eye(pc.stop)[1]
    w, _, _, rigid, rigid_phi = pc.kinetic_rows(pc.stop, psi, gamma)
    cross = (rigid * (p.mass_per_area * w)[:, None]).T @ rigid_phi
    inertia = p.mass_per_area * math.pi * (p.outer_radius**4 - p.inner_radius**4) / 4
    np.testing.assert_allclose((cross - cross.T)[:2, :2], 2 * inertia * np.array([[0, 1], [-1, 0]]), rtol=1e-12)


def test_matrices_definite_and_categories_named_plate():
    drive = dd.Drive(with_plates("helical"), speed="1500 rpm")
    M, K = drive.M, drive.K
    np.testing.assert_allclose(M, M.T, atol=1e-13 * np.abs(M).max())
    np.linalg.cholesky(M)
    np.linalg.cholesky(K)
    modes = drive.modes(12)
    assert {"plate_pinion", "plate_wheel"} <= set(modes.categories)
    frac = modes.energy_fractions()
    assert max(frac["plate_wheel"]) > 0.9  # the wheel's web has modes of its own


def test_drive_plate_basis_converges():
    """The coupled drive on nested radial bases: frequencies fall (Rayleigh–Ritz) and settle."""
    f = [dd.Drive(with_plates("helical", size=s)).modes(10).frequencies_hz[1:] for s in (6, 9, 12, 16)]
    steps = [np.max(np.abs(b / a - 1)) for a, b in itertools.pairwise(f)]
    assert all(np.all(b <= a * (1 + 1e-10)) for a, b in itertools.pairwise(f))
    assert steps[-1] < 1e-6 and steps[-1] < steps[0] / 100, steps


def test_plate_inputs_checked_against_the_disk():
    system = rigid_system("spur")
    d = system.disks[0]
    with pytest.raises(InputError, match="plates.pinion.thickness"):
        system.with_(plates=(AnnularPlate("pinion", 0.005, d.radius, 0.2, 206e9, 0.3, 7850.0),))
    with pytest.raises(InputError, match="plates.nope.disk"):
        system.with_(plates=(AnnularPlate("nope", 0.01, 0.02, 0.01, 206e9, 0.3, 7850.0),))
    with pytest.raises(InputError, match="plates.pinion.inner_radius"):
        system.with_(plates=(AnnularPlate("pinion", 0.9 * d.radius * 1.2, 1.3 * d.radius, 0.001, 206e9, 0.3, 7850.0),))
    with pytest.raises(InputError, match="plates.pinion"):
        dd.Drive(with_plates("spur"), formulation="dissertation")


PLATE_TABLE = """
[[plates]]
disk = "wheel"
inner_radius = "20 mm"
outer_radius = "48 mm"
thickness = "14 mm"
youngs_modulus = "206 GPa"
density = "7850 kg/m^3"
"""


def test_plates_in_system_files_round_trip():
    from drivedyn.config import system_toml

    system = parse_system_file(template("spur") + PLATE_TABLE).system
    (p,) = system.plates
    assert (p.disk, p.inner_radius, p.thickness, p.poisson_ratio, p.nodal_diameters) == ("wheel", 0.02, 0.014, 0.3, 3)
    assert parse_system_file(system_toml(system)).system == system


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('thickness = "-14 mm"', "plates[1].thickness: must be > 0"),
        ('disk = "nope"', "plates[1].disk: must be one of ['pinion', 'wheel']"),
        ("radial_size = 1", "plates[1].radial_size: must be within [2, 40]"),
        ('inner_radius = "60 mm"', "plates[1].inner_radius: must be < outer_radius"),
        ('thickness = "1 m"', "plates[1].thickness: must be such that the plate's"),
        ("colour = 3", "plates[1].colour: unknown key"),
    ],
)
def test_bad_plate_tables_name_the_key(line, message):
    key = line.split(" =")[0]
    lines = [ln for ln in PLATE_TABLE.splitlines() if not ln.startswith(key + " =")]
    with pytest.raises(InputError) as e:
        parse_system_file(template("spur") + "\n".join([*lines, line]) + "\n")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_plate_gear_template_and_its_documented_modes():
    """`drivedyn init plate-gear` loads, runs, and docs/flexible-bodies.md shows what `modes` prints."""
    import re
    from pathlib import Path

    from click.testing import CliRunner

    from drivedyn.cli import main

    runner = CliRunner()
    text = runner.invoke(main, ["init", "plate-gear"]).output
    sf = parse_system_file(text)
    (plate,) = sf.system.plates
    assert plate.disk == "wheel" and plate.outer_radius == pytest.approx(0.14625)  # the wheel's root circle
    geo_root = 0.5 * (3e-3 * 100 - 2 * 3e-3 * 1.25)
    assert plate.outer_radius == pytest.approx(geo_root)
    doc = (Path(__file__).parents[1] / "docs" / "flexible-bodies.md").read_text()
    shown = re.search(r"```\n(mode +f \[Hz\].*?)```", doc, re.DOTALL).group(1).splitlines()
    with runner.isolated_filesystem():
        Path("plate-gear.toml").write_text(text)
        out = runner.invoke(main, ["modes", "plate-gear.toml", "--count", "12"]).output
    squash = {" ".join(ln.split()) for ln in out.splitlines()}
    for line in shown:
        assert " ".join(line.split()) in squash, line
    # the doc's 0-diameter mode is the Bessel frequency of the plate alone (spur, no axial field)
    drive = dd.Drive(sf)
    f = drive.modes(12).frequencies_hz
    assert abs(f[6] / plate.exact_frequencies_hz(0, 1)[0] - 1) < 1e-6


def test_init_plate_gear_has_no_dissertation_form():
    from click.testing import CliRunner

    from drivedyn.cli import main

    r = CliRunner().invoke(main, ["init", "plate-gear", "--dissertation"])
    assert r.exit_code == 2 and "--dissertation" in r.output and "Traceback" not in r.output


def test_stiff_shaft_holds_the_hub_and_the_one_diameter_family_becomes_bessel():
    """The 1-diameter family couples to the shaft's tilt only: as the shafts stiffen the hub is held
    and the pair tends to the clamped plate's Bessel frequency, like 1/EI."""
    import dataclasses

    system = parse_system_file(template("plate-gear")).system
    (plate,) = system.plates
    exact = plate.exact_frequencies_hz(1, 1)[0]
    errs = []
    for scale in (1e2, 1e4):
        shafts = tuple(dataclasses.replace(s, bending_rigidity_coupled=s.bending_rigidity_coupled * scale,
                                           bending_rigidity_uncoupled=s.bending_rigidity_uncoupled * scale) for s in system.shafts)  # fmt: skip
        f = dd.Drive(system.with_(shafts=shafts)).modes(16).frequencies_hz
        pair = f[np.argsort(np.abs(f - exact))[:2]]
        errs.append(np.max(np.abs(pair / exact - 1)))
    assert errs[1] < 1e-4 and 0.5e-2 < errs[1] / errs[0] < 2e-2, errs
