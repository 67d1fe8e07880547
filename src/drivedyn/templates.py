"""Starting points for `drivedyn init`: realistic steel drives built from the geometry inputs.

Each template names the source of its gear or belt data in its comments; what the source does not
give (shaft sizes, bearing layout, a belt's EA) is marked as this template's choice.  The
dissertation's nominal drives stay available as ``drivedyn init --dissertation spur|helical|belt``
(:func:`drivedyn.config.preset_template`).
"""

from __future__ import annotations

__all__ = ["TEMPLATES", "template"]

_HEAD = """\
# Values are SI numbers or quantities with units ("45 mm", "206 GPa", "3000 rpm").
# Plane convention: 'coupled' is the plane of the mesh line of action / belt strand (v, z),
# 'uncoupled' the other bending plane (u, y).  Tables of an array count from 1 in messages.
# Bearings: "rigid" (clamped in bending), "pinned" (deflection held, slope free), "free", or a table
# of springs { stiffness = "200 MN/m" }.  Torsion is free at every bearing.
# A gear's bore is 0 here: the model drops the shaft under a disk, so the disk carries that core.
# Check with `drivedyn check FILE`, then `drivedyn modes FILE` and `drivedyn campbell FILE`.
"""

_STEEL = """\
youngs_modulus = "206 GPa"
shear_modulus = "79.3 GPa"
density = "7850 kg/m^3"
"""

SPUR = f"""\
# drivedyn system file: a steel spur gear stage, the FZG type C test gears on two shafts.
# Gear data: ISO 14635-1 (FZG test method, gear type C): m = 4.5 mm, z = 16/24, alpha = 20 deg,
#   x = 0.1817/0.1715, b = 14 mm, centre distance 91.5 mm (what the profile shifts give here).
# Shafts and bearings are this template's choice, not the source's: diameter 40 mm, 200 mm
#   between pinned (rolling-element) bearings, gears mid-span.
# Mesh stiffness: ISO 6336-1 method B from the gear geometry (see docs/theory.md).
{_HEAD}
name = "FZG type C spur stage"
speed = "1500 rpm"                           # shaft-1 (pinion) speed: this template's choice

[[shafts]]
name = "input"
length = "200 mm"
diameter = "40 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

[[shafts]]
name = "output"
length = "200 mm"
diameter = "40 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

[[disks]]
name = "pinion"
shaft = "input"
position = "93 mm"                           # left face: the gear is mid-span
kind = "gear"
module = "4.5 mm"
teeth = 16
face_width = "14 mm"
pressure_angle = "20 deg"
profile_shift = 0.1817
bore = "0 mm"
material = "steel"

[[disks]]
name = "wheel"
shaft = "output"
position = "93 mm"
kind = "gear"
module = "4.5 mm"
teeth = 24
face_width = "14 mm"
pressure_angle = "20 deg"
profile_shift = 0.1715
bore = "0 mm"
material = "steel"

[[meshes]]
name = "mesh"
disk_1 = "pinion"
disk_2 = "wheel"
# stiffness, helix angle and tilt stiffness follow from the two gears (ISO 6336-1);
# give stiffness = "... N/m" to override, line_load = "... N/mm" below 100 N/mm
"""

# the gear pair of ISO/TR 6336-30:2017 example 1, shared by the helical and helical-axial templates
_HELICAL_GEARS = """\
[[disks]]
name = "pinion"
shaft = "input"
position = "200 mm"                          # left face: the gear is mid-span
kind = "gear"
module = "8 mm"
teeth = 17
face_width = "100 mm"
pressure_angle = "20 deg"
helix_angle = "15.8 deg"
profile_shift = 0.145
dedendum_coefficient = 1.4                   # hfP / mn of the basic rack
bore = "0 mm"
material = "steel"

[[disks]]
name = "wheel"
shaft = "output"
position = "200 mm"
kind = "gear"
module = "8 mm"
teeth = 103
face_width = "100 mm"
pressure_angle = "20 deg"
helix_angle = "15.8 deg"
profile_shift = 0.0
dedendum_coefficient = 1.4
bore = "0 mm"
material = "steel"

[[meshes]]
name = "mesh"
disk_1 = "pinion"
disk_2 = "wheel"
center_distance = "500 mm"                   # as in the example (default: from the profile shifts)
"""

