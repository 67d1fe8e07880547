"""Fault tests of the numerics: inputs that used to give silently wrong numbers, nameless
messages or unbounded work.  Every expected value comes from a closed form, an independent
solve or a property (monotonicity, limits), never from the code under test."""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path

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
    """`drivedyn init spur` (pinned bearings, imposed exactly by the bases) with the bearings
    turned into springs: frequencies rise with the stiffness and reach the pinned ones."""
    import json

    code, text = run_cli(["init", "spur"])
    assert code == 0 and '= "pinned"' in text
    freqs = {}
    for k in ("1e9", "1e13", "1e16", "1e18", "pinned"):
        body = text if k == "pinned" else text.replace('= "pinned"', f'= {{ stiffness = "{k} N/m" }}')
        (tmp_path / "d.toml").write_text(body)
        code, out = run_cli(["modes", str(tmp_path / "d.toml"), "--count", "8", "--json"])
        assert code == 0, out
        freqs[k] = np.array([m["frequency_hz"] for m in json.loads(out)["modes"]])
    f = np.array(list(freqs.values()))
    assert np.all(np.diff(f, axis=0) >= -1e-9 * f[-1])
    np.testing.assert_allclose(freqs["1e18"], freqs["pinned"], rtol=1e-9)


# -- one speed guard for every command ---------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["modes", "spur", "--omega", "1e30"], "--omega"),
        (["modes", "spur", "--rpm", "1e12"], "--rpm"),
        (["campbell", "helical-ch3", "--speeds", "0:1e30:3"], "--speeds"),
        (["study", "spur", "--omega", "1e30", "--param", "km", "--values", "1:100:3", "--out", "S.nc"], "--omega"),
        (["study", "spur", "--param", "speed", "--values", "0:1e20:3", "--out", "S.nc"], "--values (speed)"),
        (["response", "spur", "--frequencies", "0:10:5", "--damping", "0.02", "--omega", "1e9"], "--omega"),
        (["runup", "spur", "--rpm", "100:1e20:3", "--orders", "1"], "--rpm"),
        (["campbell", "spur", "--rpm", "0:1e12:3"], "--rpm"),
        (["modes", "spur", "--speed", "1e12 rpm"], "--speed"),
        # these three printed numbers for 1e12 rpm (exit 0) before they shared the guard
        (["unbalance", "spur", "--disk", "gear1", "--amount", "50 g mm", "--speeds", "0:1e12:5 rpm"], "speeds"),
        (["stability", "spur", "--teeth", "20", "--speeds", "100:1e12:5 rpm", "--variation", "0.1", "--damping", "0.02"], "--speeds"),
        (["report", "spur", "--out", "rep", "--campbell-rpm", "0:1e12:5"], "--campbell-rpm"),
    ],
)
def test_one_speed_guard_names_the_option(args, field, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out = run_cli(args)
    assert code == 2
    assert f"error: {field}: must be <= 1e+06" in out and "Traceback" not in out
    assert not (tmp_path / "S.nc").exists()


def test_speed_guard_in_the_api():
    drive = dd.Drive(dd.spur_pair_ch2(), dd.BasisSizes(6, 4))
    for call in (lambda: drive.modes(5, 1e7), lambda: dd.campbell(drive, [0.0, 1e30]),
                 lambda: drive.response(dd.STE(), [1.0], speed=1e9)):  # fmt: skip
        with pytest.raises(dd.InputError, match="speed"):
            call()


# -- messages that name the field --------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["modes", "spur", "--set", "K8=1:2:3"], "--set K8"),
        (["study", "spur", "--param", "km", "--values", "1:100:3", "--set", "K8=1:2:3", "--out", "S.nc"], "--set K8"),
        (["study", "spur", "--param", "km", "--values", "1:100:3", "--modes", "abc", "--out", "S.nc"], "--modes"),
        (["study", "spur", "--param", "km", "--values", "1:100:3", "--modes", "2", "--excitation-hz", "nan", "--out", "S.nc"],
         "--excitation-hz"),
        (["response", "spur", "--frequencies", "0:10:5", "--damping", "0.02", "--modes", "abc"], "--modes"),
    ],
)
def test_bad_values_are_refused_by_name(args, needle, tmp_path, monkeypatch):
    """`--set K8=1:2:3` used to run with K8 = 1 (study) or 6 (pint's reading of '1:2:3');
    `--excitation-hz nan` used to print a false all-clear."""
    monkeypatch.chdir(tmp_path)
    code, out = run_cli(args)
    assert code == 2 and f"error: {needle}:" in out and len(out.strip().splitlines()) == 1
    assert not (tmp_path / "S.nc").exists()


