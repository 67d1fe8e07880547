"""Campbell diagram: units, frequency limit, order lines, critical-speed table, API 684 bands, log-dec colours.

A synthetic result (known branches, critical speeds and damping) keeps the checks independent of the solver;
one real result checks the plot reads what ``campbell`` returns.
"""

import dataclasses
import math
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.collections import LineCollection

from drivedyn.plot.campbell import api684_margins, frequency_limit, log_decrements, plot_campbell
from drivedyn.plot.labels import overlapping_labels
from drivedyn.study.campbell import CriticalSpeed
from drivedyn.study.tracking import _branch_arrays

T = 1e-3  # s per dimensionless time unit


class FakeCampbell(SimpleNamespace):
    """The attributes of a CampbellResult the plots read, with branches chosen by hand."""

    def tracked(self, values):
        return _branch_arrays(self.labels, np.asarray(values))


def fake(zeta=None, top_mode_hz=(900.0, 640.0)):
    rpm = np.linspace(0, 6000, 31)
    omega_rad = rpm * 2 * math.pi / 60
    base_hz = np.array([0.0, 80.0, 120.0, 300.0, 310.0, 500.0])
    f_hz = np.tile(base_hz, (rpm.size, 1))
    f_hz[:, 3] -= rpm / 6000 * 40  # backward
    f_hz[:, 4] += rpm / 6000 * 40  # forward
    f_hz[:, 5] = np.linspace(*top_mode_hz, rpm.size)  # the top of the set falls: above 640 Hz it may miss modes
    w = 2 * math.pi * f_hz * T
    z = np.zeros_like(w) if zeta is None else np.broadcast_to(zeta, w.shape)
    lam = -z * w + 1j * w * np.sqrt(1 - z**2)
    whirl = np.full(w.shape, None, dtype=object)
    whirl[1:, 3], whirl[1:, 4] = "backward", "forward"
    scales = SimpleNamespace(
        time=T, frequency_hz=lambda o: np.asarray(o) / T / (2 * math.pi), speed_rad_s=lambda s: np.asarray(s) / T
    )
    system = SimpleNamespace(name="fake drive", speed_ratios=lambda: [1.0, -0.5])
    drive = SimpleNamespace(formulation="inertial", system=system, scales=scales)
    crit = []
    for mode, f in ((2, 80.0), (3, 120.0)):  # 1× of shaft 1 crosses the flat branches at 60·f rpm
        crit.append(CriticalSpeed(f * 2 * math.pi * T, 60 * f, f * 2 * math.pi * T, f, "1x", 1, mode, mode, "forward"))
    return FakeCampbell(
        drive=drive, speeds_dimensionless=omega_rad * T, speeds_rpm=rpm, eigenvalues=lam, frequencies_dimensionless=np.abs(lam.imag),
        frequencies_hz=np.abs(lam.imag) / T / (2 * math.pi), growth_rates_dimensionless=lam.real, rigid=np.array([True] + [False] * 5),
        count=6, labels=np.tile(np.arange(1, 7), (rpm.size, 1)), whirl=whirl, unstable_ranges=[], critical_speeds=crit, teeth=None,
    )  # fmt: skip


def test_api684_margins_follow_the_standard_formulas():
    assert api684_margins() == (0.16, 0.26)  # AF unknown: the limits 16 % below, 26 % above
    assert api684_margins(2.4) is None  # AF < 2.5: no margin required
    below, above = api684_margins(3.5)  # 17·(1 − 1/2) = 8.5 %, 10 + 8.5 = 18.5 %
    assert below == pytest.approx(0.085) and above == pytest.approx(0.185)


def test_log_decrement_from_eigenvalues_matches_the_closed_form():
    r = fake(zeta=0.05)
    d = log_decrements(r)
    assert np.allclose(d[:, 1:], 2 * math.pi * 0.05 / math.sqrt(1 - 0.05**2))
    assert np.isnan(d[:, 0]).all()  # the rigid rotation has no frequency


