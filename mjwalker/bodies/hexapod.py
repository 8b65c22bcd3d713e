"""The six-legged body: its geometry, its tripods, its MJCF model and the statics of its feet.

The hexapod is the lab's robot with three legs per "leg": six copies of the biped's leg
(:mod:`mjwalker.lab.poses`) on a long torso, hips at ``HIP_X`` along it and ``+-HIP_Y`` across, each
leg splayed ``SPLAY`` outward. Its legs move in two tripods, A (front-left, middle-right,
rear-left) and B (the other three); a tripod is the table's leg ``0`` (A) or ``1`` (B), so the
lab's 16 states, 4 actions and transition table carry over unchanged, and a tripod keeps the body
up on three feet where the biped needs a planar rail. Nothing but its feet holds it up: its root
is a free joint.

- :data:`LEGS` and :data:`TRIPODS`: the legs by name and the tripods as groups of them.
- :func:`model_xml` and :func:`scene_xml`: the MJCF text of ``models/hexapod.xml`` and
  ``models/hexapod_scene.xml`` (``python scripts/make_hexapod.py`` writes them; a test checks that
  the committed files are what these functions give).
- :func:`support_margin`: the statics of a stance, the centre of mass's distance inside the
  support polygon of the down feet, for the one-leg-at-a-time fall rule (stage 2).

Nothing here imports MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from mjwalker.bodies import biped
from mjwalker.bodies.layout import Layout, linked_leg
from mjwalker.lab import poses

SIDES = ("left", "right")  # +y, -y
STATIONS = ("front", "middle", "rear")
HIP_X = {"front": 0.6, "middle": 0.0, "rear": -0.6}  # m, along the torso, + forward
# m, each hip's offset either side of the torso's centre line. Set with TORSO_X below, each choice
# measured (README: Beyond the rail):
# - The middle legs stand widest, as on most hexapods. A push eases the body 0.36 m forward at up
#   to 3.4 m/s^2, and its deceleration moves the zero-moment point forward by h a / g, about 0.17 m.
#   A stance tripod's front edge (front foot to the other side's middle foot) crosses the centre
#   line D w_m / (w_f + w_m) - s ahead of the middle hips (D the front hips' distance ahead, w the
#   feet's offsets across, s half the stroke); with every hip at 0.15 m and D = 0.55 m that is
#   0.095 m, and the tripod tips as a push ends (the walk tilts 0.074 rad).
# - The front legs stand narrower than the rear ones. A body symmetric fore and aft has knife
#   edges one leg at a time (stage 2): two feet placed point-symmetrically about the centre of
#   mass (front left forward and rear right back, or the middle feet one forward and one back) lie
#   on a line through it, so hundreds of the 4096 states rest on the edge of their support and
#   fall or stand by rounding. Unequal front and rear widths move the diagonals' lines off it; the
#   middle feet's line needs the centre of mass off the middle hips (TORSO_X).
# - Together, the stance tripod's front edge at the end of a push and its rear edge at the start
#   lie as far ahead of the centre of mass as behind it, 0.20 m each way (with the feet splayed;
#   at D = 0.55 m with the centre of mass 63 mm ahead: 0.08 m ahead), so it takes slopes down and
#   up alike.
HIP_Y = {"front": 0.10, "middle": 0.30, "rear": 0.20}
SPLAY = 0.15  # rad, each leg's plane tilted outward from the vertical about the torso's x axis
TORSO_HALF = (0.67, 0.15, 0.05)  # m, the torso box's half sizes: 1.34 m long
# kg: three times the biped's 4 kg, so that each leg of a stance tripod carries what the biped's
# stance leg carries and the biped's servos (kp, kv, force range) hold it as they hold the biped.
TORSO_MASS = 12.0
# m, the torso box's centre ahead of the middle hips, which puts the body's centre of mass 35 mm
# ahead of them: the middle feet's line through it (above) then clears it, and with the unequal
# widths no edge of any of the 4096 states' supports lies within 20 mm of it
# (mjwalker.physics.statics).
TORSO_X = 0.04
# Tripod A (table leg 0) and tripod B (table leg 1), three legs each; LEGS lists A then B so each
# tripod's actuators are adjacent.
TRIPODS = (
    ("front_left", "middle_right", "rear_left"),
    ("front_right", "middle_left", "rear_right"),
)
LEGS = tuple(leg for tripod in TRIPODS for leg in tripod)
TRIPOD_NAMES = ("tripod_a", "tripod_b")
# The hip's height over a down foot's centre: the biped's, shortened by the splay.
STAND_HEIGHT = poses.STAND_HEIGHT * math.cos(SPLAY)


def hip_position(leg: str) -> tuple[float, float]:
    """``(x, y)`` of a leg's hip in the torso frame, m."""
    station, side = leg.split("_")
    return HIP_X[station], HIP_Y[station] if side == "left" else -HIP_Y[station]


