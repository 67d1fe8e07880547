"""TOML system files: units, both file forms, key paths in messages, and a fuzz of the loader."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import drivedyn as dd
from drivedyn.config import ConfigError, parse_system_file, preset_template, quantity, system_toml
from drivedyn.model import Bearing


# -- units ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "unit", "si"),
    [
        ("45 mm", "m", 0.045),
        ("0.8 m", "m", 0.8),
        ("200 GPa", "Pa", 200e9),
        ("50 kPa", "Pa", 50e3),
        ("47 MN/m", "N/m", 47e6),
        ("3000 rpm", "rad/s", 3000 * 2 * math.pi / 60),
        ("7800 kg/m^3", "kg/m^3", 7800.0),
        ("0.03375 kg m^2", "kg*m^2", 0.03375),
        ("10 kN m/rad", "N*m/rad", 10e3),
        ("20 deg", "deg", 20.0),
        ("0.5 rad", "deg", math.degrees(0.5)),
        ("0.8", "m", 0.8),  # a bare number is SI
        (0.8, "m", 0.8),
        (3, "kg", 3.0),
    ],
)
def test_quantity_units(text, unit, si):
    assert quantity(text, unit) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(("text", "unit"), [("45 kg", "m"), ("3 m", "N/m"), ("45 mmm", "m"), ("50 Hz", "rad/s"), (True, "m"), ([1], "m")])
def test_quantity_rejects(text, unit):
    with pytest.raises(ValueError):
        quantity(text, unit)


# -- parts files ---------------------------------------------------------------------------------
# Table 2.3 written by hand with section properties instead of a round section, in mixed units.
D, RHO = 0.045, 7800.0
A, I = math.pi * D**2 / 4, math.pi * D**4 / 64
HAND_CH2 = f"""
name = "hand"
[[shafts]]
length = "800 mm"
mass_per_length = "{RHO * A} kg/m"
bending_rigidity = "{50e3 * I} N m^2"
torsional_rigidity = "{34e3 * 2 * I} N m^2"
polar_inertia_per_length = "{RHO * 2 * I} kg m"

[[shafts]]
length = 1.0
mass_per_length = {RHO * A}
bending_rigidity_coupled = {70e3 * I}
bending_rigidity_uncoupled = {70e3 * I}
torsional_rigidity = {14e3 * 2 * I}
polar_inertia_per_length = {RHO * 2 * I}

[[disks]]
name = "g1"
shaft = "shaft1"
position = "38 cm"
thickness = "40 mm"
mass = 3.0
polar_inertia = 0.03375
diametral_inertia = 0.01687
radius = "150 mm"

[[disks]]
name = "g2"
shaft = "shaft2"
position = 0.48
thickness = 0.04
com_offset = 0.02
mass = "3750 g"
polar_inertia = 0.06592
diametral_inertia_coupled = 0.03296
diametral_inertia_uncoupled = 0.03296
radius = 0.1875

