"""The MuJoCo body under the abstract robot: poses as joint targets, discretisation, ``WalkerSim``.

Pose layer
    A leg's pose is set as a *leg angle* ``th`` (hip-to-foot line from the vertical, positive
    forward) and a *knee bend* ``a``: with thigh and shin both ``LINK_LENGTH`` long, the joint
    targets ``hip = th + a`` and ``knee = -2a`` put the foot on that line, ``2 L cos(a)`` from the
    hip. Back/forward poses have ``th = -/+ LEG_ANGLE``. An up leg has ``a = UP_BEND``; a down leg
    bends just enough to keep the hip at its height at ``th = +-LEG_ANGLE`` (``DOWN_BEND``), so the
    torso glides level through a stroke instead of vaulting over a stiff leg.

Actions
    An action changes one leg's pose. Its joint targets are eased in along that path (a cosine
    ramp in ``EASE_CHUNKS`` control updates over ``EASE_FRACTION`` of ``action_time``), then held
    for the rest of ``action_time`` before the state is read back. Jumping the targets instead makes
    strokes slip.

Discretisation
    ``discretise(qpos_joints)`` maps any joint configuration to one of the 16 states: a leg is
    *forward* when ``th > 0`` and *up* when ``a > UP_THRESHOLD``. The torso's height and the floor
    contacts say whether the body is standing or down (``fallen``); they do not change the state:
    with both legs up the body rests on its bent legs (a crouch), which is the table's both-up
    state, reported as fallen.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from mjwalker import table, validate
from mjwalker.errors import ModelNotFoundError, PhysicsError

LINK_LENGTH = 0.25  # m, thigh and shin alike (models/walker.xml)
FOOT_RADIUS = 0.03  # m
LEG_ANGLE = 0.35  # rad, |th| of the back and forward poses
DOWN_BEND = 0.15  # rad, knee bend a of a down leg at th = +-LEG_ANGLE
UP_BEND = 0.8  # rad, knee bend a of an up leg: the foot rises about 0.13 m
UP_THRESHOLD = 0.55  # rad, a leg bent more than this is up (a down leg bends at most 0.37 rad)
STAND_HEIGHT = 2 * LINK_LENGTH * math.cos(DOWN_BEND) * math.cos(LEG_ANGLE)  # m, hip over floor
# m, torso origin (hip) height below which the body is down; standing: 0.49, crouching: 0.36. The
# torso's underside is at its origin, so a torso touching the floor is always below this too.
FALL_HEIGHT = 0.42
EASE_FRACTION = 0.8  # of action_time spent easing targets in; the rest holds them
EASE_CHUNKS = 12  # control updates while easing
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


def down_bend(leg_angle: float) -> float:
    """The knee bend that keeps a down leg's hip at STAND_HEIGHT at this leg angle."""
    return math.acos(STAND_HEIGHT / (2 * LINK_LENGTH * math.cos(leg_angle)))


def joint_targets(leg_angle: float, up: float) -> tuple[float, float]:
    """``(hip, knee)`` targets for a leg angle and an up-ness between 0 (down) and 1 (up)."""
    bend = down_bend(leg_angle) + up * (UP_BEND - down_bend(leg_angle))
    return leg_angle + bend, -2.0 * bend


def pose_geometry(pose: int) -> tuple[float, float]:
    pose = table.Pose(pose)
    return (LEG_ANGLE if pose.forward else -LEG_ANGLE), float(pose.up)


def pose_targets(pose: int) -> tuple[float, float]:
    return joint_targets(*pose_geometry(pose))


@cache
def ease_schedule(start_pose: int, end_pose: int, chunks: int = EASE_CHUNKS) -> np.ndarray:
    """``(chunks, 2)`` hip/knee targets easing a leg from one pose to another (cosine ramp)."""
    (th0, up0), (th1, up1) = pose_geometry(start_pose), pose_geometry(end_pose)
    weights = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, chunks + 1) / chunks)
    schedule = np.array(
        [joint_targets(th0 + (th1 - th0) * w, up0 + (up1 - up0) * w) for w in weights]
    )
    schedule.setflags(write=False)
    return schedule


def leg_pose(hip: float, knee: float) -> table.Pose:
    bend = -knee / 2.0
    leg_angle = hip - bend
    up = bend > UP_THRESHOLD
    if leg_angle > 0:
        return table.Pose.UP_FORWARD if up else table.Pose.DOWN_FORWARD
    return table.Pose.UP_BACK if up else table.Pose.DOWN_BACK


