"""Settings as data: every family of settings a frozen dataclass whose fields carry their check
and help, and the lab's defaults, each named once. Nothing here imports MuJoCo, so that the
command line's parser (:mod:`mjwalker.arguments`), which generates one option per field, builds
without loading the physics.

- :class:`SimSettings`: the sim's action time, fall penalty and physics variations, taken by
  ``WalkerSim``, the dm_control task, ``WalkerSim-v0`` and every sim command (``--friction``, ...).
- :data:`VARIATION_RANGES` and :func:`draw_variation`: domain randomisation and the robustness
  target of ``mjwalker fidelity``.
- The lab's defaults: :data:`GAMMA`, :data:`WALK_START`, :data:`EVALUATION_STEPS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import Field, dataclass, field, fields, replace
from typing import Any, TypeVar

import numpy as np

from mjwalker import validate
from mjwalker.errors import InvalidArgumentError

GAMMA = 0.9  # the lab's discount factor, for policy iteration and Q-learning alike
WALK_START = 1  # the first state of the table's walk gait: walks and videos start there
EVALUATION_STEPS = 80  # actions a learnt gait is walked to measure it (ten 8-step cycles)

DEFAULT_ACTION_TIME = 0.8  # s of sim time per action (mjwalker.body: why so slow)
# Subtracted from the reward (m of displacement) when the body falls: worth more than two pushes,
# so that gaits which fall and drag the crouched body along do not pay.
DEFAULT_FALL_PENALTY = 1.0


def setting(default: Any, check: Callable[[Any], Any], help: str) -> Any:
    """A settings field: its default, its ``check`` (value -> canonical value, or
    InvalidArgumentError) and a ``help`` line for the command line."""
    return field(default=default, metadata={"check": check, "help": help})


def _or_none(check: Callable[[Any], Any]) -> Callable[[Any], Any]:
    return lambda value: None if value is None else check(value)


def _real(name: str, low: float, high: float) -> Callable[[Any], float]:
    return lambda value: validate.real(value, name, low, high)


S = TypeVar("S", bound="Settings")


class Settings:
    """What every settings dataclass shares: each field checked once, in ``__post_init__``, and
    ``of()`` to change some by name."""

    def __post_init__(self) -> None:
        for item in fields(self):  # type: ignore[arg-type]
            checked = item.metadata["check"](getattr(self, item.name))
            object.__setattr__(self, item.name, checked)

    @classmethod
    def of(cls: type[S], settings: S | None = None, **changes: Any) -> S:
        """``settings`` (default: the defaults) with ``changes``; an unknown name is an error."""
        names = [item.name for item in fields(cls)]  # type: ignore[arg-type]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            kind = cls.__name__.removesuffix("Settings").lower() or "a"
            raise InvalidArgumentError(
                f"unknown {kind} setting {unknown[0]!r}: use one of {', '.join(names)}"
            )
        return replace(settings or cls(), **changes)  # type: ignore[type-var]

    @classmethod
    def options(cls) -> tuple[Field, ...]:
        """The fields, for generating command-line options."""
        return fields(cls)  # type: ignore[arg-type]


@dataclass(frozen=True)
class SimSettings(Settings):
    """The sim's settings. ``WalkerSim``, the dm_control task (:mod:`mjwalker.dm`),
    ``WalkerSim-v0`` and the CLI (one ``--option`` per field) all take them as keyword arguments:
    a new setting is one field here plus its use in the sim."""

    action_time: float = setting(
        DEFAULT_ACTION_TIME,
        lambda value: validate.duration(value, "action_time", validate.MAX_ACTION_TIME),
        "sim seconds per action",
    )
    fall_penalty: float = setting(
        DEFAULT_FALL_PENALTY,
        _real("fall_penalty", 0.0, 1e6),
        "reward subtracted when an action takes the body from standing to down",
    )
    # Physics variations, each relative to the model as loaded; None means the model's own value.
    timestep: float | None = setting(
        None, _or_none(_real("timestep", 1e-5, 0.01)), "physics timestep in s"
    )
    friction: float | None = setting(
        None,
        _or_none(_real("friction", 0.05, 5.0)),
        "sliding friction of the feet and the floor",
    )
    torso_mass_scale: float = setting(
        1.0, _real("torso_mass_scale", 0.1, 10.0), "torso mass and inertia factor"
    )
    leg_mass_scale: float = setting(
        1.0, _real("leg_mass_scale", 0.1, 10.0), "leg mass and inertia factor"
    )
    kp_scale: float = setting(1.0, _real("kp_scale", 0.1, 10.0), "servo stiffness factor")
    slope: float = setting(
        0.0, _real("slope", -30.0, 30.0), "floor slope in degrees, + uphill (as tilted gravity)"
    )
    joint_noise: float = setting(
        0.0,
        _real("joint_noise", 0.0, 0.5),
        "std (rad) of Gaussian noise on the joint reading before discretisation",
    )


class SettingsView:
    """Read-only shortcuts to the fields of ``self.settings`` that most users read."""

    settings: SimSettings

    @property
    def action_time(self) -> float:
        return self.settings.action_time

    @property
    def fall_penalty(self) -> float:
        return self.settings.fall_penalty


# The ranges of domain randomisation and of the robustness target (a SimSettings field each).
VARIATION_RANGES: dict[str, tuple[float, float]] = {
    "friction": (0.6, 1.5),
    "torso_mass_scale": (0.7, 1.3),
    "leg_mass_scale": (0.7, 1.3),
    "kp_scale": (0.7, 1.3),
    "slope": (-5.0, 5.0),  # degrees, + uphill
    "joint_noise": (0.02, 0.02),  # rad, std of the joint reading
}


def draw_variation(rng: np.random.Generator) -> dict[str, float]:
    """One physics variation drawn uniformly from VARIATION_RANGES with ``rng``."""
    return {name: float(rng.uniform(low, high)) for name, (low, high) in VARIATION_RANGES.items()}
