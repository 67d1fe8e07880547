"""Whirl direction of spinning-drive modes: forward or backward relative to each shaft's spin.

Used by :meth:`drivedyn.Drive.modes` and by the Campbell diagrams.  A mode's orbit on shaft i has
angular momentum about +x proportional to Im(qᴴ J_i q), with J_i the u→v inertia coupling of that
shaft (``Matrices.whirl``).  The label follows the shaft with the largest orbit; a mode whose
whirling motion is a negligible part of its motion (a torsion mode with a trace of bending, or a
planar bending mode) is not labelled.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["WHIRL_MIN", "orbit_momenta", "whirl_labels"]

#: smallest orbit momentum, relative to the modal mass qᴴMq, that counts as whirl; a circular orbit
#: of pure bending has about ½ of it
WHIRL_MIN = 1e-3


def orbit_momenta(whirl_matrices: Sequence[np.ndarray], shapes: np.ndarray, eigenvalues: np.ndarray) -> np.ndarray:
    """Angular momentum about +x of each shaft's orbit in each mode.

    ``whirl_matrices[i]`` is shaft i's u→v orbit coupling J_i (``drive.mats.whirl``, full
    coordinates, or projected consistently with ``shapes``); ``shapes`` (n, k) or (..., n, k),
    ``eigenvalues`` (k,) or (..., k).  For q = a + ib the orbit term Im(qᴴ J q) = aᵀ(J − Jᵀ)b; the
    sign of Im λ makes the two members of a ± pair agree.  Returns (..., n_shafts, k).
    """
    a, b = shapes.real, shapes.imag
    out = []
    for J in whirl_matrices:
        S = J - J.T
        out.append(np.sum(a * (S @ b), axis=-2))
    sign = -np.sign(np.asarray(eigenvalues).imag)
    return np.stack(out, axis=-2) * sign[..., None, :]


def whirl_labels(orbits: np.ndarray, ratios: Sequence[float], mass: np.ndarray) -> np.ndarray:
    """'forward'/'backward' relative to the spin of the shaft with the largest orbit (None if none).

    ``orbits`` (..., n_shafts, k) from :func:`orbit_momenta`; ``ratios`` the signed shaft speeds
    per unit Ω; ``mass`` (..., k) the modal mass qᴴMq of each mode in the same coordinates.
    Orbits below :data:`WHIRL_MIN` of the modal mass count as no whirl.
    """
    r = np.asarray(ratios, dtype=float)
    size = np.where((r != 0)[:, None], np.abs(orbits), -1.0)
    best = np.argmax(size, axis=-2)
    o = np.take_along_axis(orbits, best[..., None, :], axis=-2)[..., 0, :]
    s = np.take_along_axis(size, best[..., None, :], axis=-2)[..., 0, :]
    lab = np.where(o * r[best] > 0, "forward", "backward").astype(object)
    lab[s <= WHIRL_MIN * np.maximum(mass, 1e-300)] = None
    return lab
