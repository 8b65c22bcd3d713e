"""The body's model: loaded (or composed) and checked to hold the body, and given the physics
variations of a :class:`~mjwalker.lab.settings.SimSettings`, each relative to the model as loaded.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import mujoco
import numpy as np

from mjwalker.bodies import registry
from mjwalker.bodies.layout import Layout
from mjwalker.core.errors import InvalidModelError, ModelNotFoundError
from mjwalker.lab.settings import SimSettings


def load_model(
    path: str | Path | None = None, *, textures: bool = True, body: str | Layout = "biped"
) -> mujoco.MjModel:
    """The model of ``body`` (a name of :func:`mjwalker.bodies.registry.names`, a pose map file,
    or a :class:`Layout`): its packaged scene, the one its pose map composes, or the MJCF scene
    at ``path``, checked to hold that body. ``textures=False`` leaves out its textures, which
    only pictures use: the packaged scene's model shrinks from 5 MB to 25 kB, with bit-identical
    physics (for many bodies at once)."""
    plan = registry.get(body)
    if path is None and plan.compose is not None:
        where, spec = plan.scene, plan.compose()
    else:
        where = Path(path) if path is not None else plan.scene_path
        if not where.is_file():
            raise ModelNotFoundError(f"{where}: model file not found; pass an existing MJCF file")
        spec = None if textures else _loaded(mujoco.MjSpec.from_file, where)
    if spec is None:
        model = _loaded(mujoco.MjModel.from_xml_path, where)
    else:
        model = _loaded(lambda _: _compiled(spec, textures), where)
    _check_holds(model, plan, where)
    return model


def _check_holds(model: mujoco.MjModel, plan: Layout, where: Path | str) -> None:
    """Raise unless ``model`` has every element the sim reads of ``plan`` by name."""
    missing = [
        f"{kind} {name}"
        for kind, names in plan.elements.items()
        for name in names
        if mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name) < 0
    ]
    if missing:
        body = "" if plan.name == "biped" else f"{plan.name} "
        raise InvalidModelError(
            f"{where}: not the {body}walker model, it lacks {', '.join(missing)}"
        )


def _loaded(load, where: Path | str):
    """``load(str(where))``, MuJoCo's parse or compile error (over several lines) as one."""
    try:
        return load(str(where))
    except ValueError as error:
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        raise InvalidModelError(f"{where}: MuJoCo cannot load it: {' '.join(lines)}") from None


def _compiled(spec: mujoco.MjSpec, textures: bool) -> mujoco.MjModel:
    """``spec`` compiled, without its textures unless ``textures``."""
    if not textures:
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        for texture in list(spec.textures):
            spec.delete(texture)
    return spec.compile()


def varied_model(
    nominal: mujoco.MjModel, settings: SimSettings, plan: Layout | None = None
) -> mujoco.MjModel:
    """A copy of ``nominal`` (a model of ``settings.body``, or of ``plan``) with the physics
    variations of ``settings``."""
    model = copy.copy(nominal)
    set_physics(model, settings, nominal, plan)
    return model


def set_physics(
    model: mujoco.MjModel,
    settings: SimSettings,
    nominal: mujoco.MjModel,
    plan: Layout | None = None,
) -> None:
    """Give ``model`` (of ``settings.body``, or of ``plan``) the physics variations of
    ``settings``, each relative to ``nominal`` (the model as loaded), so that setting them again
    never compounds."""
    plan = registry.get(settings.body if plan is None else plan)
    model.opt.timestep = settings.timestep or nominal.opt.timestep
    tilt = math.radians(settings.slope)  # uphill: gravity leans back, against walking forward
    g = float(np.linalg.norm(nominal.opt.gravity))
    model.opt.gravity[:] = (-g * math.sin(tilt), 0.0, -g * math.cos(tilt))
    for name in ("floor", *plan.feet):
        geom = model.geom(name).id
        given = settings.friction
        model.geom_friction[geom, 0] = nominal.geom_friction[geom, 0] if given is None else given
    scales = {plan.torso: settings.torso_mass_scale} | dict.fromkeys(
        plan.leg_bodies, settings.leg_mass_scale
    )
    for name, scale in scales.items():
        body = model.body(name).id
        model.body_mass[body] = nominal.body_mass[body] * scale
        model.body_inertia[body] = nominal.body_inertia[body] * scale
    # A position servo's force is kp (target - q) - kv qdot: gain kp, bias -kp q.
    model.actuator_gainprm[:, 0] = nominal.actuator_gainprm[:, 0] * settings.kp_scale
    model.actuator_biasprm[:, 1] = nominal.actuator_biasprm[:, 1] * settings.kp_scale


def gravity(model: mujoco.MjModel) -> float:
    """The magnitude of the model's gravity, m/s^2."""
    return float(np.linalg.norm(model.opt.gravity))
