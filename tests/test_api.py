"""The Python API: result tables and plots, fuzzing of its entry points, and docs/errors.md.

* Result objects (Modes, Response, SweepResult, Runup) as DataFrames, Datasets and figures, with
  their numbers checked against closed forms written out here (time scale, belt tension).
* Hypothesis fuzzing of Drive.modes, Drive.response and preset overrides with random finite,
  huge, tiny and non-finite values: each call gives a clean InputError or finite outputs.
* docs/errors.md is generated from the catalogue below by running every case; the test fails when
  a message changed.  Rewrite it with ``python tests/test_api.py``.
"""

from __future__ import annotations

import math
import re
import shlex
import shutil
import sys
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import drivedyn as dd
from drivedyn.analysis import _FIELD_SCALE
from drivedyn.cli import main
from drivedyn.config import parse_system_file, preset_template

ROOT = Path(__file__).resolve().parents[1]
ERRORS_DOC = ROOT / "docs" / "errors.md"
SMALL = dd.BasisSizes(6, 4)


@cache
def drive(name: str, formulation: str = "inertial") -> dd.Drive:
    return dd.Drive(dd.PRESETS[name].build(), SMALL, formulation)


# -- result objects ---------------------------------------------------------------------------------
def test_modes_dataframe_and_dataset():
    m = drive("belt-ch4").modes(8, 0.2)
    df = m.to_dataframe()
    assert list(df.index) == list(range(1, 9)) and df.index.name == "mode"
    np.testing.assert_array_equal(df["frequency_hz"], m.frequencies_hz)
    fr = df.filter(like="energy_fraction_")
    assert list(fr.columns) == [f"energy_fraction_{c}" for c in m.categories]
    np.testing.assert_allclose(fr.iloc[1:].sum(axis=1), 1.0, rtol=1e-12)  # elastic modes: fractions sum to one
    assert df.loc[1, "rigid_body"] and fr.loc[1].sum() == 0 and df.loc[1, "whirl"] is None
    assert set(df["whirl"].iloc[1:]) <= {"forward", "backward", None}
    assert df.attrs["system"] == "belt-ch4" and df.attrs["speed_dimensionless"] == 0.2
    ds = m.to_xarray()
    assert dict(ds.sizes) == {"mode": 8, "category": len(m.categories)}
    np.testing.assert_allclose(ds["energy_fraction"].sum("category")[1:], 1.0, rtol=1e-12)
    np.testing.assert_array_equal(ds["frequency_dimensionless"], m.frequencies_dimensionless)


def test_response_knows_hz_and_converts_to_tables():
    """Hz = p / (2π·T0) with T0 = sqrt(ρA·L1⁴/(E·I)) from Table 2.3, worked out here."""
    d = drive("spur-ch2")
    r = d.response(dd.STE(amplitude_m=1e-6), [150.0, 180.0, 200.0], 0.02)
    area, inertia = math.pi * 0.045**2 / 4, math.pi * 0.045**4 / 64
    t0 = math.sqrt(7800.0 * area * 0.8**4 / (50e3 * inertia))
    np.testing.assert_allclose(r.frequencies_hz, np.array([150.0, 180.0, 200.0]) / (2 * math.pi * t0), rtol=1e-12)
    df = r.to_dataframe()
    np.testing.assert_allclose(df["mesh_force_amplitude"], np.abs(r.outputs["mesh_force"]))
    np.testing.assert_allclose(df["mesh_force_phase_deg"], np.degrees(np.angle(r.outputs["mesh_force"])))
    ds = r.to_xarray()
    np.testing.assert_array_equal(ds["mesh_deflection"].values, r.outputs["mesh_deflection"])
    assert ds["mesh_force"].attrs["units"] == "E1·Isy1/L1²" and "frequency_hz" in ds.coords
    text = repr(r)
    assert "mesh_force" in text and "damping ratio 0.02" in text and "Hz" in text


