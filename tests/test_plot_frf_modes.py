"""FRF (one axis per unit, dB or linear, phase, markers) and mode shapes on one physical scale."""

import math

import matplotlib

matplotlib.use("Agg")

from pathlib import Path

import numpy as np
import pytest

from drivedyn.analysis import Response
from drivedyn.plot.labels import overlapping_labels
from drivedyn.plot.response import plot_frf

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _sdof():
    """A one-degree-of-freedom receptance H = 1/(k − mω² + icω) (m/N) with its force and a twist, in SI."""
    f = np.linspace(1.0, 400.0, 800)
    w = 2 * math.pi * f
    k, m, zeta = 4e6, 1.0, 0.02
    c = 2 * zeta * math.sqrt(k * m)
    h = 1 / (k - m * w**2 + 1j * c * w)
    outputs = {"deflection": 10.0 * h, "force": 10.0 * h * k, "twist": 10.0 * h / 0.05}
    units = {"deflection": "m", "force": "N", "twist": "rad"}
    fn = math.sqrt(k / m) / (2 * math.pi)
    return Response(frequencies_dimensionless=f, outputs=outputs, units=units, damping=zeta, hz_per_unit=1.0), h, fn


def test_frf_has_one_magnitude_axis_per_unit_and_a_phase_axis():
    r, h, fn = _sdof()
    fig = plot_frf(r, None, markers=[("mesh 1×", 150.0), ("2× mesh", 300.0), ("out of range", 900.0)])
    mag = fig.axes[:3]
    assert [a.get_ylabel() for a in mag] == ["dB re 1 µm", "dB re 1 N", "dB re 1 mrad"]
    assert fig.axes[3].get_ylabel() == "phase (°)" and fig.axes[3].get_xlabel() == "excitation frequency (Hz)"
    y = mag[0].get_lines()[0].get_ydata()
    assert np.allclose(y, 20 * np.log10(10 * np.abs(h) * 1e6))  # dB re 1 µm of the deflection
    j = int(np.argmax(y))
    assert abs(r.frequencies_dimensionless[j] - fn) < 1.0  # the peak sits at the natural frequency
    phase = fig.axes[3].get_lines()[0].get_ydata()
    assert np.allclose(phase, np.degrees(np.angle(h)))
    assert phase[0] == pytest.approx(0, abs=1) and phase[-1] == pytest.approx(-180, abs=5)  # below / above resonance
    for a in fig.axes:  # markers in range on every axis, the one out of range nowhere
        xs = sorted(
            {ln.get_xdata()[0] for ln in a.get_lines() if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]}
        )
        assert xs == [150.0, 300.0]
    assert {"mesh 1×", "2× mesh"} == {t.get_text() for t in mag[0].texts}
    assert overlapping_labels(fig) == []


def test_frf_linear_on_request_in_display_units():
    r, h, _ = _sdof()
    fig = plot_frf(r, None, outputs=["deflection", "twist"], db=False, phase=False)
    assert [a.get_ylabel() for a in fig.axes] == ["amplitude (µm)", "amplitude (mrad)"]
    assert np.allclose(fig.axes[0].get_lines()[0].get_ydata(), 10 * np.abs(h) * 1e6)
    assert np.allclose(fig.axes[1].get_lines()[0].get_ydata(), 10 * np.abs(h) / 0.05 * 1e3)
    assert overlapping_labels(fig) == []


def test_frf_refuses_an_unknown_output():
    from drivedyn.errors import InputError

    with pytest.raises(InputError, match="outputs"):
        plot_frf(_sdof()[0], None, outputs=["nope"])


@pytest.fixture(scope="module")
def spur_modes():
    from drivedyn.analysis import Drive
    from drivedyn.config import load_system_file

    sf = load_system_file(EXAMPLES / "spur_custom.toml")
    return Drive(sf.system).modes(8, 0.0)


def test_mode_shapes_share_one_physical_scale_in_mm(spur_modes):
    from drivedyn.plot.modeshape import mode_shape_lines, plot_mode_shapes

    m = spur_modes
    L = m.drive.scales.length
    for n in (2, 4, 6):
        lines = mode_shape_lines(m, n)
        # independently: the largest of |u|, |v| (m) and |R·θ| (m) over both shafts, from the library's fields
        raw = []
        for i, shaft in enumerate(m.drive.system.shafts, start=1):
            x = np.linspace(0, shaft.length, 241)
            r = max(d.radius for d in m.drive.system.disks_on(shaft.name))
            raw.append({f: np.real(m.field(n, i, f, x / L, dimensionless=True)) * (L if f != "theta" else r) for f in ("u", "v", "theta")})
        top = max(np.abs(v).max() for s in raw for v in s.values())
        for s, got in zip(raw, lines):
            assert np.allclose(got["v_mm"], s["v"] / top)  # 1 mm for the largest displacement of the mode
            assert np.allclose(got["u_mm"], s["u"] / top)
            assert np.allclose(got["torsion"], s["theta"] / top)
        assert max(
            max(np.abs(g["u_mm"]).max(), np.abs(g["v_mm"]).max(), np.abs(g["torsion"]).max()) for g in lines
        ) == pytest.approx(1.0)
    assert lines[0]["x_mm"][-1] == pytest.approx(400.0)  # stations in mm
    fig = plot_mode_shapes(m, [2, 3, 4])
    assert fig.axes[0].get_ylabel() == "displacement (mm)"
    assert fig.axes[0].get_title(loc="left") == f"mode 2 · {m.frequencies_hz[1]:.4g} Hz"
    assert {"pinion", "wheel"} <= {t.get_text() for a in fig.axes for t in a.texts}
    assert overlapping_labels(fig) == []


def test_energy_bars_and_api_plots_do_not_overprint(spur_modes):
    import matplotlib.pyplot as plt

    fig = spur_modes.plot()  # stacked strain-energy bars, mode number and Hz under each bar
    assert overlapping_labels(fig) == []
    plt.close(fig)
    r, _, _ = _sdof()
    fig = r.plot()
    assert overlapping_labels(fig) == [] and len(fig.axes) == 4  # three units and the phase
    plt.close(fig)


def test_mode_field_is_in_si_and_its_derivatives_per_metre(spur_modes):
    """Modes.field: u, v in m (the dimensionless field times L1), θ in rad; deriv=1 is d/dx in m (central differences)."""
    m = spur_modes
    L = m.drive.scales.length
    shaft = m.drive.system.shafts[0]
    x = np.linspace(0.05, 0.95, 7) * shaft.length
    for f in ("u", "v", "theta"):
        si = np.real(m.field(4, 1, f, x))
        dl = np.real(m.field(4, 1, f, x / L, dimensionless=True))
        np.testing.assert_allclose(si, dl * (L if f != "theta" else 1.0), rtol=1e-12, atol=1e-300)
        h = 1e-6 * shaft.length
        fd = (np.real(m.field(4, 1, f, x + h)) - np.real(m.field(4, 1, f, x - h))) / (2 * h)
        np.testing.assert_allclose(np.real(m.field(4, 1, f, x, deriv=1)), fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max())
