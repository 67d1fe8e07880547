"""Label placement: no overprinting (checked on rendered boxes), anchors kept, leaders when moved."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.text import Text

from drivedyn.plot.labels import overlapping_labels, place_labels


def _boxes(fig, artists):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return [Text.get_window_extent(a, r) for a in artists]  # the glyphs, not the leader line


def test_overlapping_labels_finds_overprinted_texts_and_crowded_ticks():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    assert overlapping_labels(fig) == []  # matplotlib's own layout does not overprint
    a = ax.text(0.5, 0.5, "AAAA")
    b = ax.text(0.5, 0.5, "BBBB")
    assert overlapping_labels(fig) == [(a, b)]
    a.set_visible(False)
    assert overlapping_labels(fig) == []  # hidden texts are not rendered, so never reported
    ax.set_xticks(np.linspace(0, 1, 60))  # 60 tick labels on 5 inches cannot fit
    pairs = overlapping_labels(fig)
    assert pairs and all(p in ax.get_xticklabels() for pair in pairs for p in pair)
    plt.close(fig)


def test_ticks_outside_the_view_are_not_counted():
    fig, ax = plt.subplots()
    ax.plot([0, 10], [0, 10])
    ax.set_xticks(np.arange(0, 11))
    ax.set_xlim(0, 5)  # ticks 6..10 keep labels that are never drawn
    ax.text(8, 1, "outside", clip_on=True)
    assert overlapping_labels(fig) == []
    plt.close(fig)


@pytest.mark.parametrize("dpi", [72, 110, 200])
def test_crowded_anchors_get_free_places_inside_the_axes(dpi):
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=dpi, constrained_layout=True)
    x = np.linspace(0, 10, 200)
    for k in range(1, 6):
        ax.plot(x, k * x, lw=1)
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 60)
    ax.set_title("a title")
    ax.legend([f"{k}×" for k in range(1, 6)], loc="upper left")
    rng = np.random.default_rng(3)
    pts = np.column_stack([5 + 0.3 * rng.standard_normal(14), 20 + 2 * rng.standard_normal(14)])
    pts[0] = (0.05, 0.5)  # in a corner, against the tick labels
    pts[1] = (9.95, 59.5)
    labels = place_labels(ax, pts, [f"mode {i + 1}" for i in range(len(pts))])
    assert len(labels) == len(pts)
    assert overlapping_labels(fig) == []
    frame = ax.get_window_extent(fig.canvas.get_renderer())
    for label, box in zip(labels, _boxes(fig, labels)):
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
        ax_, ay_ = ax.transData.transform(label.xy)
        gap = np.hypot(max(box.x0 - ax_, 0, ax_ - box.x1), max(box.y0 - ay_, 0, ay_ - box.y1)) * 72 / fig.dpi
        assert gap < 140  # points from the anchor to the label's nearest edge
        assert (label.arrow_patch is not None) == (gap > 11.9), label.get_text()  # a leader exactly when moved
    # saved at another dpi the offsets (in points) scale with the fonts, so nothing starts to overprint
    fig.set_dpi(2 * dpi)
    assert overlapping_labels(fig) == []
    plt.close(fig)


def test_a_lone_label_stays_next_to_its_anchor_and_off_the_line():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    (label,) = place_labels(ax, [(0.5, 0.5)], ["A"])
    assert label.arrow_patch is None and np.hypot(*label.xyann) < 15
    fig.canvas.draw()
    box = label.get_window_extent(fig.canvas.get_renderer())
    xy = ax.transData.transform(np.column_stack([np.linspace(0, 1, 400)] * 2))
    inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
    assert not inside.any()  # placed beside the diagonal, not on it
    plt.close(fig)


def test_anchors_outside_the_view_give_invisible_labels_and_lengths_must_agree():
    fig, ax = plt.subplots()
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    a, b, c = place_labels(ax, [(0.5, 0.5), (2.0, 0.5), (np.nan, 0.1)], ["in", "out", "nan"])
    assert a.get_visible() and not b.get_visible() and not c.get_visible()
    with pytest.raises(ValueError, match="2 points but 1 texts"):
        place_labels(ax, [(0, 0), (1, 1)], ["x"])
    plt.close(fig)