def test_si_outputs_obey_the_mesh_spring_law():
    """In SI, the dynamic mesh force is km (N/m) times the spring's stretch δ − e (m) — unit conversion checked by physics."""
    from drivedyn.results import response_si

    d = drive("spur-ch2")
    r = d.response(dd.STE(amplitude_m=1e-6), np.linspace(150, 250, 11), 0.02)
    si, units = response_si(r, d.scales)
    assert units["mesh_force"] == "N" and units["mesh_deflection"] == "m" and units["disk1_torsion"] == "rad"
    np.testing.assert_allclose(si["mesh_force"], 47.0 * (si["mesh_deflection"] - 1e-6), rtol=1e-12)
    named, named_units = r.si()  # the same, each output named with its unit
    assert named_units["mesh_force_N"] == "N" and named_units["mesh_deflection_m"] == "m"
    np.testing.assert_allclose(named["mesh_force_N"], si["mesh_force"], rtol=1e-15)


def test_belt_tension_in_newtons_at_low_frequency():
    """A torque τ on pulley 1 below the belt mode: the strand carries what pulley 2 needs, T = (τ/R1)·J2/(J1+J2).

    Ji = Ii/Ri² with Ii the pulley's and its shaft's polar inertia (Table 4.2): the rigid-body
    rotation of the whole drive, quasi-statically.
    """
    s = dd.belt_span_ch4()
    d = dd.Drive(s, dd.BasisSizes(10, 8))
    rho_j = 7800.0 * math.pi * 0.045**4 / 32
    i1, i2 = 6.34e-3 + rho_j * 0.09, 8.44e-3 + rho_j * 0.09
    j1, j2 = i1 / 0.065**2, i2 / 0.075**2
    expected = (2.0 / 0.065) * j2 / (j1 + j2)
    p = 1e-4 * d.modes(2).frequencies_dimensionless[1]  # far below the belt mode
    r = d.response(dd.ShaftTorque(1, 0.09, amplitude_newton_metre=2.0), [p], damping=0.02)
    assert abs(r.outputs["belt_tension_newton"][0]) == pytest.approx(expected, rel=1e-5)


def test_sweep_and_runup_tables():
    from drivedyn.study.runup import runup
    from drivedyn.study.sweep import preset_factory, sweep

    res = sweep(preset_factory(dd.PRESETS["belt-ch4"]), "kb", [2e4, 4e4, 6e4], count=4, basis=SMALL, progress=False)
    df = res.to_dataframe()
    assert df.shape[0] == 3 * 4 and df.index.names == ["kb", "mode"]
    np.testing.assert_array_equal(df.xs(4e4, level="kb")["frequency_dimensionless"], res.frequencies[1])
    ds = res.to_xarray()
    assert dict(ds.sizes) == {"value": 3, "mode": 4, "category": len(res.fractions)}
    assert "belt-ch4" in repr(res) and "kb" in repr(res)
    d = drive("belt-ch4")
    ru = runup(d, [0.05, 0.1], [1.0, 2.0], dd.ShaftTorque(1, 0.09, amplitude_newton_metre=1.0), outputs=["belt_tension_newton"])
    rdf = ru.to_dataframe()
    assert rdf.shape == (4, 3) and list(rdf.columns) == ["rpm", "excitation_hz", "belt_tension_N"]
    rpm = np.array([0.05, 0.1]) * 60 / (2 * math.pi * d.scales.time)
    np.testing.assert_allclose(ru.to_xarray()["rpm"], rpm, rtol=1e-12)
    np.testing.assert_allclose(rdf["excitation_hz"].to_numpy(), (np.outer([0.05, 0.1], [1, 2]) / (2 * math.pi * d.scales.time)).ravel())
    assert "belt_tension_N" in repr(ru) and "peak" in repr(ru)


def test_plot_methods(tmp_path):
    import matplotlib.pyplot as plt

    m = drive("helical-ch3").modes(6, 0.2)
    m.plot(tmp_path / "e.png")
    m.plot(tmp_path / "s.svg", kind="shapes", modes=[2, 3])
    _fig, ax = plt.subplots()
    m.plot(ax)
    assert len(ax.patches) > 0  # bars drawn on the given Axes
    r = drive("helical-ch3").response(dd.STE(), [0.1, 0.2, 0.3], 0.04, speed=0.2)
    r.plot(ax, outputs=["mesh_force"])
    assert ax.lines
    assert r.plot() is not None  # a new figure when no target is given
    r.plot(tmp_path / "r.pdf")
    plt.close("all")
    for name in ("e.png", "s.svg", "r.pdf"):
        assert (tmp_path / name).stat().st_size > 1000
    with pytest.raises(dd.InputError, match="outputs"):
        r.plot(outputs=["no_such_output"])
    with pytest.raises(dd.InputError, match="kind"):
        m.plot(kind="waterfall")
    with pytest.raises(dd.InputError, match="target"):
        m.plot(42)
    with pytest.raises(dd.InputError, match="path"):
        m.plot(str(tmp_path / "e.xyz"))