def splay(leg: str) -> float:
    """The leg's outward tilt about the torso's x axis, rad: + for a left leg (its foot goes +y)."""
    return SPLAY if leg.endswith("left") else -SPLAY


# -- statics ---------------------------------------------------------------------------------------


def support_margin(com: np.ndarray, feet: np.ndarray) -> float:
    """How far (m) the ``(x, y)`` centre of mass ``com`` lies inside the convex hull of the down
    feet's ``(n, 2)`` contact points: + inside, - outside; -inf for fewer than three feet (no
    polygon: a line or a point cannot hold a rigid body up against a tip)."""
    feet = np.asarray(feet, dtype=float).reshape(-1, 2)
    if len(feet) < 3:
        return -math.inf
    hull = _convex_hull(feet)
    if len(hull) < 3:
        return -math.inf
    com = np.asarray(com, dtype=float)
    margins = []
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        edge = b - a
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)  # inward: hull is CCW
        margins.append(float(normal @ (com - a)))
    return min(margins)


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of ``(n, 2)`` points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points.tolist()))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-12:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-12:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


# -- the model -------------------------------------------------------------------------------------

_HEADER = """\
<!--
  mjwalker hexapod: GENERATED by scripts/make_hexapod.py from mjwalker/bodies/hexapod.py; do not
  edit.

  A torso on a free joint (nothing holds it up but its feet) and six copies of the biped's leg
  (models/walker.xml): hips at x = {front:g}, {middle:g}, {rear:g} m and y = +-{front_y:g} (front),
  +-{middle_y:g} (middle, on a cross bar), +-{rear_y:g} m (rear), so that a tripod does not tip
  as a push ends and no two feet lie point-symmetrically about the centre of mass
  (mjwalker.bodies.hexapod says why), each leg a hip pitch hinge and a knee hinge driven by position
  actuators, its plane splayed {splay:g} rad outward. Lengths in metres, masses in kg, angles in
  radians. Hinge axes point along the leg frame's -y, so a positive hip angle swings the leg
  forward (+x, the way the robot faces) and a negative knee angle folds the shin back, as on the
  biped.

  The legs move in two tripods, A ({tripod_a}) and B ({tripod_b}): each tripod is one leg of
  the lab's table (mjwalker.bodies.hexapod). Contact, servos and timestep are the biped's, chosen by
  measurement (models/walker.xml says why).
-->
"""


# Tripod A red and tripod B blue, as the biped's right and left legs; feet darker.
COLOURS = (("0.85 0.3 0.25 1", "0.5 0.15 0.1 1"), ("0.25 0.45 0.85 1", "0.1 0.2 0.5 1"))


def _leg_xml(leg: str) -> str:
    x, y = hip_position(leg)
    limb, foot = COLOURS[0 if leg in TRIPODS[0] else 1]
    return f"""\
      <body name="{leg}_thigh" pos="{x:g} {y:g} 0" axisangle="1 0 0 {splay(leg):g}">
        <joint name="{leg}_hip" class="hip"/>
        <geom name="{leg}_thigh" class="thigh" rgba="{limb}"/>
        <body name="{leg}_shin" pos="0 0 -{poses.LINK_LENGTH:g}">
          <joint name="{leg}_knee" class="knee"/>
          <geom name="{leg}_shin" class="shin" rgba="{limb}"/>
          <geom name="{leg}_foot" class="foot" rgba="{foot}"/>
          <site name="{leg}_foot" class="foot_touch"/>
        </body>
      </body>
"""