def test_default_frequency_limit_is_capped_by_the_computed_set():
    r = fake()
    # 1.25 × the top line (1× shaft 1 at 6000 rpm = 100 Hz) is 125 Hz, but the default shows the lowest six
    # elastic branches (here all five, the top one reaching 900 Hz), capped at the top of the set (640 Hz) + 2 %
    assert frequency_limit(r) == pytest.approx(1.02 * 640.0)
    assert frequency_limit(r, orders=(1, 20)) == pytest.approx(1.02 * 640.0)  # 2500 Hz: the set caps it too
    # asking for the top modes: their highest frequency (+5 %), but never above the top of the set (640 Hz) + 2 %
    assert frequency_limit(r, modes=[4, 5, 6]) == pytest.approx(1.02 * 640.0)
    assert frequency_limit(r, modes=[4, 5]) == pytest.approx(1.05 * 350.0)
    assert frequency_limit(r, dimensionless=True) == pytest.approx(1.02 * 640.0 * 2 * math.pi * T)


def test_separation_margin_follows_each_critical_speeds_amplification_factor():
    """API 684: AF = π/δ from the crossing mode's log decrement sets the margin that critical must clear."""
    from drivedyn.plot.campbell import critical_speed_rows

    r = fake()
    c = r.critical_speeds[0]  # 4800 rpm, 80 Hz
    r.critical_speeds = [dataclasses.replace(c, log_decrement=math.pi / 3.5),  # AF = 3.5: 8.5 % below, 18.5 % above
                         dataclasses.replace(r.critical_speeds[1], speed_rpm=5900.0, log_decrement=math.pi / 2.0)]  # AF 2: none
    rows = critical_speed_rows(r, operating_speed=5200.0)
    assert [round(x["af"], 9) for x in rows] == [3.5, 2.0]
    assert rows[0]["required"] == pytest.approx(0.085) and rows[0]["margin"] == pytest.approx(400 / 5200)
    assert rows[0]["clear"] is False  # 7.7 % < 8.5 %
    assert rows[1]["required"] == 0.0 and rows[1]["clear"] is True  # AF < 2.5: critically damped, no margin needed
    undamped = critical_speed_rows(fake(), operating_speed=5200.0)[0]
    assert math.isinf(undamped["af"]) and undamped["required"] == pytest.approx(0.16)


def test_campbell_in_rpm_and_hz_with_operating_speed_bands_and_table(tmp_path):
    r = fake()
    fig = plot_campbell(r, tmp_path / "c.png", modes=[2, 3, 4, 5, 6], operating_speed=5000.0)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "shaft-1 speed (rpm)" and ax.get_ylabel() == "natural frequency (Hz)"
    assert ax.get_ylim()[1] == pytest.approx(1.02 * 640.0)
    # the API 684 bands: 16 % below and 26 % above the operating speed
    spans = sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches)
    assert spans[0] == pytest.approx((4200.0, 5000.0)) and spans[1] == pytest.approx((5000.0, 6300.0))
    # critical speeds 4800 and 7200 rpm: 4800 is 4 % below 5000 (required 16 %): inside; the table says so
    table = fig.axes[1].tables[0]
    rows = {}
    for (i, j), cell in table.get_celld().items():
        rows.setdefault(i, {})[j] = cell.get_text().get_text()
    body = [[rows[i][j] for j in sorted(rows[i])] for i in sorted(rows) if i > 0]
    assert body[0][:3] == ["1", "4800", "80"] and body[0][-3:] == ["4", "16", "INSIDE"]
    assert len(body) == 1  # the 7200 rpm critical lies beyond the speeds drawn
    # no branch drawn above the top of the computed set, and the order lines are labelled
    for lc in ax.collections:
        if isinstance(lc, LineCollection):
            for seg in lc.get_segments():
                assert seg[:, 1].max() <= 640.0 * (1 + 1e-9)
    texts = [t.get_text() for t in ax.texts]
    assert "1×" in texts and "1× shaft 2" in texts and "1" in texts
    assert overlapping_labels(fig) == []
    assert (tmp_path / "c.png").stat().st_size > 10_000


