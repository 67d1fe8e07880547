"""Claims as data: every comparison with the dissertation is a number (or a range) beside the seed's.

A chapter's reproduction collects :class:`Claim` objects; ``write`` stores them as
``DIR/claims.json`` and renders ``report.md`` from the same list.  The verdict ``holds`` is never
typed: :func:`verdict` computes it for every claim, from ``seed``, ``value`` and ``tolerance``,
the same way for every chapter:

    holds = every end of ``value`` lies in [min(seed) − tolerance, max(seed) + tolerance]

``seed`` and ``value`` are numbers or ranges ``[lo, hi]``; ``tolerance`` is absolute, in the
value's unit.  A value that was looked for and not found (``None`` with a seed and a tolerance)
does not hold.  Where the seed states no number (or the comparison has no tolerance) ``holds`` is
``None`` and ``reason`` says why.

Tolerances follow a few stated rules (helpers below): a number printed in the text is good to half
a unit of its last printed digit (:func:`printed`); a number read off a figure is good to a
fraction of that axis's span (:func:`read_off`); a property that must hold exactly (a count of
exceptions, a closed form) is compared with a round-off tolerance.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field
from decimal import Decimal
from pathlib import Path

__all__ = [
    "READ_FRACTION",
    "Claim",
    "axis_claim",
    "clipped",
    "clipped_section",
    "printed",
    "read_off",
    "render",
    "verdict",
    "write",
]

READ_FRACTION = 0.02  # a value read off a printed figure is good to 2 % of the axis span


def _ends(x) -> list[float]:
    return [float(v) for v in x] if isinstance(x, list | tuple) else [float(x)]


def verdict(seed, value, tolerance) -> bool | None:
    """The one rule for every claim (see the module docstring); ``None``: nothing to compare with."""
    if seed is None or tolerance is None:
        return None
    if value is None or not all(math.isfinite(v) for v in _ends(value)):
        return False  # looked for and not found
    s = _ends(seed)
    lo, hi = min(s) - tolerance, max(s) + tolerance
    return all(lo <= v <= hi for v in _ends(value))


def printed(text: str) -> float:
    """Half a unit of the last digit of a number as printed, e.g. "0.3578" → 5e-5, "1933" → 0.5."""
    exp = Decimal(text).as_tuple().exponent
    return 0.5 * 10.0 ** int(exp)


def read_off(lo: float, hi: float) -> float:
    """Tolerance of a value read off an axis spanning lo…hi."""
    return READ_FRACTION * abs(hi - lo)


def _clean(x):
    """JSON-safe numbers: floats rounded to 6 significant digits, nan/inf → None, tuples → lists."""
    if x is None:
        return None
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    v = float(x)
    if not math.isfinite(v):
        return None
    return float(f"{v:.6g}")


@dataclass
class Claim:
    """One comparison: ``quantity`` of ``figure`` is ``seed`` in the dissertation and ``value`` here."""

    id: str
    figure: str
    quantity: str
    seed: float | list[float] | None
    value: float | list[float] | None
    tolerance: float | None
    note: str = ""
    reason: str | None = None  # why holds is None (or why the value is missing)
    extra: dict = field(default_factory=dict)  # e.g. the inertial formulation's value

    def __post_init__(self) -> None:
        self.seed, self.value = _clean(self.seed), _clean(self.value)
        self.tolerance = _clean(self.tolerance)
        if "inertial" in self.extra:
            self.extra["inertial"] = _clean(self.extra["inertial"])
        if verdict(self.seed, self.value, self.tolerance) is None and not self.reason:
            self.reason = "the dissertation states no number to compare with"

    @property
    def holds(self) -> bool | None:
        return verdict(self.seed, self.value, self.tolerance)

    def to_dict(self) -> dict:
        d = asdict(self)
        extra = d.pop("extra")
        d["holds"] = self.holds
        if "inertial" in extra:  # the fixed-frame formulation, judged by the same rule
            extra["inertial_holds"] = verdict(self.seed, extra["inertial"], self.tolerance)
        keys = ("id", "figure", "quantity", "seed", "value", "tolerance", "holds", "note", "reason")
        return {k: d[k] for k in keys} | extra


def _fmt(x) -> str:
    if x is None:
        return "—"
    if isinstance(x, list):
        return f"{_fmt(x[0])} … {_fmt(x[1])}"
    return f"{x:.6g}"


def _word(h: bool | None) -> str:
    return {True: "yes", False: "no", None: "—"}[h]


def render(claims: list[Claim], inertial: bool = False) -> list[str]:
    """The claims table of report.md (Markdown), one row per claim, the verdict from ``holds``."""
    head = "| id | figure | quantity | dissertation | ours | tolerance | holds |"
    sep = "| --- | --- | --- | --- | --- | --- | --- |"
    if inertial:
        head += " inertial formulation | holds (inertial) |"
        sep += " --- | --- |"
    head += " note |"
    sep += " --- |"
    lines = [head, sep]
    for c in claims:
        d = c.to_dict()
        note = c.note + (f" ({c.reason})" if c.reason else "")
        row = (
            f"| {c.id} | {c.figure} | {c.quantity} | {_fmt(c.seed)} | {_fmt(c.value)} | {_fmt(c.tolerance)} | {_word(c.holds)} |"
        )
        if inertial:
            row += f" {_fmt(d.get('inertial'))} | {_word(d.get('inertial_holds'))} |"
        lines.append(row + f" {note.strip()} |")
    return lines


def _write_text(path: Path, text: str) -> None:
    """Write via a unique temporary file and rename: two runs at once never leave a torn file."""
    with tempfile.NamedTemporaryFile("w", encoding="utf-8", dir=path.parent, prefix=path.name, delete=False) as f:
        f.write(text)
    os.replace(f.name, path)


def clipped_section(claims: list[Claim]) -> list[str]:
    """The report section listing the data drawn clipped at the seed's axis ranges (from the axis claims)."""
    rows = [f"- {c.id}: {c.extra['clipped']}" for c in claims if c.extra.get("clipped")]
    head = ["## Data outside the seed's axis ranges (drawn clipped; intervals of the abscissa)", ""]
    return head + (rows or ["- none"])


