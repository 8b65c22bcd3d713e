"""The MuJoCo body under the abstract robot: its measurements, the sim settings, ``WalkerSim``.

Poses
    :mod:`mjwalker.poses` turns each leg pose into hip and knee targets (and joint angles back into
    a state); this module drives the MuJoCo body with them.

Actions
    An action (:func:`leg_move`: which leg, from which pose to which) eases that leg's joint targets
    in along a cosine ramp over ``EASE_FRACTION`` of ``action_time``, moving them every
    ``CONTROL_PERIOD`` (:func:`action_steps`), then holds them for the rest of ``action_time``
    before the state is read back. The ramp is slow enough for the push to be quasi-static: the
    stance foot stays put and the body moves as far as the leg's stroke carries it
    (:mod:`mjwalker.fidelity` measures it).

Physics variations
    :class:`SimSettings` also holds the timestep, friction, mass and servo-stiffness factors,
    slope and joint-reading noise; :func:`set_physics` applies them to the loaded model.

Falls and reward
    The torso's height and its floor contact say whether the body is standing or down
    (:func:`is_down`); they do not change the state: with both legs up the body rests on its bent
    legs (a crouch), which is the table's both-up state, reported as down. An action *falls* when it
    takes the body from standing to down (:func:`fall_edge`), and its :func:`reward` is the torso's
    forward displacement minus ``fall_penalty`` on a fall.
"""

from __future__ import annotations

import contextlib
import copy
import math
import threading
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjwalker import table, validate
from mjwalker.errors import (
    ConcurrentUseError,
    InvalidArgumentError,
    InvalidModelError,
    ModelNotFoundError,
    PhysicsError,
)
from mjwalker.poses import (  # noqa: F401  (the pose geometry, re-exported for sim users)
    DOWN_BEND,
    FOOT_RADIUS,
    LEG_ANGLE,
    LINK_LENGTH,
    STAND_HEIGHT,
    UP_BEND,
    UP_THRESHOLD,
    discretise,
    down_bend,
    ease_schedule,
    joint_targets,
    leg_pose,
    pose_geometry,
    pose_targets,
)
from mjwalker.table import leg_move  # noqa: F401  (the action's leg move, defined with the table)

# m, torso origin (hip) height below which the body is down; standing: 0.49, crouching: 0.36. The
# torso's underside is at its origin, so a torso touching the floor is always below this too.
FALL_HEIGHT = 0.42
# An action eases its targets in over EASE_FRACTION of action_time, moving them every
# CONTROL_PERIOD, then holds them. At 0.8 s a push (the hip's 0.36 m stroke) peaks at about 0.6 g
# of torso acceleration, well inside what friction 1 gives, so the stance foot stays put; a few
# big target steps instead would jerk the body.
DEFAULT_ACTION_TIME = 0.8  # s of sim time per action
EASE_FRACTION = 0.9
CONTROL_PERIOD = 0.002  # s between target updates while easing
SETTLE_TIME = 0.5  # s the body rests after being put into a state by reset()
# Subtracted from the reward (m of displacement) when the body falls: worth more than two pushes,
# so that gaits which fall and drag the crouched body along do not pay.
DEFAULT_FALL_PENALTY = 1.0
# m, torso x outside this (or z outside 0..2 m) counts as a physics fault; the longest walk the
# CLI allows (validate.MAX_CYCLES cycles of at most 16 actions) covers well under 1e4 m.
ARENA = (-1e6, 1e6)

LEGS = table.LEG_NAMES
# What Body reads from a model; load_model checks that a scene has them all.
WALKER_ELEMENTS = {
    "joint": ["rootx", "rootz", *(f"{leg}_{part}" for leg in LEGS for part in ("hip", "knee"))],
    "actuator": [f"{leg}_{part}" for leg in LEGS for part in ("hip", "knee")],
    "body": ["torso"],
    "geom": ["floor", "torso", *(f"{leg}_foot" for leg in LEGS)],
}
# States with a leg on the floor; in the others (5, 6, 9, 10) both legs are up: the body is down.
STANDING_STATES = [s for s in range(table.N_STATES) if not all(p.up for p in table.decode(s))]
SAVED_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _setting(default: Any, check: Callable[[Any], Any], help: str) -> Any:
    return field(default=default, metadata={"check": check, "help": help})