def test_two_couplings_of_one_name_are_refused():
    system = dd.spur_pair_ch2()
    mesh = system.couplings[0]
    with pytest.raises(dd.InputError, match="couplings: must be uniquely named"):
        system.with_(couplings=(mesh, mesh))


@pytest.mark.parametrize(
    ("edit", "needle"),
    [  # the duplicate was told as a wrong reference ("disks[2].shaft: must be one of ['input', 'input']",
       # "meshes[1].stiffness: missing"); now at the table that repeats the name
        (('name = "output"', 'name = "input"'), "shafts[2].name: must be a name no other shaft has (shafts[1] is also 'input')"),
        (('name = "wheel"', 'name = "pinion"'), "disks[2].name: must be a name no other disk has (disks[1] is also 'pinion')"),
        (('speed = "1500 rpm"', 'speed = "1e12 rpm"'), "d.toml: speed: must be <= 1e+06"),  # the file's speed, in rpm
    ],
)
def test_a_file_names_its_own_faults(edit, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, text = run_cli(["init", "spur"])
    assert code == 0
    (tmp_path / "d.toml").write_text(text.replace(*edit, 1))
    code, out = run_cli(["modes", "d.toml", "--bending", "6", "--torsion", "4", "--count", "4"])
    assert code == 2 and needle in out and len(out.strip().splitlines()) == 1, out


# -- files read: bounded, never a device -------------------------------------------------------
def test_check_refuses_devices_directories_and_huge_files(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("#" * (5 * 1024**2))
    for path, needle in (("/dev/zero", "regular file"), (str(tmp_path), "not a directory"), (str(big), "at most")):
        code, out = run_cli(["check", path])
        assert code == 2 and needle in out, out


def test_deeply_nested_toml_is_one_line(tmp_path):
    for text in ("a = " + "[" * 50_000 + "]" * 50_000, "a = " + "{b = " * 20_000 + "1" + "}" * 20_000):
        (tmp_path / "deep.toml").write_text(text)
        code, out = run_cli(["check", str(tmp_path / "deep.toml")])
        assert code == 2 and "deep.toml: invalid TOML" in out and "Recursion" not in out


# -- sizes and memory estimated before allocating ----------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["study", "spur", "--param", "km", "--values", "1:100:1000000", "--param", "K8", "--values", "1:2:1000000", "--out", "S.nc"],
         "--values: must be small enough for memory"),
        (["study", "spur", "--samples", "1000000000", "--dist", "km=uniform:5%", "--out", "S.nc"], "--samples: must be small enough"),
        (["study", "spur", "--param", "km", "--values", "1:100:1000000", "--count", "200", "--out", "S.nc"], "1e+06 points × 200 modes"),
    ],
)
def test_huge_studies_are_refused_before_allocating(args, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", "2 GiB")
    code, out = run_cli(args)
    assert code == 2 and needle in out, out
    assert not (tmp_path / "S.nc").exists()


def test_many_shafts_are_refused_with_the_memory_they_would_need(monkeypatch):
    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", "2 GiB")
    shafts = tuple(dd.Shaft.circular(f"s{i}", 0.5, 0.04, E, G, RHO) for i in range(20_000))
    with pytest.raises(dd.InputError, match=r"system: must be small enough for memory.*TiB"):
        dd.Drive(dd.DriveSystem("many", shafts, ()))


def test_response_memory_does_not_grow_with_work_arrays(monkeypatch):
    """10⁷ frequencies: refused when the outputs themselves do not fit; blocks otherwise."""
    drive = dd.Drive(dd.spur_pair_ch2(), dd.BasisSizes(6, 4))
    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", "512 MiB")
    with pytest.raises(dd.InputError, match="frequencies: must be small enough for memory"):
        drive.response(dd.STE(), np.linspace(0.0, 10.0, 10_000_000))
    # 20 000 frequencies in blocks equal the direct solve at a few of them
    p = np.linspace(0.5, 40.0, 20_000)
    resp = drive.response(dd.STE(), p, damping=0.0)
    direct = drive.direct_response(dd.STE(), p[[7, 9999, 19_993]])
    np.testing.assert_allclose(resp.outputs["mesh_deflection"][[7, 9999, 19_993]], direct["mesh_deflection"], rtol=1e-6)
    # and spinning (first-order superposition, also in blocks)
    hel = dd.Drive(dd.helical_pair_ch3(), dd.BasisSizes(8, 6))
    p = np.linspace(0.01, 3.0, 10_000)
    resp = hel.response(dd.STE(), p, damping=0.0, speed=0.3)
    direct = hel.direct_response(dd.STE(), p[[5, 4100, 9000]], speed=0.3)
    np.testing.assert_allclose(resp.outputs["mesh_deflection"][[5, 4100, 9000]], direct["mesh_deflection"], rtol=1e-8)


# -- output paths checked before the work ------------------------------------------------------
@pytest.mark.parametrize("kind", ["directory", "missing", "read-only"])
@pytest.mark.parametrize("command", ["response", "campbell", "runup"])
def test_plot_paths_are_checked_before_the_work(kind, command, tmp_path):
    import os

    if kind == "read-only":
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        if os.access(ro, os.W_OK) and os.geteuid() == 0:
            target = "/proc/fig.png"  # root writes through permission bits, not into /proc
        else:
            target = str(ro / "fig.png")
    else:
        target = str(tmp_path) if kind == "directory" else str(tmp_path / "nope" / "fig.png")
    args = {
        "response": ["response", "spur", "--frequencies", "0:10:5", "--damping", "0.02"],
        "campbell": ["campbell", "spur", "--speeds", "0:1:3"],
        "runup": ["runup", "spur", "--rpm", "100:200:3", "--orders", "1"],
    }[command]
    code, out = run_cli([*args, "--plot", target])
    assert code == 2 and "error: --plot: must be" in out and "Traceback" not in out, out


def test_report_and_reproduce_out_dirs_are_checked(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for out_dir in (f, f / "sub"):
        for args in (["report", "spur", "--out", str(out_dir)], ["reproduce", "ch2", "--out", str(out_dir)]):
            code, out = run_cli(args)
            assert code == 2 and "--out" in out and "is a file" in out or "is not a directory" in out, out
            assert len(out.strip().splitlines()) == 1


# -- public API: InputError (field, value, rule) -----------------------------------------------
def _api_cases():
    drive = dd.Drive(dd.spur_pair_ch2(), dd.BasisSizes(6, 4))
    md = drive.modes(6)
    resp = drive.response(dd.STE(), [1.0, 2.0])
    return {
        "energy_fractions(999)": lambda: md.energy_fractions(999),
        "energy_fractions('a')": lambda: md.energy_fractions("a"),
        "field(999, ...)": lambda: md.field(999, 0, "u", [0.1]),
        "field(shaft=9)": lambda: md.field(1, 9, "u", [0.1]),
        "field(fld='q')": lambda: md.field(1, 0, "q", [0.1]),
        "response(frequencies=[])": lambda: drive.response(dd.STE(), []),
        "response(None)": lambda: drive.response(None, [1.0]),
        "response([])": lambda: drive.response([], [1.0]),
        "direct_response([])": lambda: drive.direct_response(dd.STE(), []),
        "amplitude('zz')": lambda: resp.amplitude("zz"),
        "Drive(basis='x')": lambda: dd.Drive(dd.spur_pair_ch2(), "x"),
        "DriveSystem(None)": lambda: dd.DriveSystem("x", None, None),
        "DriveSystem([1])": lambda: dd.DriveSystem("x", [1], []),
        "Scales.of(None)": lambda: dd.Scales.of(None),
        "get_preset(3)": lambda: dd.get_preset(3),
        "load_system(None)": lambda: dd.load_system(None),
        "campbell(None)": lambda: dd.campbell(None, [0.0, 1.0]),
        "runup(None)": lambda: dd.runup(None, [1.0, 2.0], [1.0], dd.STE()),
        "sweep(None)": lambda: dd.sweep(None, "km", [1.0, 2.0]),
        "plot to a missing dir": lambda: md.plot("/nonexistent-dir/x.png"),
        "plot(modes=[999])": lambda: md.plot(modes=[999]),
        "sweep(param=3)": lambda: dd.sweep(dd.spur_pair_ch2, 3, [1.0, 2.0]),
        "Disk(name=None)": lambda: dd.Disk(None, "s", 0.1, 0.01, 0.0, 1, 1, 1, 1, 0.1),
        "GearMesh(disk_1=None)": lambda: dd.GearMesh("m", None, "b", 1.0),
        "Drive('/dev/zero')": lambda: dd.Drive("/dev/zero"),
    }


@pytest.mark.parametrize("name", list(_api_cases()))
def test_public_api_raises_input_error(name):
    with pytest.raises(dd.InputError) as e:
        _api_cases()[name]()
    assert e.value.field and e.value.rule and "\n" not in str(e.value)


# -- singular or unresolvable stiffness: named, never a LinAlgError ----------------------------
def _cantilever_toml(left: str, right: str = '"free"') -> str:
    return f"""
[[shafts]]
name = "a"
length = "0.8 m"
diameter = "45 mm"
youngs_modulus = "200 GPa"
shear_modulus = "80 GPa"
density = "7800 kg/m^3"
left_bearing = {left}
right_bearing = {right}
"""


@pytest.mark.parametrize(
    ("left", "needle"),
    [
        ('{ stiffness = "1e-9 N/m" }', "shafts.a.left_bearing.stiffness_uncoupled: must be within [1e-12"),
        ('{ stiffness = "1e3 N/m" }', "shafts.a: must be supported against rigid motion"),  # swings about it
    ],
)
def test_free_end_on_a_soft_or_tiltless_bearing_is_named(left, needle, tmp_path):
    (tmp_path / "c.toml").write_text(_cantilever_toml(left))
    code, out = run_cli(["modes", str(tmp_path / "c.toml"), "--count", "4"])
    assert code == 2 and needle in out and "LinAlgError" not in out, out


def test_cantilever_on_a_spring_with_tilt_stiffness_solves():
    """The same free end with a tilt spring is supported: its lowest bending mode lies between the
    pinned-free rocking (0) and the clamped-free cantilever, (1.8751)²·sqrt(EI/ρA)/L²."""
    b = dd.Bearing.flexible(1e12, 1e12)
    md = dd.Drive(dd.DriveSystem("c", (dd.Shaft.circular("a", L, D, E, G, RHO, left_bearing=b, clamped_right=False),), ())).modes(3)
    ei, ra = E * math.pi * D**4 / 64, RHO * math.pi * D**2 / 4
    clamped = 1.8751040687119611**2 / L**2 * math.sqrt(ei / ra) / (2 * math.pi)
    assert md.frequencies_hz[1] == pytest.approx(clamped, rel=1e-3) and md.frequencies_hz[1] < clamped


def test_huge_gear_radius_solves_or_names_the_field():
    """`--set R2=1.875e6` used to end in 'LinAlgError: Matrix is not positive definite'."""
    code, out = run_cli(["modes", "spur", "--set", "R2=1.875e6", "--count", "4"])
    assert "LinAlgError" not in out and "Traceback" not in out
    assert code == 0 or (code == 2 and "R2" in out), out


def test_speed_beside_fast_modes_warns_with_the_estimated_error():
    drive = dd.Drive(dd.get_preset("helical-ch3").build(), dd.BasisSizes(8, 6))
    with pytest.warns(dd.errors.AccuracyWarning, match=r"resolved to about .* relative"):
        drive.modes(4, 1e6)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        drive.modes(4, 1e2)


def spur_on_stiff_bearings(k_bearing: float = 1e13, km: float = 47.0) -> dd.DriveSystem:
    """A study builder (module level, picklable): the spur template on four flexible bearings."""
    system = dd.spur_pair_ch2(km=km)
    b = dd.Bearing.flexible(k_bearing)
    return system.with_(shafts=tuple(s.with_(left_bearing=b, right_bearing=b) for s in system.shafts))


def test_batched_study_on_very_stiff_bearings_is_exact():
    """The batched study engine on bearings 5e14 × the shaft scale agrees with the exact Drive."""
    from drivedyn.study.batch import SystemSpec, solve_points

    spec = SystemSpec(preset=None, builder=spur_on_stiff_bearings, nominal_values=(("k_bearing", 1e13), ("km", 47.0)),
                      basis=dd.BasisSizes(10, 6))  # fmt: skip
    res = solve_points(spec, ("km",), np.array([[40.0], [60.0]]), count=8)
    for j, km in enumerate((40.0, 60.0)):
        ref = dd.Drive(spur_on_stiff_bearings(1e13, km), dd.BasisSizes(10, 6)).modes(8).frequencies_dimensionless
        np.testing.assert_allclose(res.frequencies_dimensionless[j], ref, rtol=1e-9, atol=1e-12)
        assert ref[3] == pytest.approx(8.1645, rel=1e-3)


def test_a_file_of_20k_shafts_is_refused_before_its_values_are_read(tmp_path):
    table = '[[shafts]]\nlength = "0.8 m"\ndiameter = "45 mm"\nyoungs_modulus = "200 GPa"\nshear_modulus = "80 GPa"\ndensity = "7800 kg/m^3"\n'
    (tmp_path / "many.toml").write_text(table * 20_000)
    for cmd in ("check", "modes"):
        code, out = run_cli([cmd, str(tmp_path / "many.toml")])
        assert code == 2 and "shafts: must be at most 1000 [[shafts]] tables" in out, out


def test_a_huge_campbell_diagram_is_refused_before_solving(tmp_path, monkeypatch):
    """`campbell --speeds 0:2:100000` kept every mode's coordinates and signature per speed:
    tens of GiB after hours of solving; now the memory is estimated first."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", "2 GiB")
    code, out = run_cli(["campbell", "spur", "--speeds", "0:2:100000"])
    assert code == 2 and "--speeds: must be small enough for memory" in out and "100000 speeds × 20 modes" in out, out
    code, out = run_cli(["campbell", "spur", "--rpm", "0:6000:100000", "--count", "30"])
    assert code == 2 and "--rpm: must be small enough for memory" in out, out
    drive = dd.Drive(dd.spur_pair_ch2(), dd.BasisSizes(6, 4))
    with pytest.raises(dd.InputError, match="speeds: must be small enough for memory"):
        dd.campbell(drive, np.linspace(0.0, 2.0, 10_000_000))


def test_campbell_progress_reaches_a_log_file_too():
    """Off a terminal (a log, a pipe, a batch job) a long diagram prints a progress line every
    few seconds with the time left; a short one prints none."""
    import io
    import sys as _sys

    from drivedyn.study.campbell import _progress_line

    err, old = io.StringIO(), _sys.stderr
    _sys.stderr = err
    try:
        quiet = _progress_line(tty=False, every=3600.0)
        quiet(10, 100)
        quiet(100, 100)
        assert err.getvalue() == ""
        talk = _progress_line(tty=False, every=0.0)
        talk(25, 100)
        talk(100, 100)  # the end prints nothing: the table follows
    finally:
        _sys.stderr = old
    lines = err.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("campbell: 25/100 speeds (25 %)") and "left" in lines[0], lines


def test_stdout_that_cannot_be_written_is_one_line(tmp_path):
    """`> /dev/full`: the disk-full error of the final write, one line, not an OSError traceback;
    a reader that leaves the pipe early (`| head`) gets no traceback either."""
    import subprocess
    import sys as _sys

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    code = "import sys; from drivedyn import cli; cli.main(sys.argv[1:])"
    args = [_sys.executable, "-c", code, "modes", "spur", "--bending", "6", "--torsion", "4", "--count", "5"]
    if Path("/dev/full").exists():
        with open("/dev/full", "w") as full:
            r = subprocess.run(args, check=False, stdout=full, stderr=subprocess.PIPE, text=True, env=env, timeout=120)
        assert r.returncode == 2 and r.stderr.strip() == "drivedyn: error: stdout: could not be written (No space left on device)", r.stderr
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    p.stdout.close()  # the reader is gone before the first line
    err = p.stderr.read()
    p.wait(timeout=120)
    assert "Traceback" not in err and "Exception ignored" not in err, err


def test_every_solve_path_warns_where_slow_modes_lose_digits(tmp_path):
    """Ω = 1e6 on helical-ch3: the slow precession modes (ω ~ 1/Ω) sit beside eigenvalues of 2e6,
    about 3e-3 relative left.  Drive.modes warned; campbell, sweep, study and response computed
    the same numbers silently.  Every path now warns with the estimate (and stays silent at 1e3)."""
    import warnings

    from drivedyn.errors import AccuracyWarning
    from drivedyn.study.backends import run_study
    from drivedyn.study.batch import SystemSpec
    from drivedyn.study.sweep import preset_factory, sweep

    drive = dd.Drive(dd.helical_pair_ch3(), dd.BasisSizes(8, 6))
    spec = SystemSpec.of("helical-ch3", basis=dd.BasisSizes(8, 6))
    paths = {
        "campbell": lambda om: dd.campbell(drive, [0.0, om], count=6),
        "sweep": lambda om: sweep(preset_factory(dd.PRESETS["helical-ch3"]), "km", [40.0, 60.0], count=6,
                                     basis=dd.BasisSizes(8, 6), speed=om, progress=False),
        "study": lambda om: run_study(spec, ("speed",), np.array([[0.0], [om]]), tmp_path / f"s{om:g}.nc", count=6,
                                      backend="serial", progress=False),
        "response": lambda om: drive.response(dd.STE(), [0.5, 1.0], damping=0.02, speed=om),
    }
    for name, run in paths.items():
        for om, expected in ((1e6, True), (1e3, False)):
            with warnings.catch_warnings(record=True) as got:
                warnings.simplefilter("always")
                run(om)
            acc = [w for w in got if issubclass(w.category, AccuracyWarning)]
            assert bool(acc) == expected, (name, om, [str(w.message) for w in got])
            if expected:
                assert "resolved to about" in str(acc[0].message) and "Ω = 1e+06" in str(acc[0].message), (name, acc[0].message)


@pytest.mark.parametrize(
    ("args", "needle"),
    [  # a parametric-stability chart that would take hours: many modes (tiny steps), a huge grid
        (["--modes", "100000"], "modes: must be a smaller chart"),
        (["--speeds", "1000:2000:2000 rpm", "--variation", "0:0.5:2000"], "variation: must be a smaller chart"),
    ],
)
def test_a_stability_chart_of_hours_is_refused_before_integrating(args, needle):
    base = {"--speeds": "1000:2000:5 rpm", "--variation": "0.1"}
    for k, v in zip(args[::2], args[1::2]):
        base[k] = v
    cmd = ["stability", "spur", "--teeth", "20", "--damping", "0.02", *[x for kv in base.items() for x in kv]]
    if "--modes" in args:
        cmd += ["--modes", "100000"]
    code, out = run_cli(cmd)
    assert code == 2 and needle in out and "Magnus steps" in out, out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--seed", "-1"], "--seed: must be an integer within 0"),
        (["--seed", "99999999999999999999999"], "--seed: must be an integer within 0"),  # (a netCDF attribute traceback)
        (["--out", "S.txt"], "--out: must be a file ending in .nc"),
    ],
)
def test_study_seed_and_out_suffix_are_named(args, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = [] if "--out" in args else ["--out", "S.nc"]
    code, text = run_cli(["study", "spur", "--samples", "4", "--dist", "km=uniform:5%", "--count", "6", "--bending", "6", "--torsion", "4",
                          "--backend", "serial", "--quiet", *out, *args])  # fmt: skip
    assert code == 2 and needle in text and "Traceback" not in text, text
    assert not list(tmp_path.iterdir())


def test_figures_and_reports_are_written_atomically(tmp_path):
    """A write that stops half-way (Ctrl-C, disk full) leaves the previous file whole and no
    temporary file behind; a finished one has the mode a plain open gives."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drivedyn.guards import save_figure, write_atomically

    target = tmp_path / "f.png"
    target.write_bytes(b"previous")

    def torn(tmp):
        Path(tmp).write_bytes(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(target, torn)
    assert target.read_bytes() == b"previous" and [p.name for p in tmp_path.iterdir()] == ["f.png"]
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    save_figure(fig, target, dpi=50)
    plt.close(fig)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and [p.name for p in tmp_path.iterdir()] == ["f.png"]
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask


@pytest.mark.parametrize("value", ["-5", "0", "inf", "abc", "4 XB"])
def test_a_memory_limit_that_is_no_size_is_named(value, monkeypatch):
    from drivedyn.guards import memory_limit

    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", value)
    with pytest.raises(dd.InputError, match=r"DRIVEDYN_MAX_MEMORY: must be a size > 0"):
        memory_limit()
    monkeypatch.setenv("DRIVEDYN_MAX_MEMORY", "1.5 GiB")
    assert memory_limit() == int(1.5 * 1024**3)


@pytest.mark.parametrize(("preset", "symbol", "speed"), [("spur-ch2", "km", 0.0), ("helical-ch3", "km", 0.3), ("belt-ch4", "kb", 0.0)])
def test_very_stiff_meshes_and_belts_converge_to_the_rigid_coupling(preset, symbol, speed):
    """Couplings were refused beyond 1e10 × the reference stiffness (a penalty's drift feared);
    kept apart by their factors they are exact: frequencies change as 1/k (each hundredfold
    step shrinks the change a hundredfold) up to 1e16, and the batch engine and the Campbell
    solver give the same numbers."""
    from drivedyn.config import build_preset, preset_overrides
    from drivedyn.study.batch import SystemSpec, solve_points

    p, basis = dd.PRESETS[preset], dd.BasisSizes(8, 6)
    sc = dd.Drive(build_preset(p, {}), basis).scales.translational_stiffness
    ratios = [1e8, 1e10, 1e12, 1e14, 1e16]
    f = []
    for r in ratios:
        d = dd.Drive(build_preset(p, preset_overrides(p, {symbol: r * sc})), basis)
        f.append(d.modes(10, speed).frequencies_dimensionless[1:])
    f = np.array(f)
    steps = np.abs(np.diff(f, axis=0)).max(axis=1) / f[-1].max()
    # 1/k convergence down to round-off: ~1e-13 for the symmetric solver; the first-order one
    # (spinning) resolves about ε·sqrt(k) of the frequencies, 2e-9 at 1e16 (analysis.BEARING_SPRING_MAX)
    floor = 1e-8 if speed else 1e-12
    for a, b in itertools.pairwise(steps):
        assert b <= max(0.02 * a, floor), steps
    res = solve_points(SystemSpec.of(preset, basis=basis), (symbol,), np.array([[1e12 * sc], [1e16 * sc]]), count=10, speed=speed)
    np.testing.assert_allclose(res.frequencies_dimensionless[:, 1:], f[[2, 4]], rtol=1e-9)
    if speed:
        cb = dd.campbell(d, [0.0, speed], count=10).frequencies_dimensionless[-1, 1:]
        np.testing.assert_allclose(cb, f[-1], rtol=1e-7)
    with pytest.raises(dd.InputError, match=r"within \[1e-15, 1e\+16\] × its reference scale"):
        dd.Drive(build_preset(p, preset_overrides(p, {symbol: 1e17 * sc})), basis)