def test_every_dimensional_field_has_a_reference_scale():
    """A new part field must be scaled (or be an angle or a name) so that Drive checks its magnitude."""
    unscaled = {"name", "shaft", "disk_1", "disk_2", "left_bearing", "right_bearing", "theory", "kind", "counter_rotating",
                "helix_angle_deg", "line_angle_deg", "angle_deg", "axial",
                "coefficients"}  # fmt: skip  (a BearingCoefficients table: its k's and c's are scaled)
    from drivedyn.model import BearingCoefficients

    unscaled.add("speeds_rpm")
    for cls in (dd.Shaft, dd.Disk, dd.GearMesh, dd.BeltSpan, dd.Bearing, BearingCoefficients):
        from dataclasses import fields

        missing = [f.name for f in fields(cls) if f.name not in _FIELD_SCALE and f.name not in unscaled]
        assert not missing, (cls.__name__, missing)


# -- fuzzing of the Python entry points ----------------------------------------------------------------
# random magnitudes from 1e-320 to 1e308 and both signs, plus the awkward ones
_magnitudes = st.builds(lambda m, e, s: s * m * 10.0**e, st.floats(1, 9.99), st.integers(-320, 307), st.sampled_from([1.0, -1.0]))
_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), _magnitudes, st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300]))
_junk = st.one_of(st.none(), st.booleans(), st.text(max_size=3), st.lists(st.integers(-2, 3), max_size=2), st.just(np.float64("nan")))
_DRIVES = [("spur-ch2", "inertial"), ("helical-ch3", "inertial"), ("helical-ch3", "dissertation"), ("belt-ch4", "dissertation")]
_FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))


def _finite(*arrays) -> None:
    for a in arrays:
        assert np.all(np.isfinite(np.asarray(a))), a




def _mostly(valid, *bad):
    """``valid`` three times in four, else one of ``bad``: most examples then reach the solvers."""
    other = st.one_of(*bad)
    return st.sampled_from(range(4)).flatmap(lambda k: other if k == 0 else valid)


_counts = _mostly(st.integers(1, 30), st.integers(-3, 80), _floats, _junk)
_speeds = _mostly(st.floats(0, 3), _floats, _junk)


@_FUZZ
@given(which=st.sampled_from(_DRIVES), count=_counts, speed=_speeds)
def test_fuzz_modes_count_and_speed(which, count, speed):
    d = drive(*which)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow on the way is a defect even if the result looks finite
        try:
            m = d.modes(count, speed)
        except dd.InputError as e:
            assert "\n" not in str(e) and ": must be " in str(e)
            event("InputError")
            return
    event("solved")
    assert m.count == count, "every requested mode is returned"
    _finite(m.eigenvalues, m.frequencies_hz, m.shapes, *m.energies.values())
    assert np.all(m.frequencies_dimensionless >= 0)


_VALID = {
    "frequencies": st.lists(st.floats(0, 3), min_size=1, max_size=4),
    "damping": st.floats(0, 0.99),
    "speed": st.floats(0, 3),
    "modes": st.none(),
    "x": st.floats(0, 0.09),
    "amplitude": st.floats(-10, 10),
}
_ANY = {
    "frequencies": _mostly(_VALID["frequencies"], st.lists(_floats, max_size=4), _floats, _junk),
    "damping": _mostly(_VALID["damping"], _floats, st.lists(st.floats(0, 0.5), min_size=1, max_size=3), _junk),
    "speed": _speeds,
    "modes": _mostly(_VALID["modes"], st.lists(st.one_of(st.integers(-2, 40), st.floats(0, 5)), max_size=3), _junk),
    "x": _mostly(_VALID["x"], _floats),
    "amplitude": _mostly(_VALID["amplitude"], _floats),
}


