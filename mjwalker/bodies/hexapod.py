"""The six-legged body: its geometry, its tripods, its MJCF model and the statics of its feet.

The hexapod is the lab's robot with three legs per "leg": six copies of the biped's leg
(:mod:`mjwalker.lab.poses`) on a long torso, hips at ``HIP_X`` along it and ``+-HIP_Y`` across,
each leg splayed ``SPLAY`` outward. Its legs move in two tripods, A (front-left, middle-right,
rear-left) and B (the other three); a tripod is the table's leg ``0`` (A) or ``1`` (B), so the
lab's 16 states, 4 actions and transition table carry over unchanged, and a tripod keeps the body
up on three feet where the biped needs a planar rail. Nothing but its feet holds it up: its root
is a free joint.

- :data:`LEGS` and :data:`TRIPODS`: the legs by name and the tripods as groups of them.
- :func:`compose_scene` and :func:`compose_robot`: its model, composed with ``mujoco.MjSpec``
  from the biped's ``models/scene.xml`` and ``walker.xml`` (the sim compiles the scene;
  ``python scripts/make_hexapod.py`` writes both out as ``models/hexapod_scene.xml`` and
  ``models/hexapod.xml``, and a test checks that the committed files are what they give).
- :data:`HEXAPOD` and :data:`HEXAPOD_LEGS`: its layouts, the tripods and (stage 2) each leg on
  its own as the table's legs.
- :func:`support_margin`: the statics of a stance, the centre of mass's distance inside the
  support polygon of the down feet, for the one-leg-at-a-time fall rule (stage 2).

Importing this module loads no MuJoCo: the composition imports it when it runs.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from mjwalker.bodies import biped
from mjwalker.bodies.layout import Layout, linked_leg, model_dir
from mjwalker.lab import poses, table

SIDES = ("left", "right")  # +y, -y
STATIONS = ("front", "middle", "rear")
HIP_X = {"front": 0.6, "middle": 0.0, "rear": -0.6}  # m, along the torso, + forward
# m, each hip's offset either side of the torso's centre line. Set with TORSO_X below, each choice
# measured (docs/physics.md: Beyond the rail):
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
    # Plain floats, and each support polygon's edges made once: stage 2 asks this half a million
    # times of at most six points, where numpy's per-call cost would be most of the time (the
    # same IEEE operations, so the same margins).
    points = np.asarray(feet, dtype=float).reshape(-1, 2)
    if len(points) < 3:
        return -math.inf
    edges = _inward_edges(points.tobytes())
    if not edges:
        return -math.inf
    x, y = np.asarray(com, dtype=float).tolist()
    return min(nx * (x - x0) + ny * (y - y0) for x0, y0, nx, ny in edges)


@functools.lru_cache(maxsize=1 << 16)
def _inward_edges(points: bytes) -> tuple[tuple[float, float, float, float], ...]:
    """Each edge of the convex hull of ``(x, y)`` points (float64 bytes) as its start ``(x0, y0)``
    and its inward unit normal ``(nx, ny)``; none for a hull of fewer than three points. Cached:
    along an action the feet that carry the body mostly stay where they are."""
    hull = _convex_hull(np.frombuffer(points).reshape(-1, 2).tolist())
    if len(hull) < 3:
        return ()
    edges = []
    for (x0, y0), (x1, y1) in zip(hull, hull[1:] + hull[:1], strict=True):
        ex, ey = x1 - x0, y1 - y0
        length = math.sqrt(ex * ex + ey * ey)
        edges.append((x0, y0, -ey / length, ex / length))  # counter-clockwise: (-ey, ex) inward
    return tuple(edges)


def _convex_hull(points: list[list[float]]) -> list[tuple[float, float]]:
    """The convex hull of ``(x, y)`` points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))
    if len(pts) <= 2:
        return pts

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
    return lower[:-1] + upper[:-1]


# -- the model -------------------------------------------------------------------------------------

