"""drivedyn — vibration of gear and belt drives on compliant shafts.

Hybrid discrete–continuous models (S. Chowdhury, Ohio State University, 2010): continuous shafts
in bending and torsion expanded in global bases, rigid gears and pulleys, mesh and belt springs.

Build a drive from parts (:class:`Shaft`, :class:`Disk`, :class:`GearMesh`, :class:`BeltSpan`,
:class:`Bearing` in a :class:`DriveSystem`), from a preset (:func:`spur_pair_ch2`, …,
:func:`get_preset`) or from a TOML file (:func:`load`, ``Drive(path)``); analyse it with :class:`Drive`
(``modes()``, ``response()``; modes numbered from 1) and the studies :func:`campbell`, :func:`sweep`, :func:`runup`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from .analysis import Drive
    from .model import DriveSystem

__version__ = "0.1.0"

# Every public name is imported on first use (PEP 562), so that `import drivedyn.cli` and
# `drivedyn --help` load no numerics (numpy, scipy, pint, ...); `from drivedyn import Drive` and
# `dd.Drive` work as usual.
_LAZY = {
    **dict.fromkeys(("STE", "Drive", "Mode", "Modes", "Response", "ShaftForce", "ShaftTorque"), "drivedyn.analysis"),
    "BasisSizes": "drivedyn.assemble",
    "InputError": "drivedyn.errors",
    **dict.fromkeys(("Gear", "Pulley", "belt_free_length", "belt_span_stiffness", "gear_mesh", "mesh_stiffness"), "drivedyn.geometry"),
    **dict.fromkeys(("AnnularPlate", "Bearing", "BeltSpan", "Disk", "DriveDamping", "DriveSystem", "GearMesh", "Shaft"), "drivedyn.model"),
    **dict.fromkeys(("PRESETS", "belt_span_ch4", "gear_train_two_stage", "get_preset", "helical_pair_ch3", "spur_pair_ch2"), "drivedyn.presets"),
    **dict.fromkeys(("Scales", "dimensionless_groups"), "drivedyn.scales"),
    "campbell": "drivedyn.study.campbell",
    "sweep": "drivedyn.study.sweep",
    "runup": "drivedyn.study.runup",
    "load_system_file": "drivedyn.config",
    "serpentine_drive": "drivedyn.serpentine",
}  # fmt: skip


def load_system(path, overrides=None) -> DriveSystem:
    """The drive described by a TOML system file (see docs/user-guide.md); ``overrides`` as ``--set``."""
    import os

    from .config import load_system_file
    from .errors import InputError

    if not isinstance(path, (str, os.PathLike)):
        raise InputError("path", type(path).__name__, "a file path (str or os.PathLike)")
    return load_system_file(path, overrides).system


def load(path, overrides=None, **kw) -> Drive:
    """The :class:`Drive` of a TOML system file, with the file's speed, basis and formulation
    (``kw`` as :class:`Drive` overrides them: ``basis=``, ``formulation=``, ``speed="1500 rpm"``)."""
    from .analysis import Drive
    from .config import load_system_file

    return Drive(load_system_file(path, overrides), **kw)


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'drivedyn' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "PRESETS",
    "STE",
    "AnnularPlate",
    "BasisSizes",
    "Bearing",
    "BeltSpan",
    "Disk",
    "Drive",
    "DriveDamping",
    "DriveSystem",
    "Gear",
    "GearMesh",
    "InputError",
    "Mode",
    "Modes",
    "Pulley",
    "Response",
    "Scales",
    "Shaft",
    "ShaftForce",
    "ShaftTorque",
    "belt_free_length",
    "belt_span_ch4",
    "belt_span_stiffness",
    "campbell",
    "dimensionless_groups",
    "gear_mesh",
    "gear_train_two_stage",
    "get_preset",
    "helical_pair_ch3",
    "load",
    "load_system",
    "load_system_file",
    "mesh_stiffness",
    "runup",
    "serpentine_drive",
    "spur_pair_ch2",
    "sweep",
]