@_FUZZ
@given(which=st.sampled_from(_DRIVES), valid=st.booleans(), data=st.data())
def test_fuzz_response(which, valid, data):
    """Half the examples valid throughout (they reach the solver), half with any argument bad."""
    args = {k: data.draw((_VALID if valid else _ANY)[k], label=k) for k in _VALID}
    d = drive(*which)
    exc = (dd.ShaftForce(1, "coupled", args["x"], amplitude_newton=args["amplitude"]) if which[0] == "belt-ch4"
           else dd.STE(amplitude_m=args["amplitude"]))  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            r = d.response(exc, args["frequencies"], args["damping"], args["speed"], modes=args["modes"])
        except dd.InputError as e:
            assert "\n" not in str(e) and ": must be " in str(e)
            event("InputError")
            return
    event("solved")
    _finite(r.frequencies_dimensionless, *r.outputs.values())


def _nominal(name: str, symbol: str) -> float:
    p = dd.PRESETS[name]
    if symbol in p.table:
        return p.table[symbol][0]
    return dd.dimensionless_groups(p.build())[symbol]  # K1…K8


_SYMBOLS = [(name, sym, _nominal(name, sym)) for name, p in dd.PRESETS.items() if name != "serpentine" for sym in p.symbols]


@_FUZZ
@given(target=st.sampled_from(_SYMBOLS), factor=_mostly(st.floats(0.25, 4.0), st.just(None)), value=_floats)
def test_fuzz_preset_overrides(target, factor, value):
    """A preset symbol at a random multiple of its nominal value (or at any value at all)."""
    name, symbol, nominal = target
    if factor is not None:
        value = factor * nominal
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            m = dd.Drive(dd.PRESETS[name].build(**{symbol: value}), dd.BasisSizes(4, 3)).modes(4)
        except dd.InputError as e:
            assert "\n" not in str(e) and ": must be " in str(e)
            event("InputError")
            return
    event("solved")
    _finite(m.eigenvalues, m.frequencies_hz, *m.energies.values())


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda: drive("helical-ch3").modes(4, 1e200), "speed: must be of a physical magnitude"),
        (lambda: drive("helical-ch3").modes(4, 1e9), "speed: must be <= 1e+06"),
        (lambda: drive("belt-ch4").response(dd.ShaftForce(1, "coupled", 0.045), [0.1], 0.02, speed=float("nan")), "speed"),
        (lambda: drive("belt-ch4").response(dd.ShaftForce(1, "coupled", 0.045), [0.1], "a"), "damping"),
        (lambda: drive("belt-ch4").response(dd.ShaftForce(1, "coupled", 0.045), [0.1], 0.02, modes=[1.5]), "modes"),
        (lambda: drive("belt-ch4").response(dd.ShaftForce(1, "coupled", 0.045), ["x"], 0.02), "frequencies"),
        (lambda: dd.Drive(dd.belt_span_ch4(L1=1e-320)), "reference shaft"),
        (lambda: dd.Drive(dd.spur_pair_ch2(m1=1e25)), "disks.gear1.mass"),
        (lambda: dd.spur_pair_ch2(d1=1e155), "d1: must be of a physical magnitude"),
        (lambda: dd.Drive("spur-ch9"), "SYSTEM"),  # a name neither a preset nor a file
    ],
)
def test_regressions_found_by_the_fuzz(call, fragment):
    """Each of these once escaped as an OverflowError, IndexError, ZeroDivisionError or a silent truncation."""
    with pytest.raises(dd.InputError) as e:
        call()
    assert fragment in str(e.value)


# -- docs/errors.md -------------------------------------------------------------------------------------
SPUR = preset_template("spur-ch2")


def _edit(old: str, new: str) -> str:
    assert old in SPUR, old
    return SPUR.replace(old, new, 1)


FORCE = ["--frequencies", "0:0.5:5", "--damping", "0.04"]
STE_ARGS = ["--frequencies", "160:250:5", "--damping", "0.02"]