def write(out: Path, claims: list[Claim], report: list[str]) -> None:
    """Write ``out/claims.json`` (the list of claim objects) and ``out/report.md`` (``report``'s lines)."""
    ids = [c.id for c in claims]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise ValueError(f"duplicate claim ids {sorted(dup)}")
    _write_text(out / "claims.json", json.dumps([c.to_dict() for c in claims], indent=1, ensure_ascii=False) + "\n")
    _write_text(out / "report.md", "\n".join(report) + "\n")


def clipped(x, y, lo: float, hi: float) -> list[list[float]]:
    """Intervals [x0, x1] of the samples where y lies outside the axis range lo…hi (drawn clipped)."""
    import numpy as np

    x, y = np.asarray(x, float), np.asarray(y, float)
    out = ~((y >= lo) & (y <= hi)) & np.isfinite(y)
    runs, start = [], None
    for j, o in enumerate(out):
        if o and start is None:
            start = j
        if start is not None and (not o or j == out.size - 1):
            end = j if o else j - 1
            runs.append([_clean(x[start]), _clean(x[end])])
            start = None
    return runs


def axis_claim(cid: str, figure: str, quantity: str, x, ys, axis: tuple[float, float], note: str = "") -> Claim:
    """Does the data of a panel fit the seed's axis range?  value = [min, max] of every curve in ``ys``.

    The samples outside the axis (drawn clipped) are listed in the claim as ``clipped``.
    """
    import numpy as np

    ys = [np.asarray(y, float) for y in ys]
    lo, hi = float(min(np.nanmin(y) for y in ys)), float(max(np.nanmax(y) for y in ys))
    merged: list[list[float]] = []  # the union of every curve's clipped intervals
    for a, b in sorted(r for y in ys for r in clipped(x, y, *axis)):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return Claim(cid, figure, quantity, list(axis), [lo, hi], read_off(*axis), note, extra={"clipped": merged})
