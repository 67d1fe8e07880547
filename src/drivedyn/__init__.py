"""drivedyn — vibration of gear and belt drives on compliant shafts.

Hybrid discrete–continuous models (S. Chowdhury, Ohio State University, 2010): continuous shafts
in bending and torsion expanded in global bases, rigid gears and pulleys, mesh and belt springs.
"""

from .analysis import STE, Drive, Modes, Response, ShaftForce, ShaftTorque
from .assemble import BasisSizes
from .errors import InputError
from .model import Bearing, BeltSpan, Disk, DriveSystem, GearMesh, Shaft
from .presets import PRESETS, belt_span_ch4, get_preset, helical_pair_ch3, spur_pair_ch2
from .scales import Scales, dimensionless_groups

__version__ = "0.1.0"

__all__ = [
    "PRESETS",
    "STE",
    "BasisSizes",
    "Bearing",
    "BeltSpan",
    "Disk",
    "Drive",
    "DriveSystem",
    "GearMesh",
    "InputError",
    "Modes",
    "Response",
    "Scales",
    "Shaft",
    "ShaftForce",
    "ShaftTorque",
    "belt_span_ch4",
    "dimensionless_groups",
    "get_preset",
    "helical_pair_ch3",
    "spur_pair_ch2",
]