[[meshes]]
disk_1 = "g1"
disk_2 = "g2"
stiffness = "0.047 kN/m"
"""


def test_hand_written_parts_file_equals_the_preset():
    sf = parse_system_file(HAND_CH2, "hand.toml")
    assert sf.system.name == "hand" and sf.formulation is None and sf.basis is None and sf.speed() is None
    ref = dd.spur_pair_ch2()
    for mine, theirs in zip(sf.system.shafts, ref.shafts):
        for attr in ("length", "mass_per_length", "bending_rigidity_coupled", "bending_rigidity_uncoupled", "torsional_rigidity", "polar_inertia_per_length"):
            assert getattr(mine, attr) == pytest.approx(getattr(theirs, attr), rel=1e-12), attr
    assert sf.system.disks[0].com_offset == pytest.approx(0.02)  # default: half the thickness
    a = dd.Drive(sf.system).modes(30).frequencies_dimensionless
    b = dd.Drive(ref).modes(30).frequencies_dimensionless
    np.testing.assert_allclose(a, b, rtol=1e-10)


def test_template_builds_exactly_the_preset():
    for name, preset in dd.PRESETS.items():  # commented templates for the chapters, SI dumps for the rest
        assert parse_system_file(preset_template(name), f"{name}.toml").system == preset.build()


def test_system_toml_round_trip_of_every_feature():
    flexible = Bearing("flexible", 1e6, 2e6, 0.0, 3e3)
    s1 = dd.Shaft.circular("in", 0.3, 0.03, 210e9, 81e9, 7850.0, right_bearing=flexible, theory="timoshenko")
    s2 = dd.Shaft.circular("out", 0.2, 0.03, 210e9, 81e9, 7850.0, clamped_right=False)
    disks = (
        dd.Disk("p1", "in", 0.1, 0.02, 0.01, 1.0, 1e-3, 6e-4, 5e-4, 0.05),
        dd.Disk("p2", "out", 0.2, 0.03, 0.015, 2.0, 2e-3, 1e-3, 1e-3, 0.07),
    )
    belt = dd.BeltSpan("strand", "p1", "p2", 5e4, 100.0, 0.4, counter_rotating=False, line_angle_deg=30.0)
    system = dd.DriveSystem("odd drive", (s1, s2), disks, (belt,))
    assert parse_system_file(system_toml(system), "odd.toml").system == system
    mesh = dd.GearMesh("m", "p1", "p2", 1e8, helix_angle_deg=12.5, tilt_stiffness=1e4, line_angle_deg=-20.0)
    geared = system.with_(couplings=(mesh,))
    assert parse_system_file(system_toml(geared), "odd.toml").system == geared


def test_options_speed_basis_formulation():
    text = HAND_CH2.replace('name = "hand"', 'name = "hand"\nformulation = "dissertation"\nspeed = "3000 rpm"\n[basis]\nbending = 12\ntorsion = 9\n')
    sf = parse_system_file(text, "x.toml")
    assert sf.formulation == "dissertation"
    assert (sf.basis.bending, sf.basis.torsion) == (12, 9)
    t0 = math.sqrt(RHO * A * 0.8**4 / (50e3 * I))
    assert sf.speed() == pytest.approx(3000 * 2 * math.pi / 60 * t0, rel=1e-12)
    sf2 = parse_system_file(HAND_CH2.replace('name = "hand"', 'name = "hand"\nomega = 0.25'), "x.toml")
    assert sf2.speed() == 0.25


def test_tip_disks_and_flexible_bearings():
    text = preset_template("belt-ch4")
    sf = parse_system_file(text, "b.toml")
    assert [d.position for d in sf.system.disks] == [0.09, 0.09]
    flex = text.replace('left_bearing = "rigid"', 'left_bearing = { stiffness_coupled = "2 MN/m", stiffness_uncoupled = "1 MN/m", tilt_stiffness = "5 kN m/rad" }', 1)
    b = parse_system_file(flex, "b.toml").system.shafts[0].left_bearing
    assert b == Bearing("flexible", 1e6, 2e6, 5e3, 5e3)


def test_preset_form_with_set():
    sf = parse_system_file('preset = "spur-ch2"\nname = "mine"\n[set]\nkm = "60 N/m"\na = "30 cm"\nK8 = 1.2\n', "p.toml")
    ref = dd.spur_pair_ch2(km=60.0, a=0.3, K8=1.2)
    assert sf.preset == "spur-ch2" and sf.system.name == "mine"
    assert sf.system.with_(name=ref.name) == ref
    sf = parse_system_file('preset = "helical-ch3"\n[set]\nbeta_deg = "0.2 rad"\n', "p.toml", overrides={"km": "40 MN/m"})
    mesh = sf.system.couplings[0]
    assert mesh.helix_angle_deg == pytest.approx(math.degrees(0.2)) and mesh.stiffness == pytest.approx(40e6)


def test_message_names_file_key_path_value_rule():
    with pytest.raises(ConfigError) as e:
        parse_system_file(HAND_CH2.replace('length = "800 mm"', 'length = "-0.2 m"'), "drive.toml")
    assert str(e.value) == "drive.toml: shafts[1].length: must be > 0, got -0.2 m"
    assert e.value.field == "shafts[1].length" and e.value.rule == "> 0"
    with pytest.raises(ConfigError, match=r"disks\[2\]\.mass: must be > 0, got -1 kg"):
        parse_system_file(HAND_CH2.replace('mass = "3750 g"', "mass = -1"), "drive.toml")
    with pytest.raises(ConfigError, match=r"shafts\[2\]: .*|shafts\[2\]\.mass_per_length: missing"):
        parse_system_file(HAND_CH2.replace(f"mass_per_length = {RHO * A}\n", ""), "drive.toml")


# -- fuzz: any value in any key gives a system or one InputError, never anything else --------------
_KEYS = ["length", "diameter", "mass", "position", "thickness", "com_offset", "stiffness", "helix_angle_deg", "radius", "right_bearing", "speed"]
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**30, max_value=10**30),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["45 mm", "-1 m", "nan m", "inf Pa", "3 kg", "1e400 m", "0 rpm", "tip", "rigid", "free", "2 *", "m", "1/0 m"]),
    st.lists(st.integers(), max_size=2),
)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    return str(v) if isinstance(v, int) else "[" + ", ".join(map(str, v)) + "]"


@settings(max_examples=150, deadline=None)
@given(key=st.sampled_from(_KEYS), value=_values, occurrence=st.integers(0, 3))
def test_fuzz_loader_never_crashes(key, value, occurrence):
    lines = preset_template("spur-ch2").splitlines()
    hits = [i for i, ln in enumerate(lines) if ln.split("=")[0].strip() == key]
    text = "\n".join(lines)
    if hits:
        i = hits[occurrence % len(hits)]
        lines[i] = f"{key} = {_toml_value(value)}"
        text = "\n".join(lines)
    else:
        text = f"{key} = {_toml_value(value)}\n" + text
    try:
        sf = parse_system_file(text, "fuzz.toml")
    except dd.InputError as e:
        msg = str(e)
        assert msg.startswith("fuzz.toml: ") and "\n" not in msg
        return
    for s in sf.system.shafts:
        assert all(math.isfinite(getattr(s, a)) and getattr(s, a) > 0 for a in ("length", "mass_per_length", "torsional_rigidity"))
    sp = sf.speed()
    assert sp is None or (math.isfinite(sp) and sp >= 0)


def test_loader_schema_covers_every_model_field():
    """A field added to a part must be readable from a system file (and written by system_toml)."""
    from dataclasses import fields

    from drivedyn import config
    from drivedyn.model import BearingCoefficients

    for cls, schema in ((dd.Shaft, config.SHAFT_KEYS), (dd.Disk, config.DISK_KEYS), (dd.GearMesh, config.MESH_KEYS),
                        (dd.BeltSpan, config.BELT_KEYS), (Bearing, {**config.BEARING_KEYS, "kind": None, "coefficients": None}),
                        (BearingCoefficients, {**config.COEFFICIENT_KEYS, "speeds_rpm": None})):  # fmt: skip
        missing = [f.name for f in fields(cls) if f.name not in schema]
        assert not missing, (cls.__name__, missing)