def _or_none(value: Any, check: Callable[[Any], Any]) -> Any:
    return None if value is None else check(value)


def _scale(value: Any, name: str) -> float:
    return validate.real(value, name, 0.1, 10.0)


@dataclass(frozen=True)
class SimSettings:
    """The sim's settings, each checked once, here. ``WalkerSim``, the dm_control task
    (:mod:`mjwalker.dm`), ``WalkerSim-v0`` and the CLI (one ``--option`` per field) all take them as
    keyword arguments: a new setting is one field here plus its use in the sim.

    Each field's metadata holds its ``check`` (value -> canonical value, or InvalidArgumentError)
    and a ``help`` line for the CLI.
    """

    action_time: float = _setting(
        DEFAULT_ACTION_TIME,
        lambda value: validate.duration(value, "action_time", validate.MAX_ACTION_TIME),
        "sim seconds per action",
    )
    fall_penalty: float = _setting(
        DEFAULT_FALL_PENALTY,
        lambda value: validate.real(value, "fall_penalty", 0.0, 1e6),
        "reward subtracted when an action takes the body from standing to down",
    )
    # Physics variations; None means the model's own value.
    timestep: float | None = _setting(
        None,
        lambda value: _or_none(value, lambda v: validate.real(v, "timestep", 1e-5, 0.01)),
        "physics timestep in s",
    )
    friction: float | None = _setting(
        None,
        lambda value: _or_none(value, lambda v: validate.real(v, "friction", 0.05, 5.0)),
        "sliding friction of the feet and the floor",
    )
    torso_mass_scale: float = _setting(
        1.0, lambda value: _scale(value, "torso_mass_scale"), "torso mass and inertia factor"
    )
    leg_mass_scale: float = _setting(
        1.0, lambda value: _scale(value, "leg_mass_scale"), "leg mass and inertia factor"
    )
    kp_scale: float = _setting(
        1.0, lambda value: _scale(value, "kp_scale"), "servo stiffness factor"
    )
    slope: float = _setting(
        0.0,
        lambda value: validate.real(value, "slope", -30.0, 30.0),
        "floor slope in degrees, + uphill (as tilted gravity)",
    )
    joint_noise: float = _setting(
        0.0,
        lambda value: validate.real(value, "joint_noise", 0.0, 0.5),
        "std (rad) of Gaussian noise on the joint reading before discretisation",
    )

    def __post_init__(self) -> None:
        for setting in fields(self):
            checked = setting.metadata["check"](getattr(self, setting.name))
            object.__setattr__(self, setting.name, checked)

    @classmethod
    def of(cls, settings: SimSettings | None = None, **changes: Any) -> SimSettings:
        """``settings`` (default: the defaults) with ``changes``; an unknown name is an error."""
        names = [setting.name for setting in fields(cls)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise InvalidArgumentError(
                f"unknown sim setting {unknown[0]!r}: use one of {', '.join(names)}"
            )
        return replace(settings or cls(), **changes)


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


LEG_BODIES = [f"{leg}_{part}" for leg in table.LEG_NAMES for part in ("thigh", "shin")]


def set_physics(model: mujoco.MjModel, settings: SimSettings, nominal: mujoco.MjModel) -> None:
    """Give ``model`` the physics variations of ``settings``, each relative to ``nominal`` (the
    model as loaded), so that setting them again never compounds."""
    model.opt.timestep = settings.timestep or nominal.opt.timestep
    tilt = math.radians(settings.slope)  # uphill: gravity leans back, against walking forward
    g = float(np.linalg.norm(nominal.opt.gravity))
    model.opt.gravity[:] = (-g * math.sin(tilt), 0.0, -g * math.cos(tilt))
    for name in ("floor", *(f"{leg}_foot" for leg in table.LEG_NAMES)):
        geom = model.geom(name).id
        given = settings.friction
        model.geom_friction[geom, 0] = nominal.geom_friction[geom, 0] if given is None else given
    scales = {"torso": settings.torso_mass_scale} | dict.fromkeys(
        LEG_BODIES, settings.leg_mass_scale
    )
    for name, scale in scales.items():
        body = model.body(name).id
        model.body_mass[body] = nominal.body_mass[body] * scale
        model.body_inertia[body] = nominal.body_inertia[body] * scale
    # A position servo's force is kp (target - q) - kv qdot: gain kp, bias -kp q.
    model.actuator_gainprm[:, 0] = nominal.actuator_gainprm[:, 0] * settings.kp_scale
    model.actuator_biasprm[:, 1] = nominal.actuator_biasprm[:, 1] * settings.kp_scale


class SettingsView:
    """Read-only shortcuts to the fields of ``self.settings`` that most users read."""

    settings: SimSettings

    @property
    def action_time(self) -> float:
        return self.settings.action_time

    @property
    def fall_penalty(self) -> float:
        return self.settings.fall_penalty


def model_dir() -> Path:
    """The folder with ``scene.xml`` and ``walker.xml``: ``mjwalker/models`` in an installed
    package, or the top-level ``models/`` of a source checkout (and an editable install)."""
    from importlib.resources import files

    installed = Path(str(files("mjwalker").joinpath("models")))
    source = Path(__file__).resolve().parent.parent / "models"
    for folder in (installed, source):
        if (folder / "scene.xml").is_file():
            return folder
    raise ModelNotFoundError(
        "cannot find models/scene.xml: reinstall mjwalker (pip install .) or run from its checkout"
    )


def check_start_state(spec: object) -> int | str:
    """A start state: 0..15, or "random" (a standing state drawn when the episode starts)."""
    return spec if isinstance(spec, str) and spec == "random" else validate.state(spec)


def start_state(spec: object, rng: np.random.Generator | np.random.RandomState) -> int:
    """``spec`` as a state, or a standing state drawn with ``rng`` when ``spec`` is "random"."""
    spec = check_start_state(spec)
    return int(rng.choice(STANDING_STATES)) if spec == "random" else spec


def load_model(path: str | Path | None = None) -> mujoco.MjModel:
    """The MJCF scene at ``path`` (default: the packaged one), checked to hold the walker."""
    path = Path(path) if path is not None else model_dir() / "scene.xml"
    if not path.is_file():
        raise ModelNotFoundError(f"{path}: model file not found; pass an existing MJCF file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as error:  # MuJoCo's parse and compile errors, over several lines
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        raise InvalidModelError(f"{path}: MuJoCo cannot load it: {' '.join(lines)}") from None
    missing = [
        f"{kind} {name}"
        for kind, names in WALKER_ELEMENTS.items()
        for name in names
        if mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name) < 0
    ]
    if missing:
        raise InvalidModelError(f"{path}: not the walker model, it lacks {', '.join(missing)}")
    return model


def is_down(torso_z: float, torso_contact: bool = False) -> bool:
    """The down rule: the torso origin below FALL_HEIGHT, or the torso touching the floor."""
    return torso_z < FALL_HEIGHT or torso_contact


def fall_edge(was_down: bool, down: bool) -> bool:
    """The fall rule: an action falls when it takes the body from standing to down."""
    return down and not was_down


def fall_term(fell: bool, fall_penalty: float) -> float:
    """The reward's fall term: ``-fall_penalty`` on a fall, else 0."""
    return -fall_penalty if fell else 0.0


def reward(dx: float, fell: bool, fall_penalty: float) -> float:
    """The reward of an action: forward torso displacement ``dx`` (m) plus its fall term."""
    return dx + fall_term(fell, fall_penalty)


class Body:
    """Named measurements of the biped on MuJoCo's MjModel/MjData (ids looked up once)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData):
        self.model, self.data = model, data
        joint = lambda name: model.joint(name)  # noqa: E731
        # qpos and ctrl indices, public so that readers of raw state vectors can share them
        self.rootx = joint("rootx").qposadr[0]
        self.rootz = joint("rootz").qposadr[0]
        self.leg_qpos = np.array(
            [joint(f"{leg}_{part}").qposadr[0] for leg in LEGS for part in ("hip", "knee")]
        )
        self.leg_ctrl = np.array(
            [model.actuator(f"{leg}_{part}").id for leg in LEGS for part in ("hip", "knee")]
        )
        # Each leg's (hip, knee) controls as a slice when adjacent: cheaper than fancy indexing.
        self._leg_ctrl_index = [
            slice(first, first + 2) if second == first + 1 else np.array([first, second])
            for first, second in self.leg_ctrl.reshape(-1, 2).tolist()
        ]
        self.torso_origin = model.body("torso").pos.copy()
        self._floor = model.geom("floor").id
        self._torso_geom = model.geom("torso").id
        self._feet = np.array([model.geom(f"{leg}_foot").id for leg in LEGS])

    # The torso is read from qpos, not xpos: after mj_step, xpos still holds the previous step.
    def torso_x(self, qpos: np.ndarray | None = None) -> float:
        """Forward position of the torso origin (the hips), m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootx] + self.torso_origin[0])

    def torso_z(self, qpos: np.ndarray | None = None) -> float:
        """Height of the torso origin (the hips) above the floor, m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootz] + self.torso_origin[2])

    def joint_angles(self) -> np.ndarray:
        """``[right_hip, right_knee, left_hip, left_knee]``, rad."""
        return self.data.qpos[self.leg_qpos].copy()

    def set_joint_targets(self, leg: int, targets: np.ndarray | tuple[float, float]) -> None:
        self.data.ctrl[self._leg_ctrl_index[leg]] = targets

    def foot_heights(self) -> np.ndarray:
        """Height of the bottom of each foot over the floor (right, left), m."""
        return self.data.geom_xpos[self._feet, 2] - FOOT_RADIUS

    def floor_contacts(self) -> tuple[list[bool], bool]:
        """Which feet (right, left) and whether the torso touch the floor."""
        # One array read of all contacts: iterating over MjContact structs is ~100x slower.
        pairs = self.data.contact.geom
        touching = set(pairs[(pairs == self._floor).any(axis=1)].ravel().tolist())
        return [int(foot) in touching for foot in self._feet], self._torso_geom in touching

    def put_in_pose(self, poses: list[table.Pose]) -> None:
        """Set the joints and their targets to ``poses`` and lower the body onto the floor."""
        targets = np.concatenate([pose_targets(pose) for pose in poses])
        self.data.qpos[self.leg_qpos] = targets
        self.data.ctrl[self.leg_ctrl] = targets
        self.data.qpos[self.rootx] = 0.0
        self.data.qpos[self.rootz] = 0.0
        mujoco.mj_kinematics(self.model, self.data)
        self.data.qpos[self.rootz] = -float(self.foot_heights().min())

    def is_down(self, torso_contact: bool | None = None) -> bool:
        """Whether the body is down (:func:`is_down`); pass ``torso_contact`` when known, to skip
        reading the contacts again."""
        if torso_contact is None:
            _, torso_contact = self.floor_contacts()
        return is_down(self.torso_z(), torso_contact)

    def rest_in(self, poses: list[table.Pose]) -> None:
        """Put the body into ``poses`` and let it settle on the floor, then move it to x = 0 and
        time 0."""
        self.put_in_pose(poses)
        mujoco.mj_step(self.model, self.data, round(SETTLE_TIME / self.model.opt.timestep))
        self.data.qpos[self.rootx] -= self.torso_x()
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)

    def move_leg(
        self,
        leg: int,
        start_pose: int,
        end_pose: int,
        steps: ActionSteps,
        advance: Callable[[int], None],
    ) -> None:
        """One action: ease ``leg``'s targets from one pose to the next, then hold them;
        ``advance(n)`` steps physics ``n`` times."""
        for targets, n_steps in steps.targets(start_pose, end_pose):
            self.set_joint_targets(leg, targets)
            advance(n_steps)


@dataclass(frozen=True)
class ActionSteps:
    """How an action is stepped: ``chunks`` target updates ``chunk`` physics steps apart, then a
    hold of ``hold`` steps."""

    chunk: int
    chunks: int
    hold: int

    @property
    def total(self) -> int:
        return self.chunk * self.chunks + self.hold

    def targets(self, start_pose: int, end_pose: int) -> Iterator[tuple[np.ndarray, int]]:
        """The moving leg's ``(hip, knee)`` targets from one pose to the next, each with the
        physics steps it is held for: the easing chunks, then the hold of the last."""
        schedule = ease_schedule(start_pose, end_pose, self.chunks)
        for targets in schedule:
            yield targets, self.chunk
        yield schedule[-1], self.hold


def action_steps(action_time: float, timestep: float) -> ActionSteps:
    """The physics steps of an action of ``action_time`` seconds at ``timestep``."""
    chunk = max(1, round(CONTROL_PERIOD / timestep))

    def plan(total: int) -> ActionSteps:
        chunks = round(EASE_FRACTION * total) // chunk
        return ActionSteps(chunk, chunks, total - chunk * chunks)

    steps = plan(round(action_time / timestep))
    if steps.chunks < 2 or steps.hold < 1:  # two target updates and a step to hold them
        shortest = next(n for n in range(1, 10_000) if plan(n).chunks >= 2 and plan(n).hold >= 1)
        raise InvalidArgumentError(
            f"action_time {action_time:g} s is too short to ease a leg at a {timestep * 1e3:g} ms "
            f"physics step: use at least {shortest * timestep:g} s"
        )
    return steps


def read_state(
    joint_angles: np.ndarray, noise: float, rng: np.random.Generator | np.random.RandomState
) -> int:
    """The state read from joint angles after Gaussian reading noise of std ``noise`` (rad),
    drawn with ``rng``: the sensor model of both sims."""
    if noise:
        joint_angles = joint_angles + rng.normal(0.0, noise, np.shape(joint_angles))
    return discretise(joint_angles)


def physics_fault(body: Body) -> str:
    """What is physically wrong with the body now ("" when nothing): MuJoCo warnings, NaN or inf
    in the state, or the torso outside a sane box."""
    data = body.data
    counts = data.warning.number
    if counts.any():
        warned = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
        return f"MuJoCo warned {', '.join(warned)}"
    # MuJoCo itself warns on NaN/inf in qpos, qvel or qacc (mjWARN_BADQPOS, ...).
    x, z = body.torso_x(), body.torso_z()
    if not (math.isfinite(x) and math.isfinite(z)):
        return "the state holds NaN or inf"
    if not ARENA[0] < x < ARENA[1]:
        return f"the torso walked out of the arena (x={x:.0f} m, the bound is {ARENA[1]:g} m)"
    if not 0.0 < z < 2.0:
        return f"the torso left the arena (z={z:.2f} m, outside 0..2 m)"
    return ""


@dataclass(frozen=True)
class Transition:
    """What one action did in the sim (``WalkerSim.last``)."""

    state: int
    action: int
    next_state: int
    expected: int  # the table's next state
    dx: float  # m, forward torso displacement
    torso_x: float  # m, after the action
    torso_z: float  # m, after the action
    fell: bool  # the body went from standing to down during this action (fall_edge)
    fallen: bool  # the body is down after it (is_down)
    foot_contacts: tuple[bool, bool]  # right, left
    torso_contact: bool
    reward: float


class WalkerSim(SettingsView):
    """The MuJoCo biped with the lab's interface: ``state`` and ``go(a) -> (state, reward)``.

    ``reward`` is the forward torso displacement in metres, minus ``fall_penalty`` when the action
    takes the body from standing to down. ``last`` is the last :class:`Transition` (``None`` after
    a reset). Same inputs give bit-identical results.

    Args:
        state: start state (0..15) that ``reset()`` returns to by default.
        model_path: an MJCF scene to load instead of the packaged ``models/scene.xml``.
        seed: seeds ``np_random``, which draws the joint-reading noise and ``"random"`` start
            states (default: fresh entropy).
        settings: a :class:`SimSettings` (default: the defaults), changed by any keyword argument
            named after one of its fields: ``action_time`` (sim seconds per action, default 0.8),
            ``fall_penalty`` (reward subtracted for a fall, default 1.0), and the physics
            variations ``timestep`` (s) and ``friction`` (feet and floor; None: the model's),
            ``torso_mass_scale``, ``leg_mass_scale``, ``kp_scale`` (factors, default 1),
            ``slope`` (degrees, + uphill, as tilted gravity) and ``joint_noise`` (std in rad of
            Gaussian noise added to the joint reading before discretisation, drawn from
            ``np_random``).
    """

    n_states = table.N_STATES
    n_actions = table.N_ACTIONS

    def __init__(
        self,
        state: int = 0,
        *,
        model_path: str | Path | None = None,
        settings: SimSettings | None = None,
        seed: int | None = None,
        **changes: Any,
    ):
        self.start_state = validate.state(state)
        self.model = load_model(model_path)
        self._nominal = copy.copy(self.model)
        self._in_use = threading.Lock()
        self.data = mujoco.MjData(self.model)
        self.body = Body(self.model, self.data)
        self._observer: Callable[[], None] | None = None
        self.np_random = np.random.default_rng(validate.seed(seed))
        self.configure(settings, **changes)

    def configure(self, settings: SimSettings | None = None, **changes: Any) -> None:
        """Change the settings (``settings``, then any field given by keyword; unchanged fields
        keep their current values) and reset the sim into its start state."""
        settings = SimSettings.of(settings or getattr(self, "settings", None), **changes)
        steps = action_steps(settings.action_time, settings.timestep or self._nominal.opt.timestep)
        with self._using():
            set_physics(self.model, settings, self._nominal)
            self.settings, self.steps = settings, steps
            self._rested: dict[int, np.ndarray] = {}
            self._reset(None, None)

    @property
    def n_substeps(self) -> int:
        """Physics steps per action."""
        return self.steps.total

    @property
    def action_time(self) -> float:
        """Sim seconds per action as stepped: ``settings.action_time`` rounded to whole steps."""
        return self.steps.total * self.model.opt.timestep

    @property
    def info(self) -> dict:
        """The last transition as a dict (``{}`` after a reset); ``x`` is ``torso_x``'s old name."""
        if self.last is None:
            return {}
        return {**asdict(self.last), "x": self.last.torso_x}

    # -- state -----------------------------------------------------------------------------------

    @property
    def state(self) -> int:
        """The state the sim last read (the commanded poses follow it, so a mismatch shows)."""
        return self._state

    def reset(self, state: int | str | None = None, seed: int | None = None) -> int:
        """Put the body into ``state``, at rest on the floor at x = 0, and return the state.

        ``state=None`` means the start state. The sim itself is deterministic; ``seed`` only
        reseeds ``np_random``, which ``state="random"`` draws a standing start state from.
        """
        with self._using():
            return self._reset(state, seed)

    def _reset(self, state: int | str | None, seed: int | None) -> int:
        if seed is not None:
            self.np_random = np.random.default_rng(validate.seed(seed))
        state = start_state(self.start_state if state is None else state, self.np_random)
        if state not in self._rested:
            self._rested[state] = self._rest_in(state)
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, self._rested[state], SAVED_STATE)
        mujoco.mj_forward(self.model, self.data)
        self._state = state
        self._fallen = self.body.is_down()
        self._fault = ""
        self.last = None
        return state

    def _rest_in(self, state: int) -> np.ndarray:
        mujoco.mj_resetData(self.model, self.data)
        self.body.rest_in(list(table.decode(state)))
        saved = np.empty(mujoco.mj_stateSize(self.model, SAVED_STATE))
        mujoco.mj_getState(self.model, self.data, saved, SAVED_STATE)
        return saved

    # -- acting ----------------------------------------------------------------------------------

    def __getstate__(self) -> dict:  # copies and pickles get a lock of their own
        return {name: value for name, value in self.__dict__.items() if name != "_in_use"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._in_use = threading.Lock()

    @contextlib.contextmanager
    def _using(self) -> Iterator[None]:
        """Hold the sim for one call; a second thread calling meanwhile gets an error, where
        MuJoCo would crash."""
        if not self._in_use.acquire(blocking=False):
            raise ConcurrentUseError(
                "this WalkerSim is in use by another thread: give each thread its own WalkerSim"
            )
        try:
            yield
        finally:
            self._in_use.release()

    def go(self, a: int) -> tuple[int, float]:
        a = validate.action(a)
        with self._using():
            return self._go(a)

    def _go(self, a: int) -> tuple[int, float]:
        if self._fault:
            raise PhysicsError(f"the last action failed ({self._fault}): reset() the sim first")
        state = self._state
        leg, start_pose, end_pose = table.LEG_MOVES[state][a]
        x_before = self.body.torso_x()
        self.body.move_leg(leg, start_pose, end_pose, self.steps, self._advance)
        self._check_physics()

        next_state = self.read_state(self.body.joint_angles())
        x = self.body.torso_x()
        dx = x - x_before
        feet, torso_contact = self.body.floor_contacts()
        fallen = self.body.is_down(torso_contact)
        fell = fall_edge(self._fallen, fallen)
        self._fallen = fallen
        self.last = Transition(
            state=state,
            action=a,
            next_state=next_state,
            expected=table.TRANS[state][a],
            dx=dx,
            torso_x=x,
            torso_z=self.body.torso_z(),
            fell=fell,
            fallen=fallen,
            foot_contacts=(feet[0], feet[1]),
            torso_contact=torso_contact,
            reward=reward(dx, fell, self.fall_penalty),
        )
        self._state = next_state
        return next_state, self.last.reward

    def read_state(self, joint_angles: np.ndarray) -> int:
        """The state the sim reads from joint angles (:func:`read_state`, noise from
        ``np_random``)."""
        return read_state(joint_angles, self.settings.joint_noise, self.np_random)

    def watch(self, observer: Callable[[], None] | None, period: float = 1 / 30) -> None:
        """Call ``observer()`` every ``period`` seconds of sim time while acting (e.g. to record
        video frames); ``None`` stops watching."""
        self._observer = observer
        self._observer_steps = max(
            1,
            round(
                validate.duration(period, "period", validate.MAX_ACTION_TIME)
                / self.model.opt.timestep
            ),
        )
        self._steps_to_observation = 0

    def _advance(self, n_steps: int) -> None:
        if self._observer is None:
            mujoco.mj_step(self.model, self.data, n_steps)
            return
        while n_steps > 0:
            if self._steps_to_observation == 0:
                self._observer()
                self._steps_to_observation = self._observer_steps
            chunk = min(n_steps, self._steps_to_observation)
            mujoco.mj_step(self.model, self.data, chunk)
            n_steps -= chunk
            self._steps_to_observation -= chunk

    def _check_physics(self) -> None:
        self._fault = self.fault()
        if self._fault:
            advice = (
                "reset() the sim, which puts it back at x = 0"
                if "walked out" in self._fault
                else "reset() the sim; if it recurs, use a shorter timestep or gentler gains in "
                "the model"
            )
            raise PhysicsError(f"{self._fault}: {advice}")

    def fault(self) -> str:
        return physics_fault(self.body)
