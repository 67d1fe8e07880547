"""Tolerance and uncertainty studies: parameters drawn from distributions, frequency statistics.

A distribution is written ``uniform:5%`` (nominal·(1 ± 0.05), uniform), ``uniform:0.002``
(nominal ± 0.002 in the parameter's unit), ``normal:2%`` (σ = 2 % of nominal) or ``normal:0.5``
(σ in the parameter's unit).  Draws come from ``numpy.random.default_rng(seed)``, parameter by
parameter in the order given, so a seed reproduces a study exactly.  The points are then run
like any other study (:func:`drivedyn.study.backends.run_study`); :func:`statistics` and
:func:`histogram` summarise chosen modes and their separation from excitation frequencies (for
instance orders of the shaft speed, or the mesh order N1·Ω).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .batch import SystemSpec

__all__ = ["Distribution", "histogram", "order_frequencies_hz", "sample_points", "statistics"]


@dataclass(frozen=True)
class Distribution:
    kind: str  # "uniform" (half-width) or "normal" (standard deviation)
    width: float
    relative: bool

    @classmethod
    def parse(cls, text: str, field: str = "--dist") -> Distribution:
        kind, sep, rest = str(text).strip().partition(":")
        if kind not in ("uniform", "normal") or not sep:
            raise InputError(field, text, "uniform:W or normal:S with W, S a number or a percentage (e.g. uniform:5%)")
        relative = rest.endswith("%")
        try:
            width = float(rest[:-1] if relative else rest)
        except ValueError:
            raise InputError(field, text, "uniform:W or normal:S with W, S a number or a percentage") from None
        if not math.isfinite(width) or width < 0:
            raise InputError(field, text, "a finite width >= 0")
        return cls(kind, width / 100 if relative else width, relative)

    def draw(self, rng: np.random.Generator, nominal: float, n: int) -> np.ndarray:
        scale = self.width * abs(nominal) if self.relative else self.width
        if self.kind == "uniform":
            return nominal + rng.uniform(-scale, scale, n)
        return nominal + rng.normal(0.0, scale, n)

    def __str__(self) -> str:
        return f"{self.kind}:{self.width * 100:g}%" if self.relative else f"{self.kind}:{self.width:g}"


def sample_points(
    spec: SystemSpec, distributions: Mapping[str, Distribution | str], samples: int, seed: int = 0
) -> tuple[tuple[str, ...], np.ndarray]:
    """``samples`` random parameter points about the spec's nominal values: (names, (N, P))."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InputError("--samples", samples, "an integer >= 1")
    if not distributions:
        raise InputError("--dist", [], "at least one NAME=DISTRIBUTION")
    from ..guards import check_memory

    check_memory("--samples", samples, 16.0 * samples * len(distributions), f"{samples:.3g} random points")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise InputError("--seed", seed, "an integer within 0 … 2^63 − 1")
    rng = np.random.default_rng(seed)
    names = tuple(distributions)
    cols = []
    for name in names:
        d = distributions[name]
        d = Distribution.parse(d, f"--dist {name}") if isinstance(d, str) else d
        cols.append(d.draw(rng, spec.nominal(name), int(samples)))
    return names, np.column_stack(cols)


def order_frequencies_hz(rpm: float, orders: Sequence[float]) -> list[float]:
    """Excitation frequencies of the given orders of a shaft speed in rpm."""
    return [float(o) * rpm / 60.0 for o in orders]


def statistics(ds, modes: Sequence[int], excitations_hz: Sequence[float] = (), margin: float = 0.05) -> dict:
    """Per mode: mean, std, min, max and 5/50/95 % quantiles of the frequency (Hz); with
    excitation frequencies also the relative separation |f − f_e|/f_e from the nearest one
    (its quantiles) and the probability that it is below ``margin``."""
    done = ds["completed"].values.astype(bool)
    out: dict = {"samples": int(done.sum()), "margin": margin, "modes": {}}
    exc = np.asarray(list(excitations_hz), dtype=float)
    for m in modes:
        if m not in ds["mode"].values:
            raise InputError("--modes", m, f"a mode number within 1..{int(ds['mode'].max())}")
        f = ds["frequency_hz"].sel(mode=m).values[done]
        q = np.quantile(f, [0.05, 0.5, 0.95]) if f.size else [np.nan] * 3
        row = {
            "mean_hz": float(np.mean(f)),
            "std_hz": float(np.std(f, ddof=1)) if f.size > 1 else 0.0,
            "min_hz": float(np.min(f)),
            "max_hz": float(np.max(f)),
            "q05_hz": float(q[0]),
            "median_hz": float(q[1]),
            "q95_hz": float(q[2]),
        }
        if exc.size:
            sep = np.abs(f[:, None] - exc[None, :]) / exc[None, :]
            nearest = sep.min(axis=1)
            qs = np.quantile(nearest, [0.05, 0.5])
            row |= {
                "nearest_excitation_hz": float(exc[np.bincount(sep.argmin(axis=1), minlength=exc.size).argmax()]),
                "separation_min": float(nearest.min()),
                "separation_q05": float(qs[0]),
                "separation_median": float(qs[1]),
                "probability_within_margin": float(np.mean(nearest < margin)),
            }
        out["modes"][int(m)] = row
    return out


def histogram(ds, modes: Sequence[int], path, excitations_hz: Sequence[float] = (), bins: int = 40) -> None:
    """Histograms of the chosen modes' frequencies (Hz), excitation frequencies as lines."""
    from ..plot.style import COLORS, figure, save

    done = ds["completed"].values.astype(bool)
    fig, axes = figure(len(modes), 1, height=1.9 * len(modes) + 0.6, squeeze=False)
    for ax, m in zip(axes[:, 0], modes):
        f = ds["frequency_hz"].sel(mode=m).values[done]
        ax.hist(f, bins=bins, color=COLORS["neutral"], alpha=0.8)
        for fe in excitations_hz:
            if f.size and 0.8 * f.min() <= fe <= 1.2 * f.max():
                ax.axvline(fe, color=COLORS["excitation"], linestyle="--", linewidth=1.0)
        ax.set_ylabel(f"mode {m}: count")
    axes[-1, 0].set_xlabel("natural frequency (Hz)")
    axes[0, 0].set_title(f"{ds.attrs.get('system', '')}: {int(done.sum())} samples")
    save(fig, path)