#: (what was done, the command line or Python call shown, how to run it, what to do)
CLI_CASES = [
    ("a preset name misspelt", ["modes", "spur-ch3"], "use a preset name or the path of a .toml file"),
    ("an unknown --set symbol", ["modes", "spur-ch2", "--set", "kmm=3"], "the preset's symbols are listed in `drivedyn init --dissertation spur`"),
    ("--set without a value", ["modes", "spur-ch2", "--set", "km"], "write NAME=VALUE"),
    ("a non-finite value", ["modes", "spur-ch2", "--set", "km=nan"], ""),
    ("a value in the wrong unit", ["modes", "spur-ch2", "--set", "km=60 kg"], "a stiffness is N/m, MN/m, ..."),
    ("a disk that does not fit on its shaft", ["modes", "spur-ch2", "--set", "a=0.77"], "position + thickness must stay inside the shaft"),
    ("a value beyond any drive", ["modes", "spur-ch2", "--set", "L1=1e40"], ""),
    ("inputs that combine into an unsolvable group", ["modes", "spur-ch2", "--set", "km=1e29"], "check the units of the value"),
    ("a count below 1", ["modes", "spur-ch2", "--count", "0"], ""),
    ("a negative speed", ["modes", "helical-ch3", "--omega", "-0.1"], ""),
    ("two speeds at once", ["modes", "helical-ch3", "--rpm", "100", "--omega", "0.1"], "give --rpm or --omega"),
    ("an unknown formulation", ["modes", "spur-ch2", "--formulation", "rotating"], ""),
    ("a decreasing frequency range", ["response", "spur-ch2", "--frequencies", "2:1:5", "--damping", "0.02"], "START:STOP:N with STOP >= START"),
    ("zero damping", ["response", "spur-ch2", "--frequencies", "160:250:5", "--damping", "0"], "the undamped response is infinite at resonance"),
    ("an STE amplitude in the wrong unit", ["response", "spur-ch2", *STE_ARGS, "--amplitude", "3 kg"], "'1 um' for STE, '10 N' for a force"),
    ("a misspelt --force key", ["response", "belt-ch4", *FORCE, "--force", "shat=1"], ""),
    ("a force outside the shaft", ["response", "belt-ch4", *FORCE, "--force", "x=1.5"], "x is a fraction of the shaft length"),
    ("a mode number beyond the basis", ["response", "spur-ch2", *STE_ARGS, "--modes", "20,9999"], ""),
    ("a figure format matplotlib does not write", ["response", "spur-ch2", *STE_ARGS, "--plot", "fig.xyz"], ""),
    ("an unknown sweep parameter", ["sweep", "spur-ch2", "--param", "K9", "--values", "1:2:5"], ""),
    ("a single Campbell speed", ["campbell", "helical-ch3", "--speeds", "0:2:1"], ""),
    ("a decreasing Campbell range in a report", ["report", "spur-ch2", "--out", "rep", "--campbell-rpm", "5:1:3"], ""),
    ("a template of an unknown kind", ["init", "worm"], "spur, helical, belt, moving-belt, helical-axial or a preset name"),
    ("an unknown command", ["frobnicate"], "`drivedyn --help` lists the commands"),
]

FILE_CASES = [
    ("broken TOML syntax", "name = \n", "the TOML line and column are given"),
    ("an unknown key", _edit('name = "spur-ch2"', 'name = "spur-ch2"\nformulaton = "inertial"'), ""),
    ("a negative length", _edit('length = "0.8 m"', 'length = "-0.2 m"'), ""),
    ("a quantity in the wrong unit", _edit('diameter = "45 mm"', 'diameter = "45 kg"'), ""),
    ("a non-finite number", _edit('mass = "3 kg"', "mass = nan"), ""),
    ("a helix angle out of range", _edit("helix_angle_deg = 0", "helix_angle_deg = 60"), ""),
    ("a disk past the shaft end", _edit('position = "0.38 m"', 'position = "0.79 m"'), ""),
    ("a misspelt shaft name", _edit('shaft = "shaft1"', 'shaft = "shaft_1"'), ""),
    ("a mesh between disks on one shaft", _edit('disk_2 = "gear2"', 'disk_2 = "gear1"'), ""),
    ("a round shaft without its modulus", _edit('youngs_modulus = "50 kPa"', '# youngs_modulus = "50 kPa"'), ""),
    ("a spin speed in Hz", _edit('name = "spur-ch2"', 'name = "spur-ch2"\nspeed = "50 Hz"'), "write rpm or rad/s"),
    ("a basis size out of range", SPUR + "[basis]\nbending = 0\n", ""),
    ("an unknown bearing", _edit('right_bearing = "rigid"', 'right_bearing = "loose"'), ""),
    ("an unknown preset", 'preset = "spur-ch3"\n', ""),
    ("parts next to a preset", 'preset = "spur-ch2"\n[[shafts]]\nlength = 1\n', "change a preset with [set]"),
    ("an empty file", "", "start from `drivedyn init spur > drive.toml`"),
]