# Composed with mujoco.MjSpec from models/scene.xml (the arena round models/walker.xml), so the
# leg, its servos, the contact recipe and the arena are the biped's, defined there once: the
# torso changes, its rail becomes a free joint, and the biped's right leg is copied to six hips.
COMMENT = """
  mjwalker hexapod: COMPOSED by mjwalker.bodies.hexapod from models/scene.xml and
  models/walker.xml (python scripts/make_hexapod.py writes this file; do not edit).

  A torso on a free joint and six copies of the biped's leg, hips at x = {front:g}, {middle:g},
  {rear:g} m and y = +-{front_y:g} (front), +-{middle_y:g} (middle, on a cross bar), +-{rear_y:g}
  m (rear), each leg's plane splayed {splay:g} rad outward (mjwalker.bodies.hexapod says why).
  The legs move in two tripods, A ({tripod_a}) and B ({tripod_b}): each is one leg of the lab's
  table. Contact, servos and timestep are the biped's (models/walker.xml says why).
"""

# Tripod A red and tripod B blue, as the biped's right and left legs; feet darker.
COLOURS = (
    ((0.85, 0.3, 0.25, 1.0), (0.5, 0.15, 0.1, 1.0)),
    ((0.25, 0.45, 0.85, 1.0), (0.1, 0.2, 0.5, 1.0)),
)


def home_qpos() -> list[float]:
    """The ``home`` keyframe's qpos: table state 3 (tripod A down & forward, B down & back),
    the feet on the floor."""
    z = STAND_HEIGHT + poses.FOOT_RADIUS
    angles = {0: poses.pose_targets(3), 1: poses.pose_targets(0)}
    joints = [q for tripod in range(2) for _ in TRIPODS[tripod] for q in angles[tripod]]
    return [0.0, 0.0, round(z, 4), 1.0, 0.0, 0.0, 0.0, *joints]


def _as_written(value: float, style: str = "g") -> float:
    """``value`` as the model file used to write it (``style``'s digits): the composed model is
    bit for bit the one that file gave."""
    return float(format(value, style))


def compose_scene():
    """The ``mujoco.MjSpec`` of the hexapod in its arena (``models/hexapod_scene.xml``)."""
    import mujoco

    spec = mujoco.MjSpec.from_file(str(model_dir() / "scene.xml"))
    spec.modelname = "mjwalker hexapod scene"
    spec.stat.extent = 2.0  # the arena, seen from further off: the body is 1.34 m long
    spec.visual.global_.azimuth, spec.visual.global_.elevation = 120.0, -20.0
    spec.geom("floor").size = [50.0, 3.0, 0.05]
    overview = spec.camera("overview")
    overview.pos, overview.alt.xyaxes = [1.5, -6.0, 2.5], [1, 0, 0, 0, 0.4, 1]
    _hexapod(spec)
    return spec


def compose_robot():
    """The ``mujoco.MjSpec`` of the hexapod alone (``models/hexapod.xml``)."""
    import mujoco

    spec = mujoco.MjSpec.from_file(str(model_dir() / "walker.xml"))
    spec.modelname = "mjwalker hexapod"
    _hexapod(spec)
    return spec


def _hexapod(spec) -> None:
    """Turn the biped in ``spec`` into the hexapod."""
    spec.comment = COMMENT.format(
        front=HIP_X["front"],
        middle=HIP_X["middle"],
        rear=HIP_X["rear"],
        front_y=HIP_Y["front"],
        middle_y=HIP_Y["middle"],
        rear_y=HIP_Y["rear"],
        splay=SPLAY,
        tripod_a=", ".join(TRIPODS[0]),
        tripod_b=", ".join(TRIPODS[1]),
    )
    _torso(spec)
    _legs(spec)
    _servos_sensors_and_home(spec)