# the source of both helical templates (init helical, init helical-axial), said once
_ISO_GEAR_DATA = """\
# Gear data: ISO/TR 6336-30:2017, example 1: mn = 8 mm, z = 17/103, alpha_n = 20 deg, beta = 15.8 deg,
#   x = 0.145/0, b = 100 mm, centre distance 500 mm, basic rack hfP = 1.4 mn; T1 = 9000 N m at 360 rpm.
"""
_ISO_MESH_STIFFNESS = """\
# Mesh stiffness: ISO 6336-1 method B (for this pair c' = 12.37, c_gamma_alpha = 17.47 N/(mm um)).
"""

HELICAL = f"""\
# drivedyn system file: a steel helical gear stage, the gear pair of ISO/TR 6336-30:2017 example 1.
{_ISO_GEAR_DATA}# Shafts and bearings are this template's choice, not the source's: pinion shaft diameter 110 mm,
#   wheel shaft 200 mm, 500 mm between pinned bearings, gears mid-span.
{_ISO_MESH_STIFFNESS}{_HEAD}
name = "ISO/TR 6336-30 helical stage"
speed = "360 rpm"                            # the example's pinion speed

[[shafts]]
name = "input"
length = "500 mm"
diameter = "110 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

[[shafts]]
name = "output"
length = "500 mm"
diameter = "200 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

{_HELICAL_GEARS}"""

BELT = f"""\
# drivedyn system file: a steel-cord timing belt drive, 1:1, with overhung pulleys.
# Belt data: the ContiTech CONTI SYNCHROFLEX calculation example (belt-pilot.com, "Calculation example"):
#   AT10 timing belt 100 mm wide, z = 25 on both pulleys (pitch diameter 79.58 mm), centre distance
#   625 mm, 10 kW at 800 rpm.
# The belt's EA is this template's assumption (the example does not give it): 4 MN, about 40 kN per mm
#   of width, the order of steel-cord AT10 belts; take c_spec x b from the belt maker's catalogue.
# Shafts are this template's choice: diameter 40 mm, pulleys overhung 120 mm from a stiff bearing
#   pair (modelled as a clamp), pulleys of steel, 110 mm wide.
# The two strands are two [[belts]] tables (line_angle_deg 0 and 180: the lower strand); each spring
#   is EA / free length, the free length from the tangent geometry (here the centre distance).
{_HEAD}
name = "AT10 timing belt drive"
speed = "800 rpm"

[[shafts]]
name = "input"
length = "120 mm"
diameter = "40 mm"
{_STEEL}left_bearing = "rigid"
right_bearing = "free"

[[shafts]]
name = "output"
length = "120 mm"
diameter = "40 mm"
{_STEEL}left_bearing = "rigid"
right_bearing = "free"

[[disks]]
name = "driver"
shaft = "input"
position = "tip"
kind = "pulley"
diameter = "79.58 mm"                        # pitch diameter, z = 25 x 10 mm / pi
width = "110 mm"
bore = "0 mm"
material = "steel"

[[disks]]
name = "driven"
shaft = "output"
position = "tip"
kind = "pulley"
diameter = "79.58 mm"
width = "110 mm"
bore = "0 mm"
material = "steel"

[[belts]]
name = "upper"
disk_1 = "driver"
disk_2 = "driven"
axial_rigidity = "4 MN"                      # EA (assumed, see above)
center_distance = "625 mm"
counter_rotating = false                     # an open belt: the pulleys turn alike

[[belts]]
name = "lower"
disk_1 = "driver"
disk_2 = "driven"
axial_rigidity = "4 MN"
center_distance = "625 mm"
counter_rotating = false
line_angle_deg = 180                         # the strand on the other side of the centre line
"""

