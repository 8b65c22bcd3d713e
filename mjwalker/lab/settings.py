"""Settings as data: every family of settings a frozen dataclass whose fields carry their check,
help and command-line type, and the lab's defaults, each named once. Nothing here imports MuJoCo,
so that the command line's parser (:mod:`mjwalker.app.arguments`), which generates one option per
field, builds without loading the physics.

- :class:`SimSettings`: the sim's action time, fall penalty and physics variations, taken by
  ``WalkerSim``, the dm_control task, ``WalkerSim-v0`` and every sim command (``--friction``, ...).
- :class:`QSettings`: Q-learning's, with the lab's preset (:data:`LAB_Q_SETTINGS`, on the table)
  and the sim's (:data:`SIM_Q_SETTINGS`).
- :class:`VideoSettings` and :class:`ViewSettings`: ``mjwalker video`` and ``mjwalker view``.
- :data:`VARIATION_RANGES` and :func:`draw_variation`: domain randomisation and the robustness
  target of ``mjwalker fidelity``.
- The lab's defaults: :data:`GAMMA`, :data:`WALK_START`, :data:`EVALUATION_STEPS`.
"""

from __future__ import annotations

import secrets
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, TypeVar

import numpy as np

from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import poses

GAMMA = 0.9  # the lab's discount factor, for policy iteration and Q-learning alike
WALK_START = 1  # the first state of the table's walk gait: walks and videos start there
EVALUATION_STEPS = 80  # actions a learnt gait is walked to measure it (ten 8-step cycles)
CAMERA = "side"  # the model's camera that tracks the torso (models/scene.xml)

DEFAULT_ACTION_TIME = 0.8  # s of sim time per action (mjwalker.physics.action: why so slow)
# Subtracted from the reward (m of displacement) when the body falls: worth more than two pushes,
# so that gaits which fall and drag the crouched body along do not pay.
DEFAULT_FALL_PENALTY = 1.0


def fresh_seed() -> int:
    """A seed drawn from the system's entropy, for a run not given one: drawn first, then
    used, told and recorded, so that the run can be repeated."""
    return secrets.randbits(32)


def setting(default: Any, check: Callable[[Any], Any], help: str, kind: type | None = float) -> Any:
    """A settings field: its default, its ``check`` (value -> canonical value, or
    InvalidArgumentError), a ``help`` line and the ``kind`` its command-line option parses as
    (None: it has no option of its own)."""
    return field(default=default, metadata={"check": check, "help": help, "kind": kind})


def options_of(family: type) -> list:
    """The fields of a settings ``family`` that are command-line options (``--action-time``,
    ...), each by its ``kind``."""
    return [item for item in fields(family) if item.metadata["kind"] is not None]


def _table_reward(value: Any) -> tuple[tuple[float, ...], ...]:
    matrix = validate.matrix(value, "table_reward", (16, 4))
    return tuple(tuple(float(r) for r in row) for row in matrix)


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


