"""The bodies by name: the package's own (each module of :mod:`mjwalker.bodies` that defines
``LAYOUTS``), every pose map shipped in its models folder, and any pose map file a user brings
(:mod:`mjwalker.bodies.posemap`). A body is looked up, never sniffed from a model; adding one is
a module or a pose map, and nothing here changes."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import mjwalker.bodies
from mjwalker.bodies import posemap
from mjwalker.bodies.layout import Layout, model_dir
from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError

MACHINERY = {"compose", "layout", "posemap", "registry"}  # the modules that define no body


def _built_in() -> dict[str, Layout]:
    found: dict[str, Layout] = {}
    for module in pkgutil.iter_modules(mjwalker.bodies.__path__):
        if module.name not in MACHINERY:
            imported = importlib.import_module(f"mjwalker.bodies.{module.name}")
            found |= {layout.name: layout for layout in getattr(imported, "LAYOUTS", ())}
    return found


BUILT_IN = _built_in()


def shipped_maps() -> dict[str, Path]:
    """The pose maps in the models folder, by name (the file's stem)."""
    return {path.stem: path for path in sorted(model_dir().glob("*.toml"))}


def names() -> list[str]:
    """Every body a name selects."""
    return [*BUILT_IN, *shipped_maps()]


def table_bodies() -> list[str]:
    """The bodies with the lab's two table legs (16 states, 4 actions): those the commands take."""
    return [name for name in names() if get(name).n_legs == 2]


def get(body: str | Path | Layout) -> Layout:
    """The body named ``body`` (see :func:`names`), or the one a pose map file defines."""
    if isinstance(body, Layout):
        return body
    text = str(body)
    if text in BUILT_IN:
        return BUILT_IN[text]
    shipped = shipped_maps()
    if text in shipped:
        return posemap.load(shipped[text])
    if text.endswith(".toml") or Path(text).is_file():
        return posemap.load(Path(text))
    raise InvalidArgumentError(
        f"unknown body {text!r}: use one of {', '.join(names())}, or a pose map file (.toml)"
        f"{validate.did_you_mean(text, names())}"
    )