MOVING_BELT = f"""\
# drivedyn system file: a three-pulley poly-V accessory drive (crankshaft, alternator, tensioner) whose
#   belt spans vibrate transversely as axially moving strings, with a pivoted tensioner arm.
# Layout: the three-pulley prototype of Beikmann, Perkins & Ulsoy (ASME J. Vib. Acoust. 118, 1996) in
#   spirit; the numbers are this template's choice: crankshaft pulley 150 mm at (0, 0), alternator 60 mm
#   at (100, 360) mm, back-side tensioner 70 mm at (20, 190) mm on an arm of 60 mm pivoting about
#   (20, 130) mm.  Belt running anticlockwise; wraps 213 deg (crankshaft), 184 deg (alternator), 36 deg
#   (tensioner).  Each span's free length follows from center_distance and the radii (open span:
#   the pulleys turn alike; counter_rotating: the belt's back on the tensioner), its direction
#   line_angle_deg from the tangent geometry (drivedyn.serpentine.span_geometry gives both).
# Belt: a 6-rib PK poly-V belt, assumed: 0.1 kg/m, EA = 120 kN (as the serpentine preset), 400 N
#   steady span tension at the operating point, so c = sqrt(T/m) = 63.2 m/s: the spans diverge at a
#   belt speed of 63.2 m/s, 8050 rpm of the crankshaft.  Take m, EA and T from the belt maker.
# Tensioner: arm spring 25 N m/rad, arm inertia 1.5e-3 kg m^2 about the pivot, viscous arm damper
#   0.1 N m s/rad (assumed; a real tensioner's damper is dry friction, its one-way clutch out of scope).
# Shafts are this template's choice: crankshaft nose 45 mm x 100 mm, alternator shaft 17 mm x 50 mm,
#   tensioner hub 20 mm x 25 mm, each overhung from a stiff bearing (a clamp; the tensioner's is the arm).
{_HEAD}
name = "poly-V accessory drive with moving belt spans"
speed = "2000 rpm"                           # crankshaft speed: belt speed 15.7 m/s

[[shafts]]
name = "crankshaft"
length = "100 mm"
diameter = "45 mm"
{_STEEL}left_bearing = "rigid"
right_bearing = "free"

[[shafts]]
name = "alternator"
length = "50 mm"
diameter = "17 mm"
{_STEEL}left_bearing = "rigid"
right_bearing = "free"

[[shafts]]
name = "tensioner"
length = "25 mm"
diameter = "20 mm"
{_STEEL}right_bearing = "free"
# the pivoted arm carries the hub: across the arm (+y, angle_deg 90) its spring, damper and inertia
left_bearing = {{ arm_length = "60 mm", arm_stiffness = "25 N*m/rad", arm_inertia = "1.5e-3 kg*m^2", arm_damping = "0.1 N*m*s/rad", stiffness = "100 MN/m", tilt_stiffness = "100 kN*m/rad", angle_deg = 90 }}

[[disks]]
name = "crank_pulley"
shaft = "crankshaft"
position = "tip"
kind = "pulley"
diameter = "150 mm"
width = "25 mm"
bore = "0 mm"
material = "steel"

[[disks]]
name = "alternator_pulley"
shaft = "alternator"
position = "tip"
kind = "pulley"
diameter = "60 mm"
width = "25 mm"
bore = "0 mm"
material = "steel"

[[disks]]
name = "tensioner_pulley"
shaft = "tensioner"
position = "tip"
kind = "pulley"
diameter = "70 mm"
width = "25 mm"
bore = "0 mm"
material = "aluminium"

[[belts]]
name = "crank-alternator"                    # the span between the two fixed pulleys
disk_1 = "crank_pulley"
disk_2 = "alternator_pulley"
axial_rigidity = "120 kN"
center_distance = "373.631 mm"
counter_rotating = false
line_angle_deg = -171.39
mass_per_length = "0.1 kg/m"
tension = "400 N"

[[belts]]
name = "alternator-tensioner"
disk_1 = "alternator_pulley"
disk_2 = "tensioner_pulley"
axial_rigidity = "120 kN"
center_distance = "187.883 mm"
counter_rotating = true
line_angle_deg = 4.96
mass_per_length = "0.1 kg/m"
tension = "400 N"

[[belts]]
name = "tensioner-crank"
disk_1 = "tensioner_pulley"
disk_2 = "crank_pulley"
axial_rigidity = "120 kN"
center_distance = "191.050 mm"
counter_rotating = true
line_angle_deg = -138.84
mass_per_length = "0.1 kg/m"
tension = "400 N"
"""

