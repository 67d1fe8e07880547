"""Labels that never overprint: placement beside data anchors, and a check that finds overprinting.

:func:`place_labels` puts each label at the nearest free spot around its anchor: candidate offsets on
rings of growing radius, the first (cheapest) one whose box stays inside the axes and clear of the tick
labels, the other texts of the figure and the labels already placed; among the free spots it prefers
those that cover fewer plotted points. A label moved off its anchor gets a thin leader line. The search is
deterministic and greedy (a fixed candidate set rather than adjustText's force iteration), so a free spot,
when one exists on the rings, is guaranteed to be used.

:func:`overlapping_labels` draws the figure once and reports every pair of texts whose rendered boxes
intersect — the check the plot tests run on each figure kind.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from contextlib import contextmanager

import numpy as np
from matplotlib.collections import Collection
from matplotlib.lines import Line2D
from matplotlib.text import Annotation, Text

__all__ = ["overlapping_labels", "place_labels"]

_DRAW_LOCK = threading.Lock()


@contextmanager
def _recording_texts():
    """Collect, in drawing order, the non-empty visible texts a draw really renders.

    Recording at draw time is the one reliable way to know which tick labels exist (ticks outside the view
    keep stale labels that are never drawn) and which annotations were clipped away.
    """
    drawn: list[Text] = []
    original = Text.draw

    def draw(self, renderer):
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append(self)

    with _DRAW_LOCK:
        Text.draw = draw
        try:
            yield drawn
        finally:
            Text.draw = original


def _drawn_texts(fig) -> tuple[list[Text], object]:
    if not hasattr(fig.canvas, "get_renderer"):  # a closed (saved) figure keeps only a base canvas
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    with _recording_texts() as drawn:
        fig.canvas.draw()
    seen: set[int] = set()
    unique = [t for t in drawn if not (id(t) in seen or seen.add(id(t)))]
    return unique, fig.canvas.get_renderer()


def _box(text: Text, renderer) -> np.ndarray:
    """The box of the glyphs only: an annotation's own extent would include its leader line."""
    if isinstance(text, Annotation):
        text.update_positions(renderer)
    b = Text.get_window_extent(text, renderer)
    return np.array([b.x0, b.y0, b.x1, b.y1])


def _overlap(a: np.ndarray, b: np.ndarray, tol: float = 0.0) -> bool:
    return min(a[2], b[2]) - max(a[0], b[0]) > tol and min(a[3], b[3]) - max(a[1], b[1]) > tol


def overlapping_labels(fig, *, tol: float = 0.5) -> list[tuple[Text, Text]]:
    """Pairs of visible texts (labels, tick labels, titles, legend texts) whose rendered boxes overlap.

    The figure is drawn once (its layout becomes final); boxes are compared in display pixels and count as
    overlapping when they share more than ``tol`` pixels in both directions.
    """
    texts, renderer = _drawn_texts(fig)
    boxes = [_box(t, renderer) for t in texts]
    return [
        (texts[i], texts[j]) for i in range(len(texts)) for j in range(i + 1, len(texts)) if _overlap(boxes[i], boxes[j], tol)
    ]


def _data_points(ax, step_px: float = 3.0) -> np.ndarray:
    """The axes' plotted lines and markers as display points, segments resampled every ``step_px``."""
    pts = []
    for line in ax.get_lines():
        if not line.get_visible() or not isinstance(line, Line2D):
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
        pts.append(_resample(xy, step_px))
    for coll in ax.collections:
        if not coll.get_visible() or not isinstance(coll, Collection):
            continue
        for path in coll.get_paths():  # line collections: the segments; scatter: the offsets below
            if len(path.vertices) > 1:
                pts.append(_resample(coll.get_transform().transform(path.vertices), step_px))
        offsets = coll.get_offsets()
        if len(offsets) and len(coll.get_paths()) <= 1:
            pts.append(coll.get_offset_transform().transform(np.asarray(offsets, float)))
    pts = [p for p in pts if len(p)]
    if not pts:
        return np.empty((0, 2))
    allp = np.concatenate(pts)
    return allp[np.isfinite(allp).all(axis=1)]


def _resample(xy: np.ndarray, step: float) -> np.ndarray:
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) < 2:
        return xy
    seg = np.diff(xy, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step)).astype(int)
    n = np.minimum(n, 2000)  # a segment far outside the view must not explode the sample count
    t = np.concatenate([np.arange(k) / k for k in n])
    i = np.repeat(np.arange(len(seg)), n)
    return np.vstack([xy[i] + seg[i] * t[:, None], xy[-1:]])


# ring radii (points) and directions; the first ring hugs the anchor so an unmoved label needs no leader
_RADII_PT = (2.0, 6.0, 12.0, 20.0, 30.0, 44.0, 60.0, 80.0, 105.0, 135.0)
_GAP_PT = 1.5  # clear space around a label, so that neighbours never read as one ("3" "2" as "32")
_LEADER_FROM_PT = 12.0  # labels this far from their anchor (or farther) get a leader line
_ANGLES = np.deg2rad([45, 135, -45, -135, 0, 180, 90, -90, 22.5, 157.5, -22.5, -157.5, 67.5, 112.5, -67.5, -112.5])