def _sensor_xml(name: str) -> str:
    if name.endswith("_foot_touch"):
        return f'    <touch name="{name}" site="{name.removesuffix("_touch")}"/>\n'
    if name == "torso_touch":
        return '    <touch name="torso_touch" site="torso_touch"/>\n'
    for kind, element in (
        ("pos", "framepos"),
        ("linvel", "framelinvel"),
        ("angvel", "frameangvel"),
        ("quat", "framequat"),
    ):
        if name.startswith("torso_") and name.endswith(kind):
            return f'    <{element} name="{name}" objtype="site" objname="torso"/>\n'
    if "_foot_" in name:
        site, kind = name.rsplit("_", 1)
        element = {"linvel": "framelinvel", "angvel": "frameangvel"}[kind]
        return f'    <{element} name="{name}" objtype="site" objname="{site}"/>\n'
    joint, kind = name.rsplit("_", 1)
    element = {"pos": "jointpos", "vel": "jointvel", "frc": "actuatorfrc"}[kind]
    target = "actuator" if kind == "frc" else "joint"
    return f'    <{element} name="{name}" {target}="{joint}"/>\n'


def home_qpos() -> list[float]:
    """The ``home`` keyframe's qpos: table state 3 (tripod A down & forward, B down & back),
    the feet on the floor."""
    z = STAND_HEIGHT + poses.FOOT_RADIUS
    angles = {0: poses.pose_targets(3), 1: poses.pose_targets(0)}
    joints = [q for tripod in range(2) for _ in TRIPODS[tripod] for q in angles[tripod]]
    return [0.0, 0.0, round(z, 4), 1.0, 0.0, 0.0, 0.0, *joints]


def model_xml() -> str:
    """The text of ``models/hexapod.xml``."""
    fmt = {
        "front": HIP_X["front"],
        "middle": HIP_X["middle"],
        "rear": HIP_X["rear"],
        "front_y": HIP_Y["front"],
        "middle_y": HIP_Y["middle"],
        "rear_y": HIP_Y["rear"],
        "splay": SPLAY,
        "tripod_a": ", ".join(TRIPODS[0]),
        "tripod_b": ", ".join(TRIPODS[1]),
    }
    sx, sy, sz = TORSO_HALF
    home = home_qpos()
    ctrl = " ".join(f"{q:.4g}" for q in home[7:])
    qpos = " ".join(f"{q:.4g}" for q in home)
    legs = "".join(_leg_xml(leg) for leg in LEGS)
    actuators = "".join(
        f'    <position name="{leg}_{part}" class="{part}" joint="{leg}_{part}"/>\n'
        for leg in LEGS
        for part in ("hip", "knee")
    )
    sensors = "".join(_sensor_xml(name) for name in HEXAPOD.sensors)
    return (
        _HEADER.format(**fmt)
        + f"""\
<mujoco model="mjwalker hexapod">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="walker">
      <geom contype="0" conaffinity="0" group="2" rgba="0.7 0.5 0.3 1"/>
      <joint axis="0 -1 0" damping="0.5" armature="0.01"/>
      <position kp="1500" kv="35" forcerange="-150 150"/>
      <default class="hip">
        <joint range="-1.5 1.5"/>
        <position ctrlrange="-1.5 1.5"/>
      </default>
      <default class="knee">
        <joint range="-2.4 0.1"/>
        <position ctrlrange="-2.4 0.1"/>
      </default>
      <default class="thigh">
        <geom type="capsule" size="0.03" fromto="0 0 0 0 0 -0.25" mass="0.15"/>
      </default>
      <default class="shin">
        <geom type="capsule" size="0.025" fromto="0 0 0 0 0 -0.25" mass="0.1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="{poses.FOOT_RADIUS:g}" pos="0 0 -0.25" mass="0.05" contype="1"
              conaffinity="1" condim="3" friction="1 0.005 0.0001" solref="0.005 1" group="2"/>
      </default>
      <default class="foot_touch">
        <site type="sphere" size="0.032" pos="0 0 -0.25" group="5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="torso" pos="0 0 {home[2]:g}" childclass="walker">
      <freejoint name="root"/>
      <site name="torso" group="5"/>
      <geom name="torso" type="box" size="{sx:g} {sy:g} {sz:g}" pos="{TORSO_X:g} 0 {sz:g}"
            mass="{TORSO_MASS:g}" contype="1" conaffinity="1" rgba="0.3 0.4 0.6 1"/>
      <site name="torso_touch" type="box" size="{sx + 0.002:g} {sy + 0.002:g} {sz + 0.002:g}"
            pos="{TORSO_X:g} 0 {sz:g}" group="5"/>
      <!-- The cross bar that carries the middle hips: seen, massless, touching nothing. -->
      <geom name="middle_bar" type="capsule" size="0.025" mass="0" rgba="0.3 0.4 0.6 1"
            fromto="0 {-HIP_Y["middle"]:g} 0 0 {HIP_Y["middle"]:g} 0"/>
      <geom name="nose" type="sphere" size="0.04" pos="{TORSO_X + sx + 0.01:g} 0 {sz:g}" mass="0"
            rgba="0.9 0.9 0.9 1"/>
      <!-- Tracking cameras live in the torso: MJCF cameras track the body they are in. "side"
           looks from the right as the biped's does; "perspective" from behind, right and
           above, which shows all three dimensions (tilt, drift, yaw). -->
      <camera name="side" pos="0 -3.2 0.05" xyaxes="1 0 0 0 0.1 1" mode="trackcom"/>
      <camera name="perspective" pos="-1.5 -1.9 1.2" xyaxes="0.78 -0.62 0 0.3 0.38 0.88"
              mode="trackcom"/>
{legs}    </body>
  </worldbody>

  <actuator>
{actuators}  </actuator>

  <!-- Measurements, each named after what it measures, as in models/walker.xml: sensors are
       computed before integration and describe the state a step started from. -->
  <sensor>
{sensors}  </sensor>

  <keyframe>
    <!-- state 3 of mjwalker.lab.table: tripod A down & forward, tripod B down & back, on the floor
    --> <key name="home" qpos="{qpos}" ctrl="{ctrl}"/>
  </keyframe>
</mujoco>
"""
    )


