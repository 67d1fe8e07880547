"""Sweep plot: branches coloured by dominant energy, veerings marked at the closest approach, no overprinting."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from drivedyn.plot.labels import overlapping_labels
from drivedyn.plot.sweep import CATEGORY_COLORS, dominant_categories, plot_frequencies
from drivedyn.study.sweep import SweepResult
from drivedyn.study.tracking import Veering

G = 0.1  # half the minimum gap


def veering_pair() -> SweepResult:
    """Two branches of a two-level veering: f± = 2 ± sqrt(d² + g²), d = x − 1; the lower branch is mesh-dominated
    before the closest approach and torsion-dominated after it (and the upper one the other way round)."""
    x = np.linspace(0.0, 2.0, 21)
    d = x - 1.0
    r = np.sqrt(d**2 + G**2)
    f = np.column_stack([2 - r, 2 + r])
    lower_mesh = 0.5 * (1 - d / r)  # 1 → 0 across the veering
    fr = {"mesh": np.column_stack([lower_mesh, 1 - lower_mesh]), "torsion_1": np.column_stack([1 - lower_mesh, lower_mesh])}
    v = Veering((1, 2), 1.0, 2 * G, G, (0.6, 1.4), 1.0)
    return SweepResult("km", x, f, 10.0 * f, np.tile([1, 2], (x.size, 1)), fr, fr, [v], 1.0, system="pair",
                       rigid=np.zeros((x.size, 2), dtype=bool))  # fmt: skip


def test_dominant_category_changes_at_the_veering():
    r = veering_pair()
    dom = dominant_categories(r, 1)
    assert list(dom[:10]) == ["mesh"] * 10 and list(dom[11:]) == ["torsion_1"] * 10


def test_branches_coloured_by_energy_and_the_veering_marked_not_shaded(tmp_path):
    r = veering_pair()
    fig = plot_frequencies(r, title="pair", path=None)
    ax = fig.axes[0]
    assert ax.get_ylabel() == "natural frequency (Hz)"
    assert len(ax.patches) == 0  # no shaded bands
    lower = next(c for c in ax.collections if isinstance(c, LineCollection))
    cols = [mcolors.to_hex(c) for c in lower.get_colors()]
    assert cols[:10] == [CATEGORY_COLORS["mesh"]] * 10 and cols[-9:] == [CATEGORY_COLORS["torsion_1"]] * 9
    assert np.allclose(lower.get_segments()[0][:, 1], 10 * r.frequencies[:2, 0])  # in Hz
    # the veering: a bar at the closest approach spanning the gap (Hz)
    bars = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1] == 1.0]
    assert len(bars) == 1 and np.allclose(sorted(bars[0].get_ydata()), [10 * (2 - G), 10 * (2 + G)])
    assert "1↔2" in [t.get_text() for t in ax.texts]
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["mesh", "torsion 1", "veering: closest approach"]
    assert overlapping_labels(fig) == []
    plot_frequencies(r, path=tmp_path / "s.png", dimensionless=True)
    assert (tmp_path / "s.png").stat().st_size > 5000


def test_sweep_on_a_given_axes_and_dimensionless():
    r = veering_pair()
    fig, ax = plt.subplots()
    assert r.plot(ax) is None
    assert ax.get_ylabel() == "natural frequency (Hz)" and ax.get_legend() is not None
    fig2 = plot_frequencies(r, dimensionless=True)
    assert fig2.axes[0].get_ylabel() == "dimensionless natural frequency ω"
    assert overlapping_labels(fig) == [] and overlapping_labels(fig2) == []


def test_swept_parameter_is_labelled_with_its_unit():
    from drivedyn.plot.sweep import param_label

    assert param_label("shafts[1].diameter") == "shafts[1].diameter (m)"  # a file's key path: the key's SI unit
    assert param_label("meshes[1].stiffness") == "meshes[1].stiffness (N/m)"
    assert param_label("Im1") == "Im1 (kg·m²)"  # a preset symbol: its table's unit
    assert param_label("K1") == "K1"  # a dimensionless group has none