PLATE_GEAR = f"""\
# drivedyn system file: a spur stage whose large, thin wheel deforms as an annular plate (§5.2.2).
# The whole drive is this template's choice (no published source): m = 3 mm, z = 20/100,
#   b = 20 mm, alpha = 20 deg, a wheel of 300 mm pitch diameter and 20 mm face width (b/d = 0.07,
#   the proportions of a timing or accessory gear of an engine gear train), solid, on a 40 mm hub
#   radius.  Pinion shaft 35 mm, wheel shaft 50 mm, 200/250 mm between pinned bearings.
# The wheel's body is an annular Kirchhoff plate ([[plates]]): clamped to the hub at inner_radius,
#   free at outer_radius (here the root circle, 146.25 mm); the teeth ride rigidly on the rim.
#   The disk table keeps the wheel's rigid-body mass and inertias; the plate adds its deflection
#   (energy category plate_wheel): nodal diameters 0 ... nodal_diameters, radial_size functions each.
#   Thin-plate theory: h / (b - a) = 0.19 here; spin stiffening is neglected (rho*Omega^2*b^4/(E*h^2) = 2e-4 at 600 rpm).
# Mesh stiffness: ISO 6336-1 method B from the gear geometry (see docs/theory.md).
{_HEAD}
name = "spur stage with a flexible wheel"
speed = "3000 rpm"                           # shaft-1 (pinion) speed: the wheel turns at 600 rpm

[[shafts]]
name = "input"
length = "200 mm"
diameter = "35 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

[[shafts]]
name = "output"
length = "250 mm"
diameter = "50 mm"
{_STEEL}left_bearing = "pinned"
right_bearing = "pinned"

[[disks]]
name = "pinion"
shaft = "input"
position = "90 mm"                           # left face: the gear is mid-span
kind = "gear"
module = "3 mm"
teeth = 20
face_width = "20 mm"
pressure_angle = "20 deg"
bore = "0 mm"
material = "steel"

[[disks]]
name = "wheel"
shaft = "output"
position = "115 mm"
kind = "gear"
module = "3 mm"
teeth = 100
face_width = "20 mm"
pressure_angle = "20 deg"
bore = "0 mm"
material = "steel"

[[meshes]]
name = "mesh"
disk_1 = "pinion"
disk_2 = "wheel"

[[plates]]
disk = "wheel"
inner_radius = "40 mm"                       # the hub: clamped to the shaft
outer_radius = "146.25 mm"                   # the root circle, df / 2
thickness = "20 mm"                          # the face width (a solid wheel)
youngs_modulus = "206 GPa"
poisson_ratio = 0.3
density = "7850 kg/m^3"
nodal_diameters = 3
radial_size = 12
"""

HELICAL_AXIAL = f"""\
# drivedyn system file: the helical stage of `drivedyn init helical` with axial shaft vibration
# (dissertation §5.2.3): each shaft carries an axial (bar) field, located axially at its left
# bearing by a thrust spring; the right bearings float.  The helical mesh's axial component
# couples the bars to the gears' tilt and twist; responses give the dynamic axial bearing loads.
{_ISO_GEAR_DATA}# Shafts and bearings are this template's choice, not the source's: pinion shaft diameter 110 mm,
#   wheel shaft 200 mm, 500 mm between pinned bearings, gears mid-span; thrust stiffness 1 GN/m
#   (pinion) and 2 GN/m (wheel), the order of tapered-roller bearings of these bores under preload
#   (take the bearing maker's value).
{_ISO_MESH_STIFFNESS}# Axial supports: axial = "free" (floating, the default), "rigid", or axial_stiffness = "... N/m"
#   (optionally axial_damping = "... N s/m"), in a bearing table: {{ kind = "pinned", axial_stiffness = ... }}.
{_HEAD}
name = "ISO/TR 6336-30 helical stage, axial"
speed = "360 rpm"                            # the example's pinion speed

[[shafts]]
name = "input"
length = "500 mm"
diameter = "110 mm"
{_STEEL}axial = true                                 # axial (bar) field, E*A from the section
left_bearing = {{ kind = "pinned", axial_stiffness = "1 GN/m" }}   # locating bearing
right_bearing = "pinned"                     # floating bearing: axially free

[[shafts]]
name = "output"
length = "500 mm"
diameter = "200 mm"
{_STEEL}axial = true
left_bearing = {{ kind = "pinned", axial_stiffness = "2 GN/m" }}
right_bearing = "pinned"

{_HELICAL_GEARS}"""


TEMPLATES = {"spur": SPUR, "helical": HELICAL, "belt": BELT, "moving-belt": MOVING_BELT, "plate-gear": PLATE_GEAR, "helical-axial": HELICAL_AXIAL}


def template(kind: str) -> str:
    """The realistic template ``kind`` (``spur``, ``helical``, ``belt``, ``moving-belt`` or ``plate-gear``) as TOML text."""
    return TEMPLATES[kind]