def test_campbell_dimensionless_on_request_and_coloured_by_log_decrement():
    r = fake()
    delta = np.tile(np.linspace(0.3, -0.05, 31)[:, None], (1, 6))
    fig = plot_campbell(r, None, dimensionless=True, color_by="log_decrement", log_decrement=delta, orders=(1, 2))
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("dimensionless speed") and ax.get_ylabel().startswith("dimensionless natural")
    colored = [lc for lc in ax.collections if isinstance(lc, LineCollection) and lc.get_array() is not None]
    seg_mean = 0.5 * (delta[1:, 1] + delta[:-1, 1])
    assert np.allclose(colored[0].get_array(), seg_mean)  # each segment shows its mean log decrement
    assert any(a.get_ylabel() == "logarithmic decrement δ" for a in fig.axes)
    assert {"2×", "1× = 2× shaft 2"} <= {t.get_text() for t in ax.texts}  # coincident lines drawn and named once
    assert overlapping_labels(fig) == []


def test_campbell_refuses_an_unknown_colouring():
    from drivedyn.errors import InputError

    with pytest.raises(InputError, match="color_by"):
        plot_campbell(fake(), None, color_by="speed")


def test_real_campbell_result_plots_without_overprinting():
    from drivedyn.analysis import Drive
    from drivedyn.presets import get_preset
    from drivedyn.study.campbell import campbell

    r = campbell(Drive(get_preset("helical-ch3").build()), np.linspace(0, 0.4, 7), 8, teeth=20)
    fig = plot_campbell(r, None, operating_speed=float(r.speeds_rpm[3]))
    assert overlapping_labels(fig) == []
    assert "mesh 20×" in [t.get_text() for t in fig.axes[0].texts]


def test_init_helical_campbell_shows_six_branches_drawn_unsnapped(tmp_path):
    """The realistic helical template (modes from 724 Hz, 1× lines below 100 Hz) must not show one branch alone."""
    import drivedyn as dd
    from drivedyn.study.campbell import campbell, speeds_from_rpm
    from drivedyn.templates import TEMPLATES

    path = tmp_path / "helical.toml"
    path.write_text(TEMPLATES["helical"], encoding="utf-8")
    drive = dd.load(str(path))
    r = campbell(drive, speeds_from_rpm(drive, np.linspace(0, 6000, 13)), 20)
    fig = plot_campbell(r, None)
    ax = fig.axes[0]
    top = ax.get_ylim()[1]
    shown = [b for b in range(2, r.count + 1) if r.tracked(r.frequencies_hz)[:, b - 1].min() < top]
    assert len(shown) >= 6, (top, shown)
    curves = [lc for lc in ax.collections if isinstance(lc, LineCollection)]
    assert curves and all(lc.get_snap() is False for lc in curves)  # no one-pixel steps at the segment joins
    assert overlapping_labels(fig) == []


def test_log_decrement_round_off_is_not_painted_unstable():
    """An undamped mode's δ is ~1e-11 either side of 0: the colours must say δ = 0, not a diverging unstable map."""
    import matplotlib.colors as mcolors

    from drivedyn.plot.campbell import _delta_norm

    norm, _ = _delta_norm(np.array([[-3e-11, 2e-11], [0.0, 1e-12]]))
    assert not isinstance(norm, mcolors.TwoSlopeNorm) and (norm.vmin, norm.vmax) == (0.0, 0.1)
    norm, _ = _delta_norm(np.array([-0.05, 0.2]))  # a real instability keeps the map centred on δ = 0
    assert isinstance(norm, mcolors.TwoSlopeNorm) and norm.vcenter == 0.0