def place_labels(
    ax,
    points: Sequence[tuple[float, float]] | np.ndarray,
    texts: Iterable[str],
    *,
    leader_color: str = "0.45",
    avoid_data: bool = True,
    **text_kw,
) -> list[Text]:
    """Place one label per anchor (data coordinates) without overprinting; return the label artists.

    Each label is an annotation offset from its anchor in points (so it keeps its place when the figure is
    saved at another dpi); it stays inside the axes and clear of tick labels, every other text already in
    the figure and the labels placed before it. A label moved 12 points or more gets a leader line to
    its anchor. Anchors outside the view (or not finite) get an invisible label, so the list stays
    aligned with ``texts``. Call it after the limits, legend and layout are settled: the figure is drawn
    once to measure them. ``text_kw`` goes to :meth:`~matplotlib.axes.Axes.annotate` (fontsize, color, ...).
    """
    fig = ax.figure
    points = np.asarray(points, float).reshape(-1, 2)
    texts = [str(t) for t in texts]
    if len(texts) != len(points):
        raise ValueError(f"place_labels: {len(points)} points but {len(texts)} texts")
    text_kw.setdefault("fontsize", 7)
    existing, renderer = _drawn_texts(fig)
    obstacles = [_box(t, renderer) for t in existing]
    frame = ax.get_window_extent(renderer)
    inner = np.array([frame.x0 + 1, frame.y0 + 1, frame.x1 - 1, frame.y1 - 1])
    data = _data_points(ax) if avoid_data else np.empty((0, 2))
    px_per_pt = fig.dpi / 72.0
    gap = _GAP_PT * px_per_pt
    anchors = ax.transData.transform(points) if len(points) else np.empty((0, 2))
    labels: list[Text] = []
    for (x, y), (ax_px, ay_px), s in zip(points, anchors, texts):
        label = ax.annotate(
            s, (x, y), xytext=(0, 0), textcoords="offset points", ha="center", va="center",
            annotation_clip=False, **text_kw,
        )  # fmt: skip
        label.set_in_layout(False)  # labels live inside the axes; they must not resize the layout
        labels.append(label)
        inside = np.isfinite([ax_px, ay_px]).all() and frame.x0 <= ax_px <= frame.x1 and frame.y0 <= ay_px <= frame.y1
        if not inside:
            label.set_visible(False)
            continue
        b = _box(label, renderer)
        w, h = b[2] - b[0], b[3] - b[1]
        best = None
        for ring, r in enumerate(_RADII_PT):
            for a in _ANGLES:
                c, sn = np.cos(a), np.sin(a)
                # the box's nearest point sits r points from the anchor in direction a: a corner on the
                # diagonals, an edge's middle on the axes directions
                cx = ax_px + c * r * px_per_pt + np.sign(np.round(c, 9)) * w / 2
                cy = ay_px + sn * r * px_per_pt + np.sign(np.round(sn, 9)) * h / 2
                cand = np.array([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2])
                if cand[0] < inner[0] or cand[1] < inner[1] or cand[2] > inner[2] or cand[3] > inner[3]:
                    continue
                padded = cand + np.array([-gap, -gap, gap, gap])
                if any(_overlap(padded, o) for o in obstacles):
                    continue
                covered = 0
                if len(data):
                    pad = 0.5 * px_per_pt
                    covered = int(np.count_nonzero(
                        (data[:, 0] > cand[0] - pad) & (data[:, 0] < cand[2] + pad)
                        & (data[:, 1] > cand[1] - pad) & (data[:, 1] < cand[3] + pad)
                    ))  # fmt: skip
                cost = r * px_per_pt + 6.0 * covered
                if best is None or cost < best[0]:
                    best = (cost, ring, cx, cy, cand)
            if best is not None and best[0] <= _RADII_PT[min(ring + 1, len(_RADII_PT) - 1)] * px_per_pt:
                break  # no ring further out can be cheaper
        if best is None:  # nowhere free on the rings: keep it at the anchor, overlapping_labels will say so
            obstacles.append(b)
            continue
        _, ring, cx, cy, cand = best
        offset = ((cx - ax_px) / px_per_pt, (cy - ay_px) / px_per_pt)
        if _RADII_PT[ring] < _LEADER_FROM_PT:
            label.xyann = offset
        else:  # moved away: the same label again, with a leader line to its anchor
            label.remove()
            label = ax.annotate(
                s, (x, y), xytext=offset, textcoords="offset points", ha="center", va="center", annotation_clip=False,
                arrowprops={"arrowstyle": "-", "color": leader_color, "lw": 0.6, "shrinkA": 1, "shrinkB": 1}, **text_kw,
            )  # fmt: skip
            label.set_in_layout(False)
            labels[-1] = label
        obstacles.append(cand)
    return labels