def scene_xml() -> str:
    """The text of ``models/hexapod_scene.xml``: ``models/scene.xml``'s arena round the hexapod."""
    return """\
<!-- The mjwalker arena round the hexapod: GENERATED by scripts/make_hexapod.py; do not edit.
     Floor, light and textures as in models/scene.xml. -->
<mujoco model="mjwalker hexapod scene">
  <include file="hexapod.xml"/>

  <statistic center="0 0 0.4" extent="2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.4 0.6 0.8" rgb2="0 0 0"
             width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"
             mark="edge" markrgb="0.6 0.6 0.6" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="50 3 0.05" pos="48 0 0" material="grid"
          contype="1" conaffinity="1" friction="1 0.005 0.0001" solref="0.005 1"/>
    <camera name="overview" pos="1.5 -6 2.5" xyaxes="1 0 0 0 0.4 1"/>
  </worldbody>
</mujoco>
"""


# -- the layouts -----------------------------------------------------------------------------------

# The legs, tripod A's then tripod B's; the fall rule is the biped's, and a tilt past its 0.1 rad
# is down.
_LEGS = tuple(linked_leg(leg) for leg in LEGS)
HEXAPOD = Layout(
    name="hexapod",
    scene="hexapod_scene.xml",
    legs=_LEGS,
    groups=tuple(tuple(LEGS.index(leg) for leg in tripod) for tripod in TRIPODS),
    leg_names=TRIPOD_NAMES,
    root="free",
    camera="perspective",  # from behind, right and above: tilt, drift and yaw all show
    view=(3.6, 125.0, -22.0),  # the viewer's, likewise
    fall=biped.FALL,
    support_margin=support_margin,
)
# Stage 2: the hexapod with each leg its own leg of the table (4096 states, 12 actions).
HEXAPOD_LEGS = replace(
    HEXAPOD, name="hexapod_legs", groups=tuple((leg,) for leg in range(len(LEGS))), leg_names=LEGS
)
