"""A module imported on first attribute access.

``import scipy.linalg`` costs a command ~0.15-0.25 s (more than a 1000-point sweep's solves), yet
most commands never call it: the fast paths use numpy (:func:`drivedyn.solve.eigh_pencil`,
:func:`drivedyn.solve.null_space`).  ``sla = LazyModule("scipy.linalg")`` at module level keeps
every ``sla.eigh(...)`` as written and imports scipy only when one runs.  (The standard
library's ``importlib.util.LazyLoader`` would import the parent package ``scipy`` at once.)
"""

from __future__ import annotations

import importlib
from types import ModuleType


class LazyModule:
    """Stands for the module ``name``; the first attribute read imports it."""

    def __init__(self, name: str):
        self._name = name
        self._module: ModuleType | None = None

    def __getattr__(self, attr: str):
        if attr in ("_name", "_module"):  # an instance made without __init__ (copy, pickle)
            raise AttributeError(attr)
        if self._module is None:
            self._module = importlib.import_module(self._name)
        return getattr(self._module, attr)

    def __repr__(self) -> str:
        return f"<lazy module {self._name!r}{' (imported)' if self._module is not None else ''}>"
