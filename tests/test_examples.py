"""Every example in examples/ runs as a user runs it (a fresh process, another working directory),
exits 0 and writes the files it promises; the numbers it prints are checked where a closed form
or the dissertation gives them."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

OUTPUTS = {
    "campbell_custom.py": ["campbell_custom.png", "campbell_custom.csv"],
    "spur_veering.py": ["spur_veering.png", "spur_veering_energy.png", "spur_veering.csv"],
    "belt_tension.py": ["belt_tension.png", "belt_tension.csv"],
    "serpentine_runup.py": ["serpentine_runup.png", "serpentine_runup.csv"],
    "gear_train_modes.py": ["gear_train_modes.csv", "gear_train_energies.png", "gear_train_shapes.png"],
    "moving_belt.py": ["moving_belt.png", "moving_belt.csv"],
}


def _run(script: str, cwd: Path) -> subprocess.CompletedProcess:
    # one BLAS thread per example: the examples run two at a time, and small dense eigen-solves
    # only slow down when their threads compete for the cores
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, str(EXAMPLES / script)], cwd=cwd, env=env, capture_output=True, text=True, timeout=300, check=False)


@pytest.fixture(scope="module")
def ran(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    dirs = {s: tmp_path_factory.mktemp(s.removesuffix(".py")) for s in OUTPUTS}
    with ThreadPoolExecutor(max_workers=2) as pool:
        procs = dict(zip(OUTPUTS, pool.map(lambda s: _run(s, dirs[s]), OUTPUTS)))
    return {s: (procs[s], dirs[s]) for s in OUTPUTS}


def test_every_example_is_listed():
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert scripts == sorted(OUTPUTS), "add the new example (and its outputs) to OUTPUTS and examples/README.md"
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    for s in scripts:
        assert s in readme, s


@pytest.mark.parametrize("script", list(OUTPUTS))
def test_example_runs_and_writes_its_outputs(ran, script):
    proc, cwd = ran[script]
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    for name in OUTPUTS[script]:
        f = cwd / name
        assert f.is_file() and f.stat().st_size > 500, name
        if name.endswith(".png"):
            assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote " in proc.stdout


def _number(pattern: str, text: str) -> list[float]:
    m = re.search(pattern, text)
    assert m, (pattern, text[-2000:])
    return [float(g) for g in m.groups()]


def test_belt_tension_checks_by_hand_agree(ran):
    out = ran["belt_tension.py"][0].stdout
    hand, computed = _number(r"belt mode of rigid shafts .* = ([\d.]+) Hz; computed ([\d.]+) Hz", out)
    assert computed == pytest.approx(hand, rel=0.01) and computed < hand  # flexible shafts only lower it
    hand, computed = _number(r"low-frequency tension .* = ([\d.]+) N; computed ([\d.]+) N", out)
    assert computed == pytest.approx(hand, rel=1e-3)


def test_spur_veering_matches_fig_2_7(ran):
    out = ran["spur_veering.py"][0].stdout
    lo, hi = _number(r"exchange character over K1 = ([\d.]+) … ([\d.]+)", out)
    assert abs(lo - 1.40) < 0.1 and abs(hi - 2.02) < 0.15  # the dissertation: 1.40 … 2.02


def test_serpentine_flexibility_lowers_the_resonances(ran):
    out = ran["serpentine_runup.py"][0].stdout
    shifts = [float(x) for x in re.findall(r"resonance speed ([+-][\d.]+) %", out)]
    assert shifts and all(s < 0 for s in shifts), out  # compliant shafts soften the drive: every resonance moves down


def test_moving_belt_string_matches_the_closed_form(ran):
    out = ran["moving_belt.py"][0].stdout
    (err,) = _number(r"discretised vs exact, largest relative difference ([\d.e+-]+)", out)
    assert err < 1e-9
    rpm, ours, string = _number(r"critical crankshaft speed \(belt speed = c\) (\d+) rpm; lowest span mode at rest ([\d.]+) Hz \(fixed-end string of the longest span: ([\d.]+) Hz\)", out)
    assert rpm == pytest.approx(8053, abs=1) and ours == pytest.approx(string, rel=2e-3)
