"""The MuJoCo body under the abstract robot: its measurements, the sim settings, ``WalkerSim``.

Poses
    :mod:`mjwalker.poses` turns each leg pose into hip and knee targets (and joint angles back into
    a state); this module drives the MuJoCo body with them.

Actions
    An action (:func:`leg_move`: which leg, from which pose to which) eases that leg's joint targets
    in along a cosine ramp in ``EASE_CHUNKS`` control updates over ``EASE_FRACTION`` of
    ``action_time``, then holds them for the rest of ``action_time`` before the state is read back.
    Jumping the targets instead makes strokes slip.

Falls and reward
    The torso's height and its floor contact say whether the body is standing or down
    (:func:`is_down`); they do not change the state: with both legs up the body rests on its bent
    legs (a crouch), which is the table's both-up state, reported as down. An action *falls* when it
    takes the body from standing to down (:func:`fall_edge`), and its :func:`reward` is the torso's
    forward displacement minus ``fall_penalty`` on a fall.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjwalker import table, validate
from mjwalker.errors import InvalidArgumentError, ModelNotFoundError, PhysicsError
from mjwalker.poses import (  # noqa: F401  (the pose geometry, re-exported for sim users)
    DOWN_BEND,
    EASE_CHUNKS,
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
EASE_FRACTION = 0.8  # of action_time spent easing targets in; the rest holds them
DEFAULT_ACTION_TIME = 0.25  # s of sim time per action
SETTLE_TIME = 0.3  # s the body rests after being put into a state by reset()
# Subtracted from the reward (m of displacement) when the body falls: worth more than two pushes,
# so that gaits which fall and drag the crouched body along do not pay.
DEFAULT_FALL_PENALTY = 1.0
ARENA = (-1e4, 1e4)  # m, torso x outside this (or z outside 0..2 m) counts as a physics fault

LEGS = table.LEG_NAMES
# States with a leg on the floor; in the others (5, 6, 9, 10) both legs are up: the body is down.
STANDING_STATES = [s for s in range(table.N_STATES) if not all(p.up for p in table.decode(s))]
SAVED_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _setting(default: Any, check: Callable[[Any], Any], help: str) -> Any:
    return field(default=default, metadata={"check": check, "help": help})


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
        lambda value: validate.duration(value, "action_time", high=10.0),
        "sim seconds per action",
    )
    fall_penalty: float = _setting(
        DEFAULT_FALL_PENALTY,
        lambda value: validate.real(value, "fall_penalty", 0.0, 1e6),
        "reward subtracted when an action takes the body from standing to down",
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
    path = Path(path) if path is not None else model_dir() / "scene.xml"
    if not path.is_file():
        raise ModelNotFoundError(f"{path}: model file not found; pass an existing MJCF file")
    return mujoco.MjModel.from_xml_path(str(path))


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
        substeps: tuple[int, int],
        advance: Callable[[int], None],
    ) -> None:
        """One action: ease ``leg``'s targets from one pose to the next, then hold them.

        ``substeps`` is (steps per easing chunk, steps of the hold); ``advance(n)`` steps physics.
        """
        ease_substeps, hold_substeps = substeps
        for targets in ease_schedule(start_pose, end_pose):
            self.set_joint_targets(leg, targets)
            advance(ease_substeps)
        advance(hold_substeps)


def action_substeps(action_time: float, timestep: float) -> tuple[int, int]:
    """Physics steps per easing chunk and of the final hold, for ``action_time`` seconds."""
    n_substeps = max(EASE_CHUNKS + 1, round(action_time / timestep))
    ease_substeps = round(EASE_FRACTION * n_substeps) // EASE_CHUNKS
    return ease_substeps, n_substeps - EASE_CHUNKS * ease_substeps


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
    if not (ARENA[0] < x < ARENA[1] and 0.0 < z < 2.0):
        return f"the torso left the arena (x={x:.2f} m, z={z:.2f} m)"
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
        settings: a :class:`SimSettings` (default: the defaults), changed by any keyword argument
            named after one of its fields: ``action_time`` (sim seconds per action, default 0.25),
            ``fall_penalty`` (reward subtracted for a fall, default 1.0).
    """

    n_states = table.N_STATES
    n_actions = table.N_ACTIONS

    def __init__(
        self,
        state: int = 0,
        *,
        model_path: str | Path | None = None,
        settings: SimSettings | None = None,
        **changes: Any,
    ):
        self.start_state = validate.state(state)
        self.settings = SimSettings.of(settings, **changes)
        self.model = load_model(model_path)
        self.data = mujoco.MjData(self.model)
        self.body = Body(self.model, self.data)
        # physics steps per easing chunk and of the final hold
        self.substeps = action_substeps(self.action_time, self.model.opt.timestep)
        self.n_substeps = EASE_CHUNKS * self.substeps[0] + self.substeps[1]
        self._rested: dict[int, np.ndarray] = {}
        self._observer: Callable[[], None] | None = None
        self.np_random = np.random.default_rng()
        self.last: Transition | None = None
        self.reset()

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

    def go(self, a: int) -> tuple[int, float]:
        a = validate.action(a)
        if self._fault:
            raise PhysicsError(f"the last action failed ({self._fault}): reset() the sim first")
        state = self._state
        leg, start_pose, end_pose = table.LEG_MOVES[state][a]
        x_before = self.body.torso_x()
        self.body.move_leg(leg, start_pose, end_pose, self.substeps, self._advance)
        self._check_physics()

        next_state = discretise(self.body.joint_angles())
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

    def watch(self, observer: Callable[[], None] | None, period: float = 1 / 30) -> None:
        """Call ``observer()`` every ``period`` seconds of sim time while acting (e.g. to record
        video frames); ``None`` stops watching."""
        self._observer = observer
        self._observer_steps = max(
            1, round(validate.duration(period, "period") / self.model.opt.timestep)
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
            raise PhysicsError(
                f"{self._fault}: reset() the sim; if it recurs, use a shorter "
                "timestep or gentler gains in the model"
            )

    def fault(self) -> str:
        return physics_fault(self.body)
