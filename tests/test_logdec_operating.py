"""`logdec --operating-speed`: the API 617 level-I check (log decrement >= 0.1) made at the operating range.

Closed form (tests/test_shaft_damping.py): a pinned–pinned shaft with internal damping β_i and
stationary α; its forward mode's log decrement falls with speed, so the least log decrement in a range
is at the range's top, solved there even when the map's speeds do not include it.
"""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from test_shaft_damping import W1, pinned

from drivedyn.cli import main
from drivedyn.config import system_toml
from drivedyn.logdec import API617_MIN_LOG_DEC, logdec_map

ALPHA, BETA_I = 20.0, 5e-5  # forward log decrement 0.2 at rest, 0.1 at 6000 rpm, unstable above 12080 rpm


def forward_logdec(rpm: float) -> float:
    """r̈ + (α + β_i·ω²)·ṙ + ω²·(1 − i·Ω·β_i)·r = 0 (r = u + i·v): the forward root is the one with Im λ > 0."""
    roots = np.roots([1.0, ALPHA + BETA_I * W1**2, W1**2 * (1 - 1j * rpm * math.pi / 30 * BETA_I)])
    lam = roots[np.argmax(roots.imag)]
    return -2 * math.pi * lam.real / lam.imag


@pytest.mark.parametrize("operating", [(2000.0, 4500.0), (5000.0, 8500.0), 3000.0, (5000.0, 10000.0)])
def test_least_log_decrement_in_the_operating_range_is_the_closed_form_at_its_top(operating):
    drive = pinned(internal_damping=BETA_I, rayleigh_alpha=ALPHA)
    m = logdec_map(drive, np.linspace(0.0, 20000.0, 5), 2, operating_rpm=operating)  # map speeds 0, 5000, 10000, ...
    top = operating if np.isscalar(operating) else operating[1]
    exact = forward_logdec(top)
    a = m.api617
    assert a["speed_rpm"] == top and a["whirl"] == "forward" and a["mode"] == 2
    assert a["min_log_decrement"] == pytest.approx(exact, rel=1e-8)
    assert a["required"] == API617_MIN_LOG_DEC and a["pass"] == (exact >= API617_MIN_LOG_DEC)
    assert m.speeds_rpm.size == 5  # the map itself is what was asked


def test_logdec_command_operating_speed(tmp_path):
    drive = pinned(internal_damping=BETA_I, rayleigh_alpha=ALPHA)
    path = tmp_path / "shaft.toml"
    path.write_text(system_toml(drive.system))
    args = ["logdec", str(path), "--speeds", "0:20000:5 rpm", "--modes", "2"]
    assert forward_logdec(4500.0) >= 0.1 > forward_logdec(8500.0)  # one range passes, the other fails
    for rng, word in (("2000,4500 rpm", "pass"), ("5000:8500 rpm", "FAIL")):
        r = CliRunner().invoke(main, [*args, "--operating-speed", rng])
        assert r.exit_code == 0, r.output
        last = r.output.strip().splitlines()[-1]
        assert last.startswith("API 617 level I at the operating speed") and last.endswith(f">= 0.1: {word}"), last
    r = CliRunner().invoke(main, [*args, "--operating-speed", "2000,4500 rpm", "--json"])
    out = json.loads(r.output)
    assert out["operating_speed_rpm"] == [2000.0, 4500.0]
    assert out["api617"]["min_log_decrement"] == pytest.approx(forward_logdec(4500.0), rel=1e-8)
    for bad in ("6500,4000 rpm", "0 rpm", "1,2,3 rpm", "3000 Hz"):
        r = CliRunner().invoke(main, [*args, "--operating-speed", bad])
        assert r.exit_code == 2 and "--operating-speed" in r.output and "Traceback" not in r.output, r.output
