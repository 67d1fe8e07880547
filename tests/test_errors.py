"""Every input error: exit code 2, one line on stderr naming the field, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest
from click.testing import CliRunner

from drivedyn.cli import main
from drivedyn.config import preset_template

SPUR = preset_template("spur-ch2")


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def assert_input_error(result, *fragments: str) -> str:
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr, result.exception)
    err = result.stderr
    assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err!r}"
    assert "Traceback" not in err and result.stdout == ""
    for f in fragments:
        assert f in err, f"{f!r} not in {err!r}"
    return err.strip()


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["modes", "spur-ch3"], ["SYSTEM", "did you mean 'spur-ch2'"]),
        (["modes", "no-such-file.toml"], ["SYSTEM", "no-such-file.toml"]),
        (["modes", "spur-ch2", "--set", "kmm=3"], ["--set kmm", "did you mean 'km'"]),
        (["modes", "spur-ch2", "--set", "km"], ["--set", "NAME=VALUE"]),
        (["modes", "spur-ch2", "--set", "km=nan"], ["--set km", "finite"]),
        (["modes", "spur-ch2", "--set", "E1=inf"], ["--set E1", "finite"]),
        (["modes", "spur-ch2", "--set", "km=60 kg"], ["--set km", "N/m"]),
        (["modes", "spur-ch2", "--count", "0"], ["--count"]),
        (["modes", "spur-ch2", "--count", "-3"], ["--count"]),
        (["modes", "spur-ch2", "--count", "two"], ["--count"]),
        (["modes", "helical-ch3", "--omega", "-0.1"], ["--omega", ">= 0"]),
        (["modes", "helical-ch3", "--omega", "nan"], ["--omega", "finite"]),
        (["modes", "helical-ch3", "--omega", "inf"], ["--omega", "finite"]),
        (["modes", "helical-ch3", "--rpm", "-100"], ["--rpm", ">= 0"]),
        (["modes", "helical-ch3", "--rpm", "100", "--omega", "0.1"], ["--rpm"]),
        (["modes", "helical-ch3", "--set", "beta_deg=46"], ["beta_deg", "[0, 45]"]),
        (["modes", "helical-ch3", "--set", "beta_deg=-1"], ["beta_deg", "[0, 45]"]),
        (["modes", "spur-ch2", "--set", "a=0.77"], ["--set a", "fits"]),
        (["modes", "spur-ch2", "--set", "b=0"], ["--set b", "> 0"]),
        (["modes", "spur-ch2", "--set", "L1=0"], ["--set L1", "length", "> 0"]),
        (["modes", "spur-ch2", "--set", "L2=-0.2"], ["--set L2", "> 0"]),
        (["modes", "spur-ch2", "--set", "d1=0"], ["--set d1", "diameter", "> 0"]),
        (["modes", "spur-ch2", "--set", "m2=-1"], ["--set m2", "mass", "> 0"]),
        (["modes", "spur-ch2", "--set", "km=0"], ["--set km", "stiffness", "> 0"]),
        (["modes", "spur-ch2", "--set", "E1=-5"], ["--set E1", "> 0"]),
        (["modes", "spur-ch2", "--set", "K8=-1"], ["--set K8", "> 0"]),
        (["modes", "belt-ch4", "--set", "kb=-1"], ["--set kb", ">= 0"]),
        (["modes", "spur-ch2", "--set", "L1=1e40"], ["--set L1", "magnitude"]),
        (["modes", "spur-ch2", "--set", "km=1e29"], ["meshes.mesh.stiffness", "cannot be solved"]),
        (["modes", "spur-ch2", "--bending", "0"], ["--bending"]),
        (["modes", "spur-ch2", "--formulation", "rotating"], ["--formulation"]),
        (["modes", "spur-ch2", "--no-such-option"], ["--no-such-option"]),
        (["modes"], ["SYSTEM"]),
        (["frobnicate"], ["frobnicate"]),
        (["init", "worm"], ["worm"]),
        (["check", "missing.toml"], ["SYSTEM", "missing.toml"]),
    ],
)
def test_command_line_errors(args, fragments):
    assert_input_error(run(*args), *fragments)


RESPONSE = ["response", "spur-ch2", "--frequencies", "160:250:5", "--damping", "0.02"]
BELT = ["response", "belt-ch4", "--frequencies", "0:0.5:5", "--damping", "0.04"]


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["response", "spur-ch2", "--frequencies", "1:2", "--damping", "0.02"], ["--frequencies"]),
        (["response", "spur-ch2", "--frequencies", "2:1:5", "--damping", "0.02"], ["--frequencies", "STOP >= START"]),
        (["response", "spur-ch2", "--frequencies", "-1:1:5", "--damping", "0.02"], ["--frequencies", ">= 0"]),
        (["response", "spur-ch2", "--frequencies", "0:nan:5", "--damping", "0.02"], ["--frequencies", "finite"]),
        (["response", "spur-ch2", "--frequencies", "0:1:0", "--damping", "0.02"], ["--frequencies", "N >= 2"]),
        (["response", "spur-ch2", "--frequencies", "0:1:5"], ["--damping"]),
        ([*RESPONSE[:-1], "0"], ["--damping", "(0, 1)"]),
        ([*RESPONSE[:-1], "1.5"], ["--damping"]),
        ([*RESPONSE[:-1], "nan"], ["--damping"]),
        ([*RESPONSE, "--amplitude", "nan"], ["--amplitude", "finite"]),
        ([*RESPONSE, "--amplitude", "3 kg"], ["--amplitude"]),
        ([*RESPONSE, "--modes", "20,x"], ["--modes"]),
        ([*RESPONSE, "--modes", "0,20"], ["--modes", ">= 1"]),
        ([*RESPONSE, "--modes", "20,9999"], ["modes", "9999"]),
        ([*RESPONSE, "--plot", "/no/such/dir/fig.png"], ["--plot", "directory"]),
        ([*RESPONSE, "--plot", "fig.xyz"], ["--plot", ".png"]),
        ([*RESPONSE, "--omega", "-1"], ["--omega"]),
        ([*BELT, "--force", "shaft=3"], ["--force shaft", "1..2"]),
        ([*BELT, "--force", "shaft=1.5"], ["--force shaft"]),
        ([*BELT, "--force", "x=1.5"], ["--force x", "[0, 1]"]),
        ([*BELT, "--force", "x=nan"], ["--force x", "finite"]),
        ([*BELT, "--force", "plane=diagonal"], ["--force plane", "coupled"]),
        ([*BELT, "--force", "shat=1"], ["--force shat", "did you mean 'shaft'"]),
        ([*BELT, "--force", "shaft"], ["--force", "KEY=VALUE"]),
        ([*RESPONSE, "--mesh", "msh"], ["--mesh", "did you mean 'mesh'"]),
        ([*BELT, "--mesh", "mesh"], ["--mesh", "gear meshes []"]),
    ],
)
def test_response_errors(args, fragments):
    assert_input_error(run(*args), *fragments)


def _file(tmp_path, text: str, name: str = "drive.toml") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _edit(old: str, new: str, count: int = 1) -> str:
    assert old in SPUR
    return SPUR.replace(old, new, count)


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("name = \n", ["drive.toml", "invalid TOML", "line 1"]),
        (_edit('name = "spur-ch2"', 'name = "spur-ch2"\nformulaton = "inertial"'), ["formulaton", "unknown key", "did you mean 'formulation'"]),
        (_edit("length =", "lenght ="), ["shafts[1].lenght", "did you mean 'length'"]),
        (_edit('length = "0.8 m"', 'length = "-0.2 m"'), ["drive.toml: shafts[1].length: must be > 0, got -0.2 m"]),
        (_edit('length = "1 m"', "length = 0"), ["shafts[2].length", "> 0", "got 0 m"]),
        (_edit('diameter = "45 mm"', 'diameter = "0 mm"'), ["shafts[1].diameter", "> 0"]),
        (_edit('diameter = "45 mm"', 'diameter = "45 kg"'), ["shafts[1].diameter", "quantity in m", "45 kg"]),
        (_edit('diameter = "45 mm"', 'diameter = "45 mmm"'), ["shafts[1].diameter"]),
        (_edit('mass = "3 kg"', "mass = nan"), ["disks[1].mass", "finite"]),
        (_edit('mass = "3 kg"', "mass = -3"), ["disks[1].mass", "> 0", "-3 kg"]),
        (_edit('mass = "3 kg"', "mass = true"), ["disks[1].mass"]),
        (_edit('stiffness = "47 N/m"', 'stiffness = "-1 MN/m"'), ["meshes[1].stiffness", "> 0"]),
        (_edit("helix_angle_deg = 0", "helix_angle_deg = 60"), ["meshes[1].helix_angle_deg", "[0, 45]"]),
        (_edit("helix_angle_deg = 0", 'helix_angle_deg = "1 rad"'), ["meshes[1].helix_angle_deg", "[0, 45]"]),
        (_edit('position = "0.38 m"', 'position = "0.79 m"'), ["disks[1].position", "fits"]),
        (_edit('position = "0.38 m"', 'position = "tip"'), ["disks[1].position", "free right end"]),
        (_edit('shaft = "shaft1"', 'shaft = "shaft_1"'), ["disks[1].shaft", "did you mean 'shaft1'"]),
        (_edit('disk_2 = "gear2"', 'disk_2 = "gear1"'), ["meshes[1]", "different shafts"]),
        (_edit('disk_2 = "gear2"', 'disk_2 = "gear3"'), ["meshes[1].disk_2", "gear3"]),
        (_edit('com_offset = "20 mm"', 'com_offset = "50 mm"'), ["disks[1].com_offset", "thickness"]),
        (_edit('youngs_modulus = "50 kPa"', '# youngs_modulus = "50 kPa"'), ["shafts[1].youngs_modulus", "missing"]),
        (_edit('name = "spur-ch2"', 'name = "spur-ch2"\nspeed = "-100 rpm"'), ["speed", ">= 0", "-100 rpm"]),
        (_edit('name = "spur-ch2"', 'name = "spur-ch2"\nspeed = "50 Hz"'), ["speed", "Hz is ambiguous"]),
        (_edit('name = "spur-ch2"', 'name = "spur-ch2"\nomega = inf'), ["omega", "finite"]),
        (SPUR + "[basis]\nbending = 0\n", ["basis.bending", "[1, 60]"]),
        (SPUR + "[basis]\nbendin = 10\n", ["basis.bendin", "did you mean 'bending'"]),
        (_edit('right_bearing = "rigid"', 'right_bearing = "loose"'), ["shafts[1].right_bearing", "rigid"]),
        (_edit('right_bearing = "rigid"', 'right_bearing = { stifness = "1 N/m" }'), ["shafts[1].right_bearing.stifness", "did you mean 'stiffness'"]),
        ('preset = "spur-ch3"\n', ["preset", "did you mean 'spur-ch2'"]),
        ('preset = "spur-ch2"\n[set]\nkmm = 3\n', ["set.kmm", "did you mean 'km'"]),
        ('preset = "spur-ch2"\n[set]\na = "0.79 m"\n', ["set.a", "fits"]),
        ('preset = "spur-ch2"\n[set]\nkm = "47 kg"\n', ["set.km", "N/m"]),
        ('preset = "spur-ch2"\n[[shafts]]\nlength = 1\n', ["shafts", "not allowed"]),
        ("shafts = 3\n", ["shafts", "array of tables"]),
        ("", ["shafts", "missing"]),
    ],
    ids=lambda v: "|".join(v) if isinstance(v, list) else "file",
)
def test_system_file_errors(tmp_path, text, fragments):  # ids: the expected fragments
    path = _file(tmp_path, text)
    assert_input_error(run("check", path), *fragments)


def test_file_errors_also_stop_modes(tmp_path):
    path = _file(tmp_path, _edit('length = "0.8 m"', 'length = "-0.2 m"'))
    err = assert_input_error(run("modes", path, "--count", "3"))
    assert err == "drivedyn: error: drive.toml: shafts[1].length: must be > 0, got -0.2 m"


def test_set_key_path_on_a_parts_file(tmp_path):
    path = _file(tmp_path, SPUR)
    assert_input_error(run("modes", path, "--set", "shafts[3].length=1"), "shafts[3].length", "shafts has 2")
    assert_input_error(run("modes", path, "--set", "shafts[1].lenght=1"), "shafts[1].lenght", "did you mean 'length'")
    assert_input_error(run("modes", path, "--set", "shafts[1].length=-1"), "shafts[1].length", "> 0")


def test_installed_entry_point_reports_one_line():
    """The real console script (not CliRunner): exit 2, one stderr line, no traceback."""
    exe = [sys.executable, "-c", "import sys; from drivedyn.cli import main; sys.argv[0] = 'drivedyn'; main()"]
    proc = subprocess.run([*exe, "modes", "spur-ch2", "--set", "a=0.79"], capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "--set a" in proc.stderr


# -- fuzz: random option values give a result or one input-error line, never a traceback or a NaN --------
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

_texts = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-5, 200).map(str),
    st.sampled_from(["", "nan", "-inf", "1e400", "3 mm", "2 kg", "0x10", "1,2", "=", "1e-320", "  7 "]),
    st.text(max_size=6),
)
_names = st.sampled_from(["km", "kb", "a", "L1", "d2", "m1", "Icy2", "E1", "beta_deg", "K1", "K8", "KT", "C", "zz", ""])
_option = st.one_of(
    st.tuples(st.just("--set"), st.builds(lambda n, v: f"{n}={v}", _names, _texts)),
    st.tuples(st.sampled_from(["--omega", "--rpm", "--count", "--bending", "--torsion", "--formulation"]), _texts),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(system=st.sampled_from(["spur-ch2", "helical-ch3", "belt-ch4"]), options=st.lists(_option, max_size=3))
@example(system="spur-ch2", options=[("--set", "L1=21"), ("--count", "55")])  # a warning line before the error
def test_fuzz_modes_arguments(system, options):
    args = ["modes", system, "--bending", "6", "--torsion", "4", "--count", "4"]
    for opt, value in options:
        args += [opt, value]
    result = run(*args, "--json")
    if result.exit_code == 0:
        doc = __import__("json").loads(result.stdout)  # valid JSON: no NaN or infinity slipped out
        assert all(m["frequency_dimensionless"] >= 0 for m in doc["modes"])
        return
    assert result.exit_code == 2, (args, result.exit_code, result.exception)
    # one error line; a plausibility warning about an input (e.g. `--set L1=21` read as 21 m) may precede it
    errors = [ln for ln in result.stderr.splitlines() if not ln.startswith("warning:")]
    assert len(errors) == 1 and "error:" in errors[0] and "Traceback" not in result.stderr, result.stderr
    assert "Out of range float" not in result.stderr, "a NaN result reported as an input error"