def _api_cases():
    spur = lambda: dd.Drive(dd.spur_pair_ch2(), SMALL)
    belt = lambda: dd.Drive(dd.belt_span_ch4(), SMALL)
    from drivedyn.study.campbell import campbell
    from drivedyn.study.runup import runup
    from drivedyn.study.sweep import preset_factory, sweep

    steel = {"diameter": 0.04, "youngs_modulus": 210e9, "shear_modulus": 81e9, "density": 7850.0}
    return [
        ("no modes asked for", "Drive(spur_pair_ch2()).modes(0)", lambda: spur().modes(0), ""),
        ("a negative speed", "drive.modes(5, speed=-1)", lambda: spur().modes(5, speed=-1), ""),
        ("a speed beyond any drive", "drive.modes(5, speed=1e9)", lambda: spur().modes(5, speed=1e9), "speeds are dimensionless Ω; convert rpm with drive.scales"),
        ("an unknown preset symbol", "spur_pair_ch2(kmm=3)", lambda: dd.spur_pair_ch2(kmm=3), ""),
        ("a value beyond any drive", "spur_pair_ch2(d1=1e40)", lambda: dd.spur_pair_ch2(d1=1e40), ""),
        ("a negative shaft length", 'Shaft.circular("s", -1.0, 0.04, 210e9, 81e9, 7850.0)',
         lambda: dd.Shaft.circular("s", -1.0, *steel.values()), ""),
        ("a centre of mass outside the disk", 'Disk("g", "s", 0.1, 0.02, 0.03, 1.0, 1e-3, 6e-4, 6e-4, 0.05)',
         lambda: dd.Disk("g", "s", 0.1, 0.02, 0.03, 1.0, 1e-3, 6e-4, 6e-4, 0.05), ""),
        ("a helix angle out of range", 'GearMesh("m", "g1", "g2", 1e8, helix_angle_deg=50)',
         lambda: dd.GearMesh("m", "g1", "g2", 1e8, helix_angle_deg=50), ""),
        ("a disk heavier than anything solvable", "Drive(spur_pair_ch2(m1=1e25))", lambda: dd.Drive(dd.spur_pair_ch2(m1=1e25)),
         "the property is compared with shaft 1's scale; check its units"),
        ("a negative excitation frequency", "drive.response(STE(), [-1.0], 0.02)", lambda: spur().response(dd.STE(), [-1.0], 0.02), ""),
        ("a damping ratio of 1 or more", "drive.response(STE(), [100.0], 1.5)", lambda: spur().response(dd.STE(), [100.0], 1.5), ""),
        ("STE of a mesh that is not there", 'drive.response(STE(mesh="msh"), [100.0], 0.02)',
         lambda: spur().response(dd.STE(mesh="msh"), [100.0], 0.02), ""),
        ("a force on a shaft that is not there", "drive.response(ShaftForce(shaft=3), [0.1], 0.04)",
         lambda: belt().response(dd.ShaftForce(shaft=3), [0.1], 0.04), ""),
        ("an unknown formulation", 'Drive(spur_pair_ch2(), formulation="rotating")',
         lambda: dd.Drive(dd.spur_pair_ch2(), formulation="rotating"), ""),
        ("an empty basis", "BasisSizes(bending=0)", lambda: dd.BasisSizes(bending=0), ""),
        ("Campbell speeds out of order", "campbell(drive, [0.2, 0.1])", lambda: campbell(belt(), [0.2, 0.1]), ""),
        ("a sweep over one value", 'sweep(preset_factory(PRESETS["spur-ch2"]), "km", [47.0])',
         lambda: sweep(preset_factory(dd.PRESETS["spur-ch2"]), "km", [47.0], progress=False), ""),
        ("a run-up at one speed", "runup(drive, [0.1], [1.0], ShaftTorque(1, 0.09))",
         lambda: runup(belt(), [0.1], [1.0], dd.ShaftTorque(1, 0.09)), ""),
    ]  # fmt: skip


def _cli_message(args: list[str], tmp: Path) -> str:
    result = CliRunner().invoke(main, args, prog_name="drivedyn")
    assert result.exit_code == 2, (args, result.exit_code, result.stdout, result.exception)
    err = result.stderr
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