def _torso(spec) -> None:
    """The long torso on a free joint, its cross bar, nose and cameras."""
    import mujoco

    torso = spec.body("torso")
    for rail in ("rootx", "rootz"):
        spec.delete(spec.joint(rail))
    torso.add_freejoint(name="root")
    torso.pos = [0.0, 0.0, _as_written(home_qpos()[2])]
    sx, sy, sz = TORSO_HALF
    box = spec.geom("torso")
    box.size, box.pos, box.mass = [sx, sy, sz], [TORSO_X, 0.0, sz], TORSO_MASS
    touch = spec.site("torso_touch")
    touch.size = [_as_written(half + 0.002) for half in TORSO_HALF]
    touch.pos = [TORSO_X, 0.0, sz]
    nose = spec.geom("nose")
    white = list(nose.rgba)
    spec.delete(nose)  # and added again after the bar, where the geoms' order had it
    bar = _as_written(HIP_Y["middle"])
    torso.add_geom(  # carries the middle hips: seen, massless, touching nothing
        name="middle_bar",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=[0.025, 0.0, 0.0],
        fromto=[0.0, -bar, 0.0, 0.0, bar, 0.0],
        mass=0.0,
        rgba=list(box.rgba),
    )
    nose_x = _as_written(TORSO_X + sx + 0.01)
    torso.add_geom(
        name="nose",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.04, 0.0, 0.0],
        pos=[nose_x, 0.0, sz],
        mass=0.0,
        rgba=white,
    )
    # Tracking cameras live in the torso: "side" looks from the right as the biped's does,
    # "perspective" from behind, right and above, which shows tilt, drift and yaw.
    spec.camera("side").pos = [0.0, -3.2, 0.05]
    perspective = torso.add_camera(
        name="perspective", pos=[-1.5, -1.9, 1.2], mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    )
    perspective.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    perspective.alt.xyaxes = [0.78, -0.62, 0.0, 0.3, 0.38, 0.88]


def _legs(spec) -> None:
    """The biped's right leg copied to each of the six hips, then the biped's legs removed."""
    import mujoco

    spec.copy_during_attach = True
    template, torso = spec.body("right_thigh"), spec.body("torso")
    kinds = (mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT)
    kinds += (mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_SITE)
    for leg in LEGS:
        thigh = torso.add_frame().attach_body(template, f"{leg}_", "")
        for element in [thigh, *(e for kind in kinds for e in thigh.find_all(kind))]:
            element.name = element.name.replace(f"{leg}_right_", f"{leg}_")
        x, y = hip_position(leg)
        thigh.pos = [x, y, 0.0]
        thigh.alt.type = mujoco.mjtOrientation.mjORIENTATION_AXISANGLE
        thigh.alt.axisangle = [1.0, 0.0, 0.0, splay(leg)]
        limb, foot = COLOURS[0 if leg in TRIPODS[0] else 1]
        for geom in thigh.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            geom.rgba = list(foot if geom.name.endswith("_foot") else limb)
    for side in table.LEG_NAMES:
        spec.delete(spec.body(f"{side}_thigh"))


def _servos_sensors_and_home(spec) -> None:
    """A servo of its class on each joint, the layout's sensors and the home keyframe."""
    import mujoco

    from mjwalker.bodies.compose import sensor_source

    for element in [*spec.actuators, *spec.sensors, *spec.keys]:
        spec.delete(element)
    for leg in LEGS:
        for part in ("hip", "knee"):
            joint = f"{leg}_{part}"
            spec.add_actuator(
                spec.find_default(part), name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
    for name in HEXAPOD.sensors:
        kind, objtype, target = sensor_source(name, HEXAPOD)
        spec.add_sensor(name=name, type=kind, objtype=objtype, objname=target)
    home = [_as_written(q, ".4g") for q in home_qpos()]
    spec.add_key(name="home", qpos=home, ctrl=home[7:])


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
    compose=compose_scene,
)
# Stage 2: the hexapod with each leg its own leg of the table (4096 states, 12 actions).
HEXAPOD_LEGS = replace(
    HEXAPOD, name="hexapod_legs", groups=tuple((leg,) for leg in range(len(LEGS))), leg_names=LEGS
)

LAYOUTS = (HEXAPOD, HEXAPOD_LEGS)
