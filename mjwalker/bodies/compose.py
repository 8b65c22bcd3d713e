"""The project's recipe, composed into a model with ``mujoco.MjSpec``: position servos, the
contact recipe and the named sensors the sim reads.

The recipe is defined once, in ``models/walker.xml``: its ``walker`` default class holds the
servo (kp, kv, force limit) and the leg joints' damping and armature, its ``foot`` class the
contact (friction, solref) and its ``<option>`` the solver (timestep, integrator, elliptic cone,
impratio). :func:`recipe` reads them from there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from mjwalker.bodies.layout import ROOT_JOINTS, Layout, model_dir
from mjwalker.core.errors import InvalidArgumentError, InvalidModelError

SHELL = 0.002  # m, a touch sensor's zone reaches this far past its geom
HIDDEN = 5  # site group hidden in MuJoCo's renderer and viewer by default


@dataclass(frozen=True)
class Recipe:
    """The project's servo, joint and contact settings, as ``models/walker.xml`` defines them."""

    kp: float  # N m / rad
    kv: float  # N m s / rad
    force: float  # N m, the servo's force limit
    damping: float  # N m s / rad, each leg joint's
    armature: float  # kg m^2
    friction: tuple[float, float, float]  # of the feet and the floor
    solref: tuple[float, float]
    timestep: float
    integrator: int
    cone: int
    impratio: float


@functools.cache
def recipe() -> Recipe:
    """The recipe, read from ``models/walker.xml``."""
    walker = mujoco.MjSpec.from_file(str(model_dir() / "walker.xml"))
    servo, foot = walker.find_default("walker"), walker.find_default("foot")
    option = walker.option
    return Recipe(
        kp=float(servo.actuator.gainprm[0]),
        kv=float(-servo.actuator.biasprm[2]),
        force=float(servo.actuator.forcerange[1]),
        damping=float(servo.joint.damping[0]),
        armature=float(servo.joint.armature),
        friction=tuple(float(f) for f in foot.geom.friction),
        solref=tuple(float(s) for s in foot.geom.solref),
        timestep=option.timestep,
        integrator=option.integrator,
        cone=option.cone,
        impratio=option.impratio,
    )


def spec_of(path: Path, where: str) -> mujoco.MjSpec:
    """The MJCF at ``path`` as an ``MjSpec``, its parse errors as one line."""
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as error:
        raise InvalidModelError(f"{where}: MuJoCo cannot load {path}: {_one_line(error)}") from None


def _one_line(error: Exception) -> str:
    return " ".join(line.strip() for line in str(error).splitlines() if line.strip())


def check_names(spec: mujoco.MjSpec, plan: Layout, where: str) -> None:
    """Raise, naming the fix, unless the model has every joint, geom, body and camera the map
    names."""
    joints = {joint.name for joint in spec.joints}
    geoms = {geom.name for geom in spec.geoms}
    wanted = [
        *(("root joint", name, joints) for name in ROOT_JOINTS[plan.root]),
        *(("joint", name, joints) for name in plan.joints),
        *(("foot geom", name, geoms) for name in plan.feet),
        ("torso geom", plan.torso, geoms),
        ("floor geom", "floor", geoms),
        ("camera", plan.camera, {camera.name for camera in spec.cameras}),
        ("torso body", plan.torso, {body.name for body in spec.bodies}),
    ]
    for kind, name, present in wanted:
        if name not in present:
            known = ", ".join(sorted(n for n in present if n)) or "none"
            raise InvalidArgumentError(
                f"{where}: the model has no {kind} {name!r}; name one of its own ({known})"
            )


def use_servos(spec: mujoco.MjSpec, plan: Layout, servo: dict, where: str) -> None:
    """Replace the model's actuators with a position servo on each leg joint, named after it:
    the recipe's gains and force limit unless the map's ``[servo]`` (or its ``[servo.joint.NAME]``)
    sets them; the leg joints get the recipe's damping and armature."""
    base = recipe()
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for name in plan.joints:
        own = {**servo, **servo.get("joint", {}).get(name, {})}
        unknown = set(own) - {"kp", "kv", "force", "joint"}
        if unknown:
            raise InvalidArgumentError(
                f"{where}: [servo] has no setting {sorted(unknown)[0]!r}; use kp, kv or force"
            )
        joint = spec.joint(name)
        joint.damping[0], joint.armature = base.damping, base.armature
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=own.get("kp", base.kp), kv=own.get("kv", base.kv))
        force = own.get("force", base.force)
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-force, force]