def _file_message(text: str, tmp: Path) -> str:
    path = tmp / "drive.toml"
    path.write_text(text, encoding="utf-8")
    result = CliRunner().invoke(main, ["check", "drive.toml"], prog_name="drivedyn")
    assert result.exit_code == 2, (text, result.stdout)
    return result.stderr.strip()


def _cell(text: str) -> str:
    return "`" + text.replace("|", "\\|") + "`" if text else ""


def errors_doc() -> str:
    """The text of docs/errors.md, every message produced by running its case."""
    import os
    import tempfile

    lines = [
        "# Error messages",
        "",
        "<!-- generated by tests/test_api.py from the cases listed there: run `python tests/test_api.py` after",
        "     changing a message; tests/test_api.py::test_errors_doc_is_current fails until you do. -->",
        "",
        "Every input error is caught before any numerics run and reported in one line that names the",
        "field, the rule it broke and the value given:",
        "",
        "* command line — `drivedyn: error: FIELD: must be RULE, got VALUE` on stderr, exit code 2;",
        "* system files — `FILE: KEY.PATH: must be RULE, got VALUE`, with array tables counted from 1",
        "  (`shafts[1]` is shaft 1) and a *did you mean* hint for misspelt keys and names;",
        "* Python — `drivedyn.InputError` (a `ValueError`) with `.field`, `.value` and `.rule`.",
        "",
        "Set `DRIVEDYN_DEBUG=1` to see the traceback of a command-line error instead.  The lists below",
        "are produced by running each case; they are the messages drivedyn prints today.",
        "",
    ]
    old = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            lines += ["## Command line", "", "| you wrote | drivedyn says | what to do |", "| --- | --- | --- |"]
            for what, args, hint in CLI_CASES:
                shown = "drivedyn " + " ".join(f"'{a}'" if " " in a else a for a in args)
                lines.append(f"| {what}: {_cell(shown)} | {_cell(_cli_message(args, Path(tmp)))} | {hint} |")
            lines += ["", "## System files", "",
                      "Each case is one edit of `drivedyn init --dissertation spur > drive.toml`, then `drivedyn check drive.toml`.", "",
                      "| you wrote | drivedyn says | what to do |", "| --- | --- | --- |"]  # fmt: skip
            for what, text, hint in FILE_CASES:
                diff = [ln.split("  #")[0].rstrip() for ln in text.splitlines() if ln not in SPUR.splitlines()] if text.strip() else ["(nothing)"]
                shown = "; ".join(diff[:2]) if diff else "(a key removed)"
                lines.append(f"| {what}: {_cell(shown)} | {_cell(_file_message(text, Path(tmp)))} | {hint} |")
            lines += ["", "## Python", "", "`import drivedyn as dd`; `drive` is a `dd.Drive`.", "",
                      "| you wrote | drivedyn says | what to do |", "| --- | --- | --- |"]  # fmt: skip
            for what, shown, call, hint in _api_cases():
                try:
                    call()
                except dd.InputError as e:
                    msg = f"InputError: {e}"
                else:  # pragma: no cover - a case that no longer fails is a broken catalogue
                    raise AssertionError(f"{shown} raised nothing")
                lines.append(f"| {what}: {_cell(shown)} | {_cell(msg)} | {hint} |")
        finally:
            os.chdir(old)
    return "\n".join(lines) + "\n"


def test_errors_doc_is_current():
    current = ERRORS_DOC.read_text(encoding="utf-8") if ERRORS_DOC.exists() else ""
    assert errors_doc() == current, "docs/errors.md is out of date: run `python tests/test_api.py` and commit it"


def test_parse_system_file_error_is_an_input_error():
    with pytest.raises(dd.InputError):
        parse_system_file("", "x.toml")


if __name__ == "__main__":  # regenerate docs/errors.md
    ERRORS_DOC.write_text(errors_doc(), encoding="utf-8")
    print(f"wrote {ERRORS_DOC}", file=sys.stderr)


# -- the documentation's commands and code run as written -------------------------------------------------
_FENCE = re.compile(r"```(\w+)\n(.*?)```", re.DOTALL)


def _doc_blocks(name: str) -> list[tuple[str, str, int, int]]:
    text = (ROOT / "docs" / name).read_text(encoding="utf-8")
    return [(m.group(1), m.group(2), m.start(), m.end()) for m in _FENCE.finditer(text)], text


