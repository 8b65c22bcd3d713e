"""A body the user brings: a pose map (TOML) that puts any legged MJCF under the lab's table.

A pose map names the MJCF (a path relative to the map, or ``package:path`` inside an installed
Python package), its root (``"rail"``, ``"planar"`` or ``"free"``), its torso and camera, its two
legs in the table's order (right, then left: each its joints, its foot geom and each joint's
angle in the four poses), the fall rule, and optional servo settings. docs/bodies.md: Your own body.

Loading a map (:func:`load`) reads the TOML and gives the body's :class:`Layout`; its model is
composed when the sim loads it (:func:`compose`, with ``mujoco.MjSpec``): the model's motors are
replaced by position servos of the project's recipe, its feet get touch sensors, and the
project's contact recipe is applied (elliptic cone, impratio, friction, solref, only the feet and
the torso touching the floor), each read from ``models/walker.xml``, where they are defined once.
"""

from __future__ import annotations

import functools
import importlib.util
import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from mjwalker.bodies.layout import ROOT_JOINTS, FallRule, Layout, Leg, model_dir
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import poses

POSES = ("down_back", "up_back", "up_forward", "down_forward")  # table.Pose 0..3
TABLE_LEGS = ("right", "left")  # the table's leg 0 and leg 1
HELP = "see docs/bodies.md: Your own body"


def load(path: str | Path) -> Layout:
    """The :class:`Layout` the pose map at ``path`` defines (read once per version of the
    file)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise InvalidArgumentError(f"{path}: pose map not found; pass an existing .toml pose map")
    return _layout(path, path.stat().st_mtime_ns)


@functools.cache
def _layout(path: Path, version: int) -> Layout:
    spec = read(path)
    fall = _table(path, spec, "fall")
    root = _value(path, spec, "root", str)
    if root not in ROOT_JOINTS:
        raise _error(path, f"root {root!r} is not one of {', '.join(ROOT_JOINTS)}")
    legs = _value(path, spec, "legs", list)
    if len(legs) != len(TABLE_LEGS):
        raise _error(path, f"gives {len(legs)} legs: the table moves two, right then left")
    return Layout(
        name=spec.get("name", path.stem),
        scene=str(model_path(path, _value(path, spec, "model", str))),
        legs=tuple(_leg(path, entry) for entry in legs),
        groups=((0,), (1,)),
        leg_names=TABLE_LEGS,
        root=root,
        camera=_value(path, spec, "camera", str),
        fall=FallRule(_value(path, fall, "height", float), _value(path, fall, "tilt", float)),
        torso=spec.get("torso", "torso"),
        compose=functools.partial(compose, path),
    )


def read(path: Path) -> dict[str, Any]:
    """The pose map's TOML, as data."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise _error(path, f"not a TOML pose map ({error}); {HELP}") from None


def model_path(path: Path, model: str) -> Path:
    """The MJCF a map names: ``package:path`` inside an installed package, else a path
    relative to the map."""
    if ":" in model and not Path(model).is_absolute():
        package, inner = model.split(":", 1)
        found = importlib.util.find_spec(package)
        if found is None or not found.submodule_search_locations:
            raise _error(path, f"model {model!r}: no installed package {package!r}")
        where = Path(next(iter(found.submodule_search_locations))) / inner
    else:
        where = (path.parent / model).resolve()
    if not where.is_file():
        raise _error(path, f"model {model!r} not found at {where}; give a path relative to the map")
    return where


def _leg(path: Path, entry: object) -> Leg:
    if not isinstance(entry, dict):
        raise _error(path, f"a leg must be a table ([[legs]]), not {entry!r}")
    name = _value(path, entry, "name", str)
    joints = tuple(_value(path, entry, "joints", list))
    if "foot" not in entry:
        raise _error(path, f'leg {name!r} has no foot: name its foot geom with foot = "..."')
    angles = _table(path, entry, "poses")
    targets = []
    for pose in POSES:
        values = _value(path, angles, pose, list)
        if len(values) != len(joints) or not all(isinstance(v, int | float) for v in values):
            raise _error(
                path, f"leg {name!r}, pose {pose}: give {len(joints)} angles (rad), one a joint"
            )
        targets.append(tuple(float(v) for v in values))
    links = tuple(entry.get("links", ()))
    return Leg(
        name, joints, _value(path, entry, "foot", str), links, poses.MappedLeg(tuple(targets))
    )


def _value(path: Path, table: dict, key: str, kind: type) -> Any:
    if key not in table:
        raise _error(path, f"the pose map lacks {key!r}; {HELP}")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise _error(path, f"{key} must be a {kind.__name__}, not {value!r}")
    return value


def _table(path: Path, table: dict, key: str) -> dict:
    return _value(path, table, key, dict)


def _error(path: Path, problem: str) -> InvalidArgumentError:
    return InvalidArgumentError(f"{path}: {problem}")


# -- the model, composed ---------------------------------------------------------------------------


def compose(path: Path):
    """The ``mujoco.MjSpec`` of the map's body: its MJCF with the project's servos, sensors and
    contact recipe (:mod:`mjwalker.bodies.compose`), checked against the map."""
    from mjwalker.bodies import compose as recipe

    plan, spec_data = load(path), read(path)
    spec = recipe.spec_of(Path(plan.scene), str(path))
    recipe.check_names(spec, plan, str(path))
    recipe.use_servos(spec, plan, spec_data.get("servo", {}), str(path))
    recipe.use_contact(spec, plan)
    recipe.check_poses(spec, plan, str(path))
    recipe.add_sensors(spec, plan)
    return spec


def recipe_source() -> Path:
    """The model that defines the project's servo and contact recipe."""
    return model_dir() / "walker.xml"