def use_contact(spec: mujoco.MjSpec, plan: Layout) -> None:
    """The recipe's solver and contact: its option, its friction and solref on the feet and the
    floor, and nothing of the body but its feet and its torso touching anything."""
    base = recipe()
    option = spec.option
    option.timestep, option.integrator = base.timestep, base.integrator
    option.cone, option.impratio = base.cone, base.impratio
    touching = {*plan.feet, plan.torso, "floor"}
    for geom in spec.geoms:
        if geom.name in touching:
            geom.friction, geom.solref = list(base.friction), list(base.solref)
    for geom in spec.body(plan.torso).find_all(mujoco.mjtObj.mjOBJ_GEOM):
        if geom.name not in touching:
            geom.contype = geom.conaffinity = 0


def check_poses(spec: mujoco.MjSpec, plan: Layout, where: str) -> None:
    """Raise, naming the fix, where a pose's angle lies outside its joint's range."""
    model = compiled(spec, where)
    for leg in plan.legs:
        for pose, targets in enumerate(leg.shape.targets):
            for name, angle in zip(leg.joints, targets, strict=True):
                joint = model.joint(name)
                low, high = joint.range
                if joint.limited[0] and not low <= angle <= high:
                    raise InvalidArgumentError(
                        f"{where}: leg {leg.name!r} puts {name} at {angle:g} rad in pose "
                        f"{pose}, outside its range {low:.4g}..{high:.4g} rad; choose an angle "
                        "inside it"
                    )


def compiled(spec: mujoco.MjSpec, where: str) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as error:
        raise InvalidModelError(f"{where}: MuJoCo cannot compile it: {_one_line(error)}") from None


def add_sensors(spec: mujoco.MjSpec, plan: Layout) -> None:
    """A touch zone on each foot and round the torso, a site at the torso's origin, and every
    sensor the layout names (:attr:`Layout.sensors`)."""
    model = compiled(spec, plan.name)
    for foot in plan.feet:
        _add_shell(spec, model, foot, foot)
    _add_shell(spec, model, plan.torso, "torso_touch")
    spec.body(plan.torso).add_site(name="torso", group=HIDDEN)
    for name in plan.sensors:
        kind, objtype, target = sensor_source(name, plan)
        spec.add_sensor(name=name, type=kind, objtype=objtype, objname=target)


def _add_shell(spec: mujoco.MjSpec, model: mujoco.MjModel, geom: str, site: str) -> None:
    """A hidden site of geom ``geom``'s shape, ``SHELL`` larger, where the geom is."""
    g = model.geom(geom)
    size = np.array(g.size, dtype=float)
    grown = {0: [0, 1, 2], 2: [0], 3: [0], 5: [0], 6: [0, 1, 2]}.get(int(g.type[0]), [0])
    size[grown] += SHELL
    spec.body(model.body(int(g.bodyid[0])).name).add_site(
        name=site,
        type=mujoco.mjtGeom(int(g.type[0])),
        size=size,
        pos=g.pos,
        quat=g.quat,
        group=HIDDEN,
    )


def sensor_source(name: str, plan: Layout) -> tuple[int, int, str]:
    """What the layout's sensor ``name`` measures: its type, its object's type and name."""
    sensor, obj = mujoco.mjtSensor, mujoco.mjtObj
    site = obj.mjOBJ_SITE
    if name == "torso_touch":
        return sensor.mjSENS_TOUCH, site, name
    if name.endswith("_touch"):
        return sensor.mjSENS_TOUCH, site, name.removesuffix("_touch")
    frames = {
        "pos": sensor.mjSENS_FRAMEPOS,
        "linvel": sensor.mjSENS_FRAMELINVEL,
        "angvel": sensor.mjSENS_FRAMEANGVEL,
        "quat": sensor.mjSENS_FRAMEQUAT,
    }
    owner, kind = name.rsplit("_", 1)
    if owner == "torso" or owner in plan.feet:
        return frames[kind], site, owner
    joints = {
        "pos": (sensor.mjSENS_JOINTPOS, obj.mjOBJ_JOINT),
        "vel": (sensor.mjSENS_JOINTVEL, obj.mjOBJ_JOINT),
        "frc": (sensor.mjSENS_ACTUATORFRC, obj.mjOBJ_ACTUATOR),
    }
    return (*joints[kind], owner)