def _workdir(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    monkeypatch.chdir(tmp_path)


def _run_line(line: str, fast: tuple[str, ...] = ()) -> str:
    """One documented shell line: `drivedyn ...` (optionally `> FILE`), `cp A B`; `pip ...` is skipped."""
    line = line.split("  #")[0].strip()
    if not line or line.startswith(("pip ", "#")):
        return ""
    args = shlex.split(line)
    if args[0] == "cp":
        shutil.copy(args[1], args[2])
        return ""
    assert args[0] == "drivedyn", line
    target = None
    if ">" in args:
        i = args.index(">")
        args, target = args[:i], args[i + 1]
    extra = list(fast) if args[1] not in ("init", "check", "--help") and "--bending" not in args else []
    if fast and args[1] == "report":
        extra += ["--shapes", "1", "--count", "6"]  # the last of a repeated option wins
    result = CliRunner().invoke(main, args[1:] + extra, prog_name="drivedyn")
    assert result.exit_code == 0, (line, result.stderr, result.exception)
    if target:
        Path(target).write_text(result.stdout, encoding="utf-8")
    return result.stdout


def run_doc_commands(name: str, skip_elided: bool = True) -> int:
    """Runs every bash block of docs/NAME in order and checks that each output shown in the text block right
    below it is what the command prints (lines holding '...' or '…' skipped with ``skip_elided``); returns
    the number of bash blocks run."""
    blocks, text = _doc_blocks(name)
    ran = 0
    for n, (lang, body, _, end) in enumerate(blocks):
        if lang != "bash":
            continue
        out = "".join(_run_line(ln) for ln in body.splitlines())
        ran += 1
        nxt = blocks[n + 1] if n + 1 < len(blocks) else None
        if nxt and nxt[0] == "text" and not text[end : nxt[2]].strip():  # the block right below shows the output
            squash = " ".join(out.split())
            for shown in nxt[1].splitlines():
                if shown.strip() and not (skip_elided and ("..." in shown or "…" in shown)):
                    assert " ".join(shown.split()) in squash, f"docs/{name} shows {shown!r}, the command prints\n{out}"
    return ran


def test_getting_started_runs_as_written(tmp_path, monkeypatch):
    """Every command of docs/getting-started.md, in order; each output shown must be what the command prints."""
    _workdir(tmp_path, monkeypatch)
    ran = run_doc_commands("getting-started.md")
    assert ran >= 6 and (tmp_path / "campbell.png").is_file() and (tmp_path / "report" / "report.html").is_file()


def test_user_guide_python_runs(tmp_path, monkeypatch):
    _workdir(tmp_path, monkeypatch)
    blocks, _ = _doc_blocks("user-guide.md")
    code = [body for lang, body, *_ in blocks if lang == "python"]
    assert len(code) >= 4
    for body in code:
        exec(compile(body, "docs/user-guide.md", "exec"), {"__name__": "user_guide"})  # noqa: S102 -- the documentation's own code
    import matplotlib.pyplot as plt

    plt.close("all")


def test_user_guide_commands_run(tmp_path, monkeypatch):
    """The guide's shell lines, on small bases (the options are what is under test, not the numbers)."""
    _workdir(tmp_path, monkeypatch)
    blocks, _ = _doc_blocks("user-guide.md")
    lines = [ln for lang, body, *_ in blocks if lang == "bash" for ln in body.splitlines() if ln.strip()]
    assert len(lines) >= 15
    for ln in lines:
        _run_line(ln, fast=("--bending", "6", "--torsion", "4"))


_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _slug(heading: str) -> str:
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_documentation_links_resolve():
    """Every relative link of README.md, docs/ and examples/README.md points at a file (and heading) that exists."""
    pages = [ROOT / "README.md", ROOT / "examples" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for page in pages:
        for target in _LINK.findall(page.read_text(encoding="utf-8")):
            if target.startswith(("http://", "https://", "mailto:")):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            assert dest.exists(), f"{page.relative_to(ROOT)}: broken link {target}"
            if anchor and dest.suffix == ".md":
                heads = {_slug(h) for h in re.findall(r"^#+ (.+)$", dest.read_text(encoding="utf-8"), re.MULTILINE)}
                assert anchor in heads, f"{page.relative_to(ROOT)}: no heading for #{anchor} in {dest.name}"