def discretise(joint_angles: np.ndarray | list[float]) -> int:
    """The table state of ``[right_hip, right_knee, left_hip, left_knee]`` joint angles (rad)."""
    angles = np.asarray(joint_angles, dtype=float).reshape(-1, 2)
    return table.encode([leg_pose(hip, knee) for hip, knee in angles])


def is_down(torso_z: float, torso_contact: bool = False) -> bool:
    """The fall rule: the torso origin below FALL_HEIGHT, or the torso touching the floor."""
    return torso_z < FALL_HEIGHT or torso_contact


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
    def torso_x(self) -> float:
        """Forward position of the torso origin (the hips), m."""
        return float(self.data.qpos[self.rootx] + self.torso_origin[0])

    def torso_z(self) -> float:
        """Height of the torso origin (the hips) above the floor, m."""
        return float(self.data.qpos[self.rootz] + self.torso_origin[2])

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
    """What one action did in the sim (``WalkerSim.info`` holds it as a dict)."""

    state: int
    action: int
    next_state: int
    expected: int  # the table's next state
    dx: float  # m, forward torso displacement
    x: float  # m, torso x after the action
    torso_z: float  # m
    fell: bool  # the body went from standing to down during this action
    fallen: bool  # the body is down after it (torso low or touching the floor)
    foot_contacts: tuple[bool, bool]  # right, left
    torso_contact: bool
    reward: float


class WalkerSim:
    """The MuJoCo biped with the lab's interface: ``state`` and ``go(a) -> (state, reward)``.

    ``reward`` is the forward torso displacement in metres, minus ``fall_penalty`` when the action
    takes the body from standing to down. ``info`` describes the last transition. Same inputs give
    bit-identical results.

    Args:
        state: start state (0..15) that ``reset()`` returns to by default.
        action_time: sim seconds per action (default 0.25).
        fall_penalty: reward subtracted for a fall (default 1.0).
        model_path: an MJCF scene to load instead of the packaged ``models/scene.xml``.
    """

    n_states = table.N_STATES
    n_actions = table.N_ACTIONS

    def __init__(
        self,
        state: int = 0,
        *,
        action_time: float = DEFAULT_ACTION_TIME,
        fall_penalty: float = DEFAULT_FALL_PENALTY,
        model_path: str | Path | None = None,
    ):
        self.start_state = validate.state(state)
        self.action_time = validate.duration(action_time, "action_time", high=10.0)
        self.fall_penalty = validate.real(fall_penalty, "fall_penalty", 0.0, 1e6)
        self.model = load_model(model_path)
        self.data = mujoco.MjData(self.model)
        self.body = Body(self.model, self.data)
        # physics steps per easing chunk and of the final hold
        self.substeps = action_substeps(self.action_time, self.model.opt.timestep)
        self.n_substeps = EASE_CHUNKS * self.substeps[0] + self.substeps[1]
        self._rested: dict[int, np.ndarray] = {}
        self._observer: Callable[[], None] | None = None
        self.np_random = np.random.default_rng()
        self.info: dict = {}
        self.reset()

    # -- state -----------------------------------------------------------------------------------

    @property
    def state(self) -> int:
        return table.encode(self._poses)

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
        self._poses = list(table.decode(state))
        self._fallen = self.body.is_down()
        self._fault = ""
        self.info = {}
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
        state, leg = self.state, a // 2
        expected = table.TRANS[state][a]
        x_before = self.body.torso_x()
        self.body.move_leg(
            leg, self._poses[leg], table.decode(expected)[leg], self.substeps, self._advance
        )
        self._check_physics()

        next_state = discretise(self.body.joint_angles())
        x = self.body.torso_x()
        feet, torso_contact = self.body.floor_contacts()
        fallen = self.body.is_down(torso_contact)
        fell = fallen and not self._fallen
        self._fallen = fallen
        reward = (x - x_before) - (self.fall_penalty if fell else 0.0)
        self.info = Transition(
            state=state,
            action=a,
            next_state=next_state,
            expected=expected,
            dx=x - x_before,
            x=x,
            torso_z=self.body.torso_z(),
            fell=fell,
            fallen=fallen,
            foot_contacts=(feet[0], feet[1]),
            torso_contact=torso_contact,
            reward=reward,
        ).__dict__
        # The commanded poses follow the sim's reading, so a mismatch shows and is not hidden.
        self._poses = list(table.decode(next_state))
        return next_state, reward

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