@dataclass(frozen=True)
class SimSettings(Settings):
    """The sim's settings. ``WalkerSim``, the dm_control task (:mod:`mjwalker.clients.dm`),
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
    # The reward's other terms (mjwalker.physics.rules.reward_terms), as Gymnasium's MuJoCo envs
    # weigh
    # theirs; the defaults give the mission's reward, forward displacement minus the fall penalty.
    forward_reward_weight: float = setting(
        1.0, _real("forward_reward_weight", -1e6, 1e6), "reward per m of forward displacement"
    )
    energy_cost_weight: float = setting(
        0.0,
        _real("energy_cost_weight", 0.0, 1e6),
        "reward subtracted per J of positive actuator work",
    )
    flight_cost_weight: float = setting(
        0.0,
        _real("flight_cost_weight", 0.0, 1e6),
        "reward subtracted per action spent wholly in the air (x the fraction in the air)",
    )
    slide: str = setting(
        poses.DEFAULT_SLIDE,
        lambda value: validate.choice(value, "slide", poses.SLIDE_DESIGNS),
        "how a slide (a down leg sweeping while the other is down) moves the leg: "
        + ", ".join(poses.SLIDE_DESIGNS),
        kind=str,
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

    # The reward in place of the terms above: None (the sim's own), or the table's R[s, a] (16
    # rows of 4), each transition rewarded with R of its observed pair (the state the sim read
    # before the action, the action); a fall gets R of its pair too, as the lab's rewards give
    # the pairs the table calls falls their fall's reward (mjwalker.physics.action.describe).
    table_reward: tuple[tuple[float, ...], ...] | None = setting(
        None,
        _or_none(_table_reward),
        "the table's reward R[s, a] (16x4) for each transition's observed pair, in place of the "
        "sim's (learn --env sim --reward)",
        kind=None,
    )
    # Which body: a name of mjwalker.bodies.registry, or a pose map file; looked up when loaded
    body: str = setting(
        "biped",
        validate.body,
        "the body: biped (on its planar rail), hexapod (free, its tripods the table's legs), "
        "another registered body, or a pose map FILE.toml (docs/bodies.md: Your own body)",
        kind=str,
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


@dataclass(frozen=True)
class QSettings(Settings):
    """Q-learning's hyper-parameters but the discount; the defaults are the lab's, those of
    :func:`mjwalker.lab.solvers.q_learning`."""

    steps: int = setting(
        10_000,
        validate.steps,
        f"actions to take, at most {validate.MAX_STEPS} on the table and "
        f"{validate.MAX_SIM_STEPS} in the sim",
        int,
    )
    eta: float = setting(0.5, validate.eta, "learning rate (alpha) in (0, 1]")
    epsilon: float = setting(0.3, validate.epsilon, "exploration rate in [0, 1]")
    epsilon_final: float | None = setting(
        None, _or_none(validate.epsilon), "let epsilon fall linearly to this over the run"
    )
    q0: float = setting(0.0, validate.q0, "initial Q values; optimism explores")

    def options(self) -> dict:
        """The keyword arguments of :func:`mjwalker.lab.solvers.q_learning` but ``steps``."""
        return {name: value for name, value in asdict(self).items() if name != "steps"}


LAB_Q_SETTINGS = QSettings()
# In the sim, optimistic initial values explore and epsilon falls to 0, so that the last actions
# are greedy walking: the sim is not exactly Markov in the 16 states.
SIM_Q_SETTINGS = QSettings(steps=3000, eta=0.3, epsilon=0.1, epsilon_final=0.0, q0=1.0)
Q_PRESETS = {"table": LAB_Q_SETTINGS, "sim": SIM_Q_SETTINGS}


def q_settings(env: str, **given: object) -> QSettings:
    """The Q-learning settings for ``env`` ("table" or "sim"), with the ``given`` ones that are
    not None in place of its defaults."""
    changes = {name: value for name, value in given.items() if value is not None}
    return QSettings.of(Q_PRESETS[env], **changes)


@dataclass(frozen=True)
class VideoSettings(Settings):
    """What ``mjwalker video`` films: how long, how large, how often, from which camera."""

    seconds: float = setting(
        10.0,
        lambda value: validate.duration(value, "seconds", validate.MAX_SECONDS),
        f"sim seconds to film, at most {validate.MAX_SECONDS:g}",
    )
    width: int = setting(
        640,
        lambda value: validate.integer(value, "width", 1, validate.MAX_WIDTH),
        f"frame width in pixels, at most {validate.MAX_WIDTH} (MP4: rounded up to even)",
        int,
    )
    height: int = setting(
        480,
        lambda value: validate.integer(value, "height", 1, validate.MAX_HEIGHT),
        f"frame height in pixels, at most {validate.MAX_HEIGHT} (MP4: rounded up to even)",
        int,
    )
    fps: int = setting(
        30,
        lambda value: validate.integer(value, "fps", 1, validate.MAX_FPS),
        f"frames per second of sim time, at most {validate.MAX_FPS}",
        int,
    )
    camera: str = setting(CAMERA, str, "camera name", str)


@dataclass(frozen=True)
class ViewSettings(Settings):
    """How ``mjwalker view`` shows the robot: for how long, how fast."""

    seconds: float | None = setting(
        None,
        _or_none(lambda value: validate.duration(value, "seconds", validate.MAX_VIEW_SECONDS)),
        "close the viewer after this many seconds (default: when you close it)",
    )
    speed: float = setting(1.0, validate.speed, "sim time per second of wall time")
