"""The MuJoCo biped: its model, named measurements, the rules that read them, and one action.

Model
    :func:`load_model` loads ``models/scene.xml`` (or another scene holding the walker) and
    :func:`set_physics` gives it the physics variations of a
    :class:`~mjwalker.lab.settings.SimSettings`, each relative to the model as loaded.

Measurements
    :class:`Body` names what is read off MuJoCo's MjModel/MjData (torso position, joint angles,
    floor contacts, foot heights) and :meth:`Body.reading` takes them together as a
    :class:`Reading`.

Rules
    The torso's height and its floor contact say whether the body is standing or down
    (:func:`is_down`); they do not change the state: with both legs up the body rests on its bent
    legs (a crouch), which is the table's both-up state, reported as down. An action *falls* when
    it takes the body from standing to down (:func:`fall_edge`), and its :func:`reward` is the
    torso's forward displacement minus ``fall_penalty`` on a fall (:func:`fall_term`).

An action
    An action (:func:`mjwalker.lab.table.leg_move`: which leg, from which pose to which) eases that
    leg's joint targets in along a cosine ramp over ``EASE_FRACTION`` of the action time, moving
    them every ``CONTROL_PERIOD`` (:class:`ActionSteps`), then holds them before the state is read
    back. The ramp is slow enough for the push to be quasi-static: the stance foot stays put and the
    body moves as far as the leg's stroke carries it (:mod:`mjwalker.physics.fidelity` measures it).
    :func:`take_action` does one action on a body and :func:`describe` says what it did, as a
    :class:`Transition`: ``WalkerSim``, the dm_control task and the batch prober all use them.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from mjwalker.bodies import hexapod
from mjwalker.core.errors import InvalidArgumentError, InvalidModelError, ModelNotFoundError
from mjwalker.lab import poses, table
from mjwalker.lab.settings import SimSettings

# m, torso origin (hip) height below which the body is down; standing: 0.49, crouching: 0.36. The
# torso's underside is at its origin, so a torso touching the floor is always below this too.
FALL_HEIGHT = 0.42
# rad, the torso's tilt (its up axis from the vertical) past which a free body is down. The
# hexapod's tripod walk tilts it at most 0.005 rad, a crouch on its bent legs under 0.01 rad;
# one leg at a time, a body whose centre of mass leaves its support tips until a raised foot or
# knee catches it, at 0.1 rad or more (README: Beyond the rail). The biped's rail holds it level.
FALL_TILT = 0.1
# An action eases its targets in over EASE_FRACTION of action_time, moving them every
# CONTROL_PERIOD, then holds them. At 0.8 s a push (the hip's 0.36 m stroke) peaks at about 0.6 g
# of torso acceleration, well inside what friction 1 gives, so the stance foot stays put; a few
# big target steps instead would jerk the body.
EASE_FRACTION = 0.9
CONTROL_PERIOD = 0.002  # s between target updates while easing
SETTLE_TIME = 0.5  # s the body rests after being put into a state
# m, torso x outside this (or z outside 0..2 m) counts as a physics fault; the longest walk the
# CLI allows (validate.MAX_CYCLES cycles of at most 16 actions) covers well under 1e4 m.
ARENA = (-1e6, 1e6)

LEGS = table.LEG_NAMES
LEG_JOINTS = [f"{leg}_{part}" for leg in LEGS for part in ("hip", "knee")]
LEG_BODIES = [f"{leg}_{part}" for leg in LEGS for part in ("thigh", "shin")]
FEET = [f"{leg}_foot" for leg in LEGS]
# The model's named measurements (models/walker.xml's <sensor>): touch on each foot's site, the
# torso site's position and velocity, and each leg joint's angle, speed and force.
FOOT_TOUCH = [f"{foot}_touch" for foot in FEET]
TORSO_SENSORS = ["torso_pos", "torso_linvel"]
# What the per-action physics figures add: the torso's touch and each foot's velocity.
FOOT_VELOCITIES = [f"{foot}_{kind}" for foot in FEET for kind in ("linvel", "angvel")]
SENSORS = [
    *FOOT_TOUCH,
    *TORSO_SENSORS,
    *(f"{joint}_{kind}" for kind in ("pos", "vel", "frc") for joint in LEG_JOINTS),
    "torso_touch",
    *FOOT_VELOCITIES,
]
# What Body reads from a model; load_model checks that a scene has them all.
WALKER_ELEMENTS = {
    "joint": ["rootx", "rootz", *LEG_JOINTS],
    "actuator": LEG_JOINTS,
    "body": ["torso"],
    "geom": ["floor", "torso", *FEET],
    "sensor": SENSORS,
}


@dataclass(frozen=True)
class Layout:
    """What a body is made of, by name: its scene, its physical legs, which of them each leg of
    the table moves, and its root. The biped's table legs are its two legs; the hexapod's are its
    two tripods (:mod:`mjwalker.bodies.hexapod`); the hexapod one leg at a time has six."""

    name: str
    scene: str  # the MJCF scene in model_dir()
    legs: tuple[str, ...]  # physical legs; each has joints and actuators LEG_hip, LEG_knee
    groups: tuple[tuple[int, ...], ...]  # the physical legs (indices into legs) of each table leg
    free: bool  # a free joint "root" (the hexapod), else the planar rail rootx, rootz
    sensors: tuple[str, ...]
    leg_names: tuple[str, ...]  # the table legs', in order: "right", "left"; "tripod_a", ...

    @property
    def n_legs(self) -> int:
        """Legs of the table: 2 gives the lab's 16 states and 4 actions."""
        return len(self.groups)

    @property
    def n_states(self) -> int:
        return table.n_states(self.n_legs)

    @property
    def n_actions(self) -> int:
        return 2 * self.n_legs

    @property
    def joints(self) -> list[str]:
        return [f"{leg}_{part}" for leg in self.legs for part in ("hip", "knee")]

    @property
    def leg_bodies(self) -> list[str]:
        return [f"{leg}_{part}" for leg in self.legs for part in ("thigh", "shin")]

    @property
    def feet(self) -> list[str]:
        return [f"{leg}_foot" for leg in self.legs]

    @property
    def elements(self) -> dict[str, list[str]]:
        """What Body reads from a model; load_model checks that a scene has them all."""
        root = ["root"] if self.free else ["rootx", "rootz"]
        return {
            "joint": [*root, *self.joints],
            "actuator": self.joints,
            "body": ["torso"],
            "geom": ["floor", "torso", *self.feet],
            "sensor": list(self.sensors),
        }

    @property
    def trans(self) -> tuple[tuple[int, ...], ...]:
        return _tables(self.n_legs)[0]

    @property
    def moves(self) -> tuple[tuple[table.Move, ...], ...]:
        return _tables(self.n_legs)[1]

    @property
    def leg_moves(self) -> tuple[tuple[tuple[int, table.Pose, table.Pose], ...], ...]:
        return _tables(self.n_legs)[2]

    def leg_poses(self, table_poses: tuple[int, ...] | list[int]) -> list[int]:
        """Each physical leg's pose when the table legs are in ``table_poses``."""
        return hexapod.leg_poses(table_poses, self.groups)


_TABLES: dict[int, tuple] = {2: (table.TRANS, table.MOVES, table.LEG_MOVES)}


def _tables(n_legs: int) -> tuple:
    """The transition table, the moves and the leg moves of ``n_legs`` table legs, made once."""
    if n_legs not in _TABLES:
        states, actions = range(table.n_states(n_legs)), range(2 * n_legs)
        _TABLES[n_legs] = (
            table.transition_table(n_legs),
            table.move_table(n_legs),
            tuple(tuple(table.leg_move(s, a, n_legs) for a in actions) for s in states),
        )
    return _TABLES[n_legs]


BIPED = Layout("biped", "scene.xml", LEGS, ((0,), (1,)), False, tuple(SENSORS), table.LEG_NAMES)
HEXAPOD = Layout(
    "hexapod",
    "hexapod_scene.xml",
    hexapod.LEGS,
    tuple(tuple(hexapod.LEGS.index(leg) for leg in tripod) for tripod in hexapod.TRIPODS),
    True,
    tuple(hexapod.sensor_names()),
    hexapod.TRIPOD_NAMES,
)
# Stage 2: the hexapod with each leg its own leg of the table (4096 states, 12 actions).
HEXAPOD_LEGS = Layout(
    "hexapod_legs",
    HEXAPOD.scene,
    hexapod.LEGS,
    tuple((leg,) for leg in range(len(hexapod.LEGS))),
    True,
    HEXAPOD.sensors,
    hexapod.LEGS,
)
LAYOUTS = {layout.name: layout for layout in (BIPED, HEXAPOD, HEXAPOD_LEGS)}


def layout(name: str) -> Layout:
    """The :class:`Layout` of a body named in :data:`mjwalker.lab.settings.BODIES`."""
    return LAYOUTS[name]


def layout_of(model: mujoco.MjModel) -> Layout:
    """The layout a loaded model has: the biped's planar rail, or the hexapod's tripods."""
    planar = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "rootx") >= 0
    return BIPED if planar else HEXAPOD


# -- the model -------------------------------------------------------------------------------------


def model_dir() -> Path:
    """The folder with ``scene.xml`` and ``walker.xml``: ``mjwalker/models`` in an installed
    package, or the top-level ``models/`` of a source checkout (and an editable install)."""
    from importlib.resources import files

    installed = Path(str(files("mjwalker").joinpath("models")))
    source = Path(__file__).resolve().parents[2] / "models"
    for folder in (installed, source):
        if (folder / "scene.xml").is_file():
            return folder
    raise ModelNotFoundError(
        "cannot find models/scene.xml: reinstall mjwalker (pip install .) or run from its checkout"
    )


def load_model(
    path: str | Path | None = None, *, textures: bool = True, body: str = "biped"
) -> mujoco.MjModel:
    """The MJCF scene at ``path`` (default: the packaged one of ``body``, "biped" or
    "hexapod"), checked to hold that body. ``textures=False`` leaves out its textures, which only
    pictures use: the packaged scene's model shrinks from 5 MB to 25 kB, with bit-identical
    physics (for many bodies at once)."""
    plan = layout(body)
    path = Path(path) if path is not None else model_dir() / plan.scene
    if not path.is_file():
        raise ModelNotFoundError(f"{path}: model file not found; pass an existing MJCF file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path)) if textures else _untextured(path)
    except ValueError as error:  # MuJoCo's parse and compile errors, over several lines
        lines = [line.strip() for line in str(error).splitlines() if line.strip()]
        raise InvalidModelError(f"{path}: MuJoCo cannot load it: {' '.join(lines)}") from None
    missing = [
        f"{kind} {name}"
        for kind, names in plan.elements.items()
        for name in names
        if mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name) < 0
    ]
    if missing:
        raise InvalidModelError(
            f"{path}: not the {'' if plan is BIPED else plan.name + ' '}walker model, it lacks "
            f"{', '.join(missing)}"
        )
    return model


def _untextured(path: Path) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(path))
    for material in spec.materials:
        material.textures = [""] * len(material.textures)
    for texture in list(spec.textures):
        spec.delete(texture)
    return spec.compile()


def varied_model(nominal: mujoco.MjModel, settings: SimSettings) -> mujoco.MjModel:
    """A copy of ``nominal`` with the physics variations of ``settings``."""
    model = copy.copy(nominal)
    set_physics(model, settings, nominal)
    return model


def set_physics(model: mujoco.MjModel, settings: SimSettings, nominal: mujoco.MjModel) -> None:
    """Give ``model`` the physics variations of ``settings``, each relative to ``nominal`` (the
    model as loaded), so that setting them again never compounds."""
    plan = layout_of(model)
    model.opt.timestep = settings.timestep or nominal.opt.timestep
    tilt = math.radians(settings.slope)  # uphill: gravity leans back, against walking forward
    g = float(np.linalg.norm(nominal.opt.gravity))
    model.opt.gravity[:] = (-g * math.sin(tilt), 0.0, -g * math.cos(tilt))
    for name in ("floor", *plan.feet):
        geom = model.geom(name).id
        given = settings.friction
        model.geom_friction[geom, 0] = nominal.geom_friction[geom, 0] if given is None else given
    scales = {"torso": settings.torso_mass_scale} | dict.fromkeys(
        plan.leg_bodies, settings.leg_mass_scale
    )
    for name, scale in scales.items():
        body = model.body(name).id
        model.body_mass[body] = nominal.body_mass[body] * scale
        model.body_inertia[body] = nominal.body_inertia[body] * scale
    # A position servo's force is kp (target - q) - kv qdot: gain kp, bias -kp q.
    model.actuator_gainprm[:, 0] = nominal.actuator_gainprm[:, 0] * settings.kp_scale
    model.actuator_biasprm[:, 1] = nominal.actuator_biasprm[:, 1] * settings.kp_scale


def orientation(quat: np.ndarray) -> tuple[float, float, float, float]:
    """``(roll, pitch, yaw, tilt)`` of a unit quaternion ``(w, x, y, z)``, rad: its Z-Y-X Euler
    angles and the angle of its z axis from the vertical."""
    w, x, y, z = (float(q) for q in quat)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    tilt = math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))
    return roll, pitch, yaw, tilt


def split(joint_angles: np.ndarray, groups: tuple[tuple[int, ...], ...]) -> bool:
    """Whether the physical legs of a group (a tripod) read as different poses."""
    legs = [poses.leg_pose(hip, knee) for hip, knee in np.reshape(joint_angles, (-1, 2))]
    return any(len({legs[leg] for leg in group}) > 1 for group in groups)


def gravity(model: mujoco.MjModel) -> float:
    """The magnitude of the model's gravity, m/s^2."""
    return float(np.linalg.norm(model.opt.gravity))


# -- the rules -------------------------------------------------------------------------------------


def is_down(torso_z: float, torso_contact: bool = False, tilt: float = 0.0) -> bool:
    """The down rule: the torso origin below FALL_HEIGHT, the torso touching the floor, or the
    torso tilted (rad) past FALL_TILT."""
    return torso_z < FALL_HEIGHT or torso_contact or tilt > FALL_TILT


def fall_edge(was_down: bool, down: bool) -> bool:
    """The fall rule: an action falls when it takes the body from standing to down."""
    return down and not was_down


def fall_term(fell: bool, fall_penalty: float) -> float:
    """The reward's fall term: ``-fall_penalty`` on a fall, else 0."""
    return -fall_penalty if fell else 0.0


def reward(dx: float, fell: bool, fall_penalty: float) -> float:
    """The mission's reward of an action: forward torso displacement ``dx`` (m) plus its fall
    term; :func:`reward_terms` with the default weights."""
    return dx + fall_term(fell, fall_penalty)


@dataclass(frozen=True)
class RewardTerms:
    """An action's reward, term by term (Gymnasium's ``info["reward_*"]``); ``total`` is their
    sum."""

    forward: float  # forward_reward_weight x dx
    fall: float  # -fall_penalty on a fall
    energy: float  # -energy_cost_weight x the action's positive actuator work (J)
    flight: float  # -flight_cost_weight x the fraction of the action spent in the air

    @property
    def total(self) -> float:
        # In this order, the default weights (1, 0, 0) give reward() bit for bit.
        return self.forward + self.fall + self.energy + self.flight


def reward_terms(
    dx: float, fell: bool, physics: ActionPhysics, settings: SimSettings
) -> RewardTerms:
    """The reward of an action from its displacement, its fall and its physics figures, weighted
    by ``settings`` (``forward_reward_weight``, ``fall_penalty``, ``energy_cost_weight``,
    ``flight_cost_weight``)."""
    return RewardTerms(
        forward=settings.forward_reward_weight * dx,
        fall=fall_term(fell, settings.fall_penalty),
        energy=-settings.energy_cost_weight * physics.energy,
        flight=-settings.flight_cost_weight * physics.flight,
    )


# -- measurements ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reading:
    """What is measured of the body at one instant."""

    torso_x: float  # m, forward position of the torso origin (the hips)
    torso_z: float  # m, height of the torso origin above the floor
    joint_angles: np.ndarray  # rad, [right_hip, right_knee, left_hip, left_knee] (per leg)
    foot_contacts: tuple[bool, ...]  # each foot on the floor: right, left (Layout.feet)
    torso_contact: bool  # the torso touches the floor
    # The free body's (0 on the biped's rail): sideways position and orientation, Z-Y-X Euler
    torso_y: float = 0.0  # m, + left
    roll: float = 0.0  # rad, about the forward axis
    pitch: float = 0.0  # rad, + nose down
    yaw: float = 0.0  # rad, + turning left
    tilt: float = 0.0  # rad, the torso's up axis from the vertical
    split: bool = False  # the legs of a table leg (a tripod) are not all in one pose

    @property
    def down(self) -> bool:
        return is_down(self.torso_z, self.torso_contact, self.tilt)


@dataclass(frozen=True)
class LogColumns:
    """Where an action's sensor log (one ``sensordata`` row per physics step) holds what."""

    force: slice | np.ndarray  # the leg actuators' forces, N m
    speed: slice | np.ndarray  # the leg joints' speeds, rad/s, in the same order
    touch: slice | np.ndarray  # normal force on each foot and the torso, N
    torso_velocity: slice | np.ndarray  # m/s, world frame
    foot_velocity: list[slice | np.ndarray]  # each foot centre's, m/s, world frame
    foot_spin: list[slice | np.ndarray]  # each foot's angular velocity, rad/s, world frame


class Body:
    """Named measurements of a walker on MuJoCo's MjModel/MjData (ids looked up once): the
    biped, or the body ``layout`` names (default: the one the model holds, :func:`layout_of`)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, layout: Layout | None = None):
        self.model, self.data = model, data
        self.layout = plan = layout_of(model) if layout is None else layout
        # qpos and ctrl indices, public so that readers of raw state vectors can share them. A
        # free root's qpos is (x, y, z, quaternion), its body's position already in it.
        if plan.free:
            root = model.joint("root").qposadr[0]
            self.rootx, self.rooty, self.rootz = root, root + 1, root + 2
            self.root_quat = slice(root + 3, root + 7)
            self.torso_origin = np.zeros(3)
        else:
            self.rootx = model.joint("rootx").qposadr[0]
            self.rootz = model.joint("rootz").qposadr[0]
            self.rooty, self.root_quat = None, None
            self.torso_origin = model.body("torso").pos.copy()
        self.leg_qpos = np.array([model.joint(name).qposadr[0] for name in plan.joints])
        self.leg_ctrl = np.array([model.actuator(name).id for name in plan.joints])
        # Each table leg's (hip, knee) controls, those of each of its physical legs in turn
        self.group_ctrl = [
            np.concatenate([self.leg_ctrl[2 * leg : 2 * leg + 2] for leg in group])
            for group in plan.groups
        ]
        # ... as a slice when adjacent: cheaper than fancy indexing.
        self._leg_ctrl_index = [
            slice(int(cols[0]), int(cols[0]) + len(cols)) if (np.diff(cols) == 1).all() else cols
            for cols in self.group_ctrl
        ]
        self._group_size = [len(group) for group in plan.groups]
        self.floor = model.geom("floor").id
        self.torso_geom = model.geom("torso").id
        self.feet = np.array([model.geom(name).id for name in plan.feet])
        self._sensors = {
            name: slice(
                model.sensor(name).adr[0], model.sensor(name).adr[0] + model.sensor(name).dim[0]
            )
            for name in plan.sensors
        }
        # The sensor log's columns that ActionPhysics reads
        self.log_columns = LogColumns(
            force=self.columns(*(f"{joint}_frc" for joint in plan.joints)),
            speed=self.columns(*(f"{joint}_vel" for joint in plan.joints)),
            touch=self.columns(*(f"{foot}_touch" for foot in plan.feet), "torso_touch"),
            torso_velocity=self.columns("torso_linvel"),
            foot_velocity=[self.columns(f"{foot}_linvel") for foot in plan.feet],
            foot_spin=[self.columns(f"{foot}_angvel") for foot in plan.feet],
        )

    # The torso is read from qpos, not xpos: after mj_step, xpos still holds the previous step.
    def torso_x(self, qpos: np.ndarray | None = None) -> float:
        """Forward position of the torso origin (the hips), m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootx] + self.torso_origin[0])

    def torso_z(self, qpos: np.ndarray | None = None) -> float:
        """Height of the torso origin (the hips) above the floor, m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootz] + self.torso_origin[2])

    def torso_y(self, qpos: np.ndarray | None = None) -> float:
        """Sideways position of the torso origin, m, + left; 0 on the biped's rail."""
        if self.rooty is None:
            return 0.0
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rooty])

    def orientation(self, qpos: np.ndarray | None = None) -> tuple[float, float, float, float]:
        """The torso's ``(roll, pitch, yaw, tilt)``, rad: Z-Y-X Euler angles of its frame and the
        angle of its up axis from the vertical; all 0 on the biped's rail."""
        if self.root_quat is None:
            return 0.0, 0.0, 0.0, 0.0
        qpos = self.data.qpos if qpos is None else qpos
        return orientation(qpos[self.root_quat])

    def joint_angles(self) -> np.ndarray:
        """``[right_hip, right_knee, left_hip, left_knee]`` (each leg's hip and knee), rad."""
        return self.data.qpos[self.leg_qpos].copy()

    def set_joint_targets(self, leg: int, targets: np.ndarray | tuple[float, float]) -> None:
        """Set table leg ``leg``'s ``(hip, knee)`` targets, on each of its physical legs."""
        size = self._group_size[leg]
        self.data.ctrl[self._leg_ctrl_index[leg]] = targets if size == 1 else np.tile(targets, size)

    def split(self, joint_angles: np.ndarray) -> bool:
        """Whether the physical legs of a table leg read as different poses."""
        return split(joint_angles, self.layout.groups)

    def foot_heights(self) -> np.ndarray:
        """Height of the bottom of each foot over the floor (right, left), m."""
        return self.data.geom_xpos[self.feet, 2] - poses.FOOT_RADIUS

    # Sensors are computed in mj_step's forward pass, before it integrates: after a step they
    # describe the state the step started from, as the contacts and actuator forces do.
    def sensor(self, name: str) -> np.ndarray:
        """The reading of the model's sensor ``name`` (one of :data:`SENSORS`)."""
        return self.data.sensordata[self._sensors[name]].copy()

    def columns(self, *names: str) -> slice | np.ndarray:
        """The ``sensordata`` columns of sensors ``names``, in order: a slice where they are
        adjacent (a view of a log, not a copy)."""
        index = np.concatenate(
            [np.arange(self._sensors[n].start, self._sensors[n].stop) for n in names]
        )
        adjacent = bool(np.all(np.diff(index) == 1))
        return slice(int(index[0]), int(index[-1]) + 1) if adjacent else index

    def foot_forces(self) -> np.ndarray:
        """Normal force on each foot (right, left) from its touch sensor, N; 0 in the air."""
        return np.array(
            [self.data.sensordata[self._sensors[f"{foot}_touch"]][0] for foot in self.layout.feet]
        )

    def actuator_forces(self) -> np.ndarray:
        """``[right_hip, right_knee, left_hip, left_knee]`` servo torques, N m."""
        return np.array(
            [self.data.sensordata[self._sensors[f"{joint}_frc"]][0] for joint in self.layout.joints]
        )

    def floor_pairs(self) -> np.ndarray:
        """``(n, 2)`` geom ids of the contacts that touch the floor."""
        pairs = self.data.contact.geom[: self.data.ncon]
        return pairs[(pairs == self.floor).any(axis=1)]

    def floor_contacts(self) -> tuple[tuple[bool, ...], bool]:
        """Which feet (right, left) and whether the torso touch the floor."""
        # One array read of all contacts: iterating over MjContact structs is ~100x slower.
        touching = set(self.floor_pairs().ravel().tolist())
        feet = tuple(int(foot) in touching for foot in self.feet)
        return feet, self.torso_geom in touching

    def reading(self) -> Reading:
        feet, torso_contact = self.floor_contacts()
        angles = self.joint_angles()
        if not self.layout.free:
            return Reading(self.torso_x(), self.torso_z(), angles, feet, torso_contact)
        roll, pitch, yaw, tilt = self.orientation()
        return Reading(
            self.torso_x(),
            self.torso_z(),
            angles,
            feet,
            torso_contact,
            torso_y=self.torso_y(),
            roll=roll,
            pitch=pitch,
            yaw=yaw,
            tilt=tilt,
            split=self.split(angles),
        )

    def is_down(self) -> bool:
        """Whether the body is down now (:func:`is_down`)."""
        return self.reading().down

    def put_in_pose(self, leg_poses: list[table.Pose]) -> None:
        """Set the joints and their targets to ``leg_poses`` and lower the body onto the floor."""
        physical = self.layout.leg_poses(leg_poses)
        targets = np.concatenate([poses.pose_targets(pose) for pose in physical])
        self.data.qpos[self.leg_qpos] = targets
        self.data.ctrl[self.leg_ctrl] = targets
        self.data.qpos[self.rootx] = 0.0
        self.data.qpos[self.rootz] = 0.0
        if self.layout.free:
            self.data.qpos[self.rooty] = 0.0
            self.data.qpos[self.root_quat] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_kinematics(self.model, self.data)
        self.data.qpos[self.rootz] = -float(self.foot_heights().min())

    def rest_in(self, state: int) -> None:
        """Put the body into ``state``'s poses and let it settle on the floor, then move it to
        x = 0 and time 0."""
        self.put_in_pose(list(table.decode(state, self.layout.n_legs)))
        mujoco.mj_step(self.model, self.data, round(SETTLE_TIME / self.model.opt.timestep))
        self.data.qpos[self.rootx] -= self.torso_x()
        if self.layout.free:
            self.data.qpos[self.rooty] -= self.torso_y()
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)

    def move_leg(
        self,
        leg: int,
        start_pose: int,
        end_pose: int,
        steps: ActionSteps,
        advance: Advance,
        slide: poses.SlideDesign | None = None,
    ) -> None:
        """Ease ``leg``'s targets from one pose to the next, then hold them; ``advance(n)``
        steps physics ``n`` times."""
        for targets, n_steps in steps.targets(start_pose, end_pose, slide):
            self.set_joint_targets(leg, targets)
            advance(n_steps)


def physics_fault(body: Body) -> str:
    """What is physically wrong with the body now ("" when nothing): MuJoCo warnings, NaN or inf
    in the state, or the torso outside a sane box."""
    counts = body.data.warning.number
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


# -- one action ------------------------------------------------------------------------------------

Advance = Callable[[int], None]  # steps the physics n times
# Steps the physics once per row of (n, nu) controls in one call, writing each step's sensordata
# into the rows of the (n, nsensordata) log; False (nothing stepped) where it cannot, for the
# caller to step them in Python.
Stepper = Callable[[np.ndarray, np.ndarray], bool]
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
CTRL = mujoco.mjtState.mjSTATE_CTRL.value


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

    def targets(
        self, start_pose: int, end_pose: int, slide: poses.SlideDesign | None = None
    ) -> Iterator[tuple[np.ndarray, int]]:
        """The moving leg's ``(hip, knee)`` targets from one pose to the next (as ``slide``
        moves a sliding leg), each with the physics steps it is held for: the easing chunks,
        then the hold of the last."""
        schedule = poses.ease_schedule(start_pose, end_pose, self.chunks, slide)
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


def move_controls(
    body: Body,
    leg: int,
    start_pose: int,
    end_pose: int,
    steps: ActionSteps,
    ctrl: np.ndarray,
    slide: poses.SlideDesign | None = None,
) -> np.ndarray:
    """``(steps.total, nu)`` actuator targets, one row per physics step, that
    :meth:`Body.move_leg` sets from targets ``ctrl``: the other leg keeps its targets in ``ctrl``
    (its commanded poses), the moving leg's are overwritten chunk by chunk."""
    rows = np.tile(ctrl, (steps.total, 1))
    schedule = poses.ease_schedule(start_pose, end_pose, steps.chunks, slide)  # as targets
    eased = np.empty((steps.total, 2))
    easing = steps.chunk * steps.chunks
    eased[:easing] = np.repeat(schedule, steps.chunk, axis=0)
    eased[easing:] = schedule[-1]  # the hold
    columns = body.group_ctrl[leg]  # the table leg's physical legs all move alike
    rows[:, columns] = eased if len(columns) == 2 else np.tile(eased, (1, len(columns) // 2))
    return rows


def slide_of(
    state: int, action: int, design: str, moves: tuple = table.MOVES
) -> poses.SlideDesign | None:
    """The slide design that moves the leg of ``(state, action)``: ``design``'s for a slide,
    None (the plain ease) for every other move (of ``moves``, default the lab's table's)."""
    return poses.SLIDE_DESIGNS[design] if moves[state][action] is table.Move.SLIDE else None


def action_controls(
    body: Body, state: int, action: int, steps: ActionSteps, slide: str = poses.DEFAULT_SLIDE
) -> np.ndarray:
    """``(steps.total, nu)`` actuator targets of one action from rest in ``state``, as
    :func:`take_action` sets them, for stepping it natively (``mujoco.rollout``)."""
    plan = body.layout
    leg, start_pose, end_pose = plan.leg_moves[state][action]
    targets = np.zeros(body.model.nu)
    targets[body.leg_ctrl] = np.concatenate(
        [poses.pose_targets(pose) for pose in plan.leg_poses(table.decode(state, plan.n_legs))]
    )
    design = slide_of(state, action, slide, plan.moves)
    return move_controls(body, leg, start_pose, end_pose, steps, targets, design)


class NativeStepper:
    """Steps one MjData through a control array in one ``mujoco.rollout`` call, leaving it as
    ``mj_step`` row by row would: state, warm start, contacts, sensors, ``warning`` and time.

    ``mujoco.rollout`` stops at a MuJoCo warning, where a Python loop steps on (and MuJoCo's reset
    on a bad state zeroes the controls until the loop sets them again); then the data is put back
    as it was and the call says so, for the caller to step the action in Python.
    """

    def __init__(self) -> None:
        self._runner: rollout.Rollout | None = None  # made on first use: it does not pickle

    def __getstate__(self) -> dict:
        return {}

    def __setstate__(self, state: dict) -> None:
        self._runner = None

    def __call__(
        self, model: mujoco.MjModel, data: mujoco.MjData, controls: np.ndarray, log: np.ndarray
    ) -> bool:
        """Step ``data`` once per row of ``controls``, each step's ``sensordata`` into the rows of
        ``log``; False (and ``data`` untouched) where MuJoCo warned."""
        if self._runner is None:
            self._runner = rollout.Rollout(nthread=0)
        start = np.empty((1, mujoco.mj_stateSize(model, FULL)))
        mujoco.mj_getState(model, data, start[0], FULL)
        warm, ctrl = data.qacc_warmstart.copy(), data.ctrl.copy()
        self._runner.rollout(
            [model],
            [data],
            nstep=len(controls),
            control_spec=CTRL,
            initial_state=start,
            initial_warmstart=warm[None],
            control=np.ascontiguousarray(controls[None]),
            state=None,
            sensordata=log[None],
            skip_checks=True,
        )
        if not data.warning.number.any():
            return True
        mujoco.mj_setState(model, data, start[0], FULL)
        data.qacc_warmstart[:], data.ctrl[:] = warm, ctrl
        data.warning.number[:] = 0  # as every action starts: a warning blocks the next one
        return False


def recorded(advance: Advance, body: Body, log: np.ndarray) -> Advance:
    """``advance`` one physics step at a time, each step's ``sensordata`` into the next row of
    ``log``, as :class:`NativeStepper` records them."""
    rows = iter(range(len(log)))

    def step(n_steps: int) -> None:
        for _ in range(n_steps):
            advance(1)
            log[next(rows)] = body.data.sensordata

    return step


@dataclass(frozen=True)
class ActionPhysics:
    """What one action did physically, from its sensor log: one row per physics step, each
    describing the state that step started from.

    Power and acceleration are averaged over windows before they are judged: at the physics
    step, the stiff servos and soft contacts chatter, and a figure taken step by step changes
    with the timestep (positive work by 8% at each halving, peaks by 20%); averaged over the
    servos' CONTROL_PERIOD and over ACCEL_WINDOW they hold within 0.5% (README: the per-action
    physics figures).
    """

    energy: float  # J, the leg actuators' positive work: sum of max(mean force x speed, 0) dt
    flight: float  # fraction of the physics steps with nothing of the body touching the floor
    peak_accel: float  # m/s^2, the torso's largest velocity change over ACCEL_WINDOW, per second
    slip: tuple[float, float]  # m, path each foot's contact point slid while touching (right, left)


# s, the window over which the torso's acceleration is measured: twice the contacts' 5 ms time
# constant (models/walker.xml), as a 100 Hz accelerometer would read it.
ACCEL_WINDOW = 0.01


def window_sums(rows: np.ndarray, n: int) -> np.ndarray:
    """The sums of consecutive windows of ``n`` rows (the last window may be shorter)."""
    return np.add.reduceat(rows, np.arange(0, len(rows), n), axis=0)


def positive_work(power: np.ndarray, dt: float) -> float:
    """J: the positive part of each actuator's ``(steps, n)`` power (W), averaged over each
    CONTROL_PERIOD, integrated over the steps of ``dt`` seconds."""
    # A window's mean power times its duration is the sum of its steps' power times dt.
    n = max(1, round(CONTROL_PERIOD / dt))
    return float(np.maximum(window_sums(power, n), 0.0).sum() * dt)


def peak_acceleration(velocity: np.ndarray, dt: float) -> float:
    """m/s^2: the largest change of a ``(steps, 3)`` velocity between ACCEL_WINDOW means, per
    second."""
    n = max(1, round(ACCEL_WINDOW / dt))
    whole = len(velocity) // n * n  # a last, shorter window would mean over less
    change = np.diff(window_sums(velocity[:whole], n), axis=0) / n
    return float(np.sqrt((change * change).sum(axis=1).max(initial=0.0)) / (n * dt))


def action_physics(body: Body, log: np.ndarray) -> ActionPhysics:
    """The :class:`ActionPhysics` of an action's ``(steps, nsensordata)`` sensor log."""
    dt, at, radius = body.model.opt.timestep, body.log_columns, poses.FOOT_RADIUS
    touching = log[:, at.touch] > 0
    slip = []
    for foot, (velocity, spin) in enumerate(zip(at.foot_velocity, at.foot_spin, strict=True)):
        v, w = log[:, velocity], log[:, spin]
        # the velocity of the foot's lowest point: centre velocity + spin x (0, 0, -radius)
        speed = np.sqrt((v[:, 0] - radius * w[:, 1]) ** 2 + (v[:, 1] + radius * w[:, 0]) ** 2)
        slip.append(float(speed[touching[:, foot]].sum() * dt))
    return ActionPhysics(
        energy=positive_work(log[:, at.force] * log[:, at.speed], dt),
        flight=float(np.count_nonzero(~touching.any(axis=1)) / len(log)),
        peak_accel=peak_acceleration(log[:, at.torso_velocity], dt),
        slip=tuple(slip),
    )


@dataclass(frozen=True)
class Transition:
    """What one action did to the body (``WalkerSim.last``)."""

    state: int
    action: int
    next_state: int  # the state read from the body after the action
    expected: int  # the table's next state
    dx: float  # m, forward torso displacement
    torso_x: float  # m, after the action
    torso_z: float  # m, after the action
    fell: bool  # the body went from standing to down during this action (fall_edge)
    fallen: bool  # the body is down after it (is_down)
    foot_contacts: tuple[bool, ...]  # right, left (each foot, Layout.feet)
    torso_contact: bool
    reward: float
    energy: float  # J (ActionPhysics)
    flight: float  # fraction of the physics steps in the air
    peak_accel: float  # m/s^2
    slip: tuple[float, ...]  # m, right, left (each foot)
    reward_forward: float  # the reward's terms (RewardTerms)
    reward_fall: float
    reward_energy: float
    reward_flight: float
    # The free body's, after the action (0 on the biped's rail; Reading)
    torso_y: float = 0.0  # m, sideways, + left
    roll: float = 0.0  # rad
    pitch: float = 0.0  # rad
    yaw: float = 0.0  # rad
    tilt: float = 0.0  # rad, the torso's up axis from the vertical
    split: bool = False  # a tripod's legs ended in different poses: the table's state not reached


def describe(
    state: int,
    action: int,
    before: Reading,
    after: Reading,
    next_state: int,
    physics: ActionPhysics,
    settings: SimSettings,
    trans: tuple[tuple[int, ...], ...] = table.TRANS,
) -> Transition:
    """The transition an action from ``state`` made, from the readings before and after it, the
    state read after it (through the sensor model, with its noise) and its physics figures,
    rewarded as ``settings`` weighs it; ``trans`` is the table it is expected to follow."""
    dx = after.torso_x - before.torso_x
    fell = fall_edge(before.down, after.down)
    terms = reward_terms(dx, fell, physics, settings)
    return Transition(
        state=state,
        action=action,
        next_state=next_state,
        expected=trans[state][action],
        dx=dx,
        torso_x=after.torso_x,
        torso_z=after.torso_z,
        fell=fell,
        fallen=after.down,
        foot_contacts=after.foot_contacts,
        torso_contact=after.torso_contact,
        reward=terms.total,
        energy=physics.energy,
        flight=physics.flight,
        peak_accel=physics.peak_accel,
        slip=physics.slip,
        reward_forward=terms.forward,
        reward_fall=terms.fall,
        reward_energy=terms.energy,
        reward_flight=terms.flight,
        torso_y=after.torso_y,
        roll=after.roll,
        pitch=after.pitch,
        yaw=after.yaw,
        tilt=after.tilt,
        split=after.split,
    )


def take_action(
    body: Body,
    state: int,
    action: int,
    steps: ActionSteps,
    advance: Advance,
    *,
    read_state: Callable[[np.ndarray], int],
    settings: SimSettings,
    check: Callable[[], None] | None = None,
    native: Stepper | None = None,
) -> Transition:
    """Do ``action`` from ``state`` on ``body`` and describe it: ease the moving leg in (a slide
    as ``settings.slide`` designs it) and hold it, call ``check()`` (which raises on a physics
    fault), read the state with ``read_state(joint_angles)`` and describe the transition, its
    physics figures from the sensors of every physics step. Given ``native``, the action's
    :func:`move_controls` are stepped by ``native(controls, log)`` in one call,
    bit-identically; otherwise (or where it cannot) ``advance(n)`` steps the physics between
    target updates."""
    plan = body.layout
    leg, start_pose, end_pose = plan.leg_moves[state][action]
    slide = slide_of(state, action, settings.slide, plan.moves)
    before = body.reading()
    log = np.empty((steps.total, body.model.nsensordata))
    stepped = native is not None and native(
        move_controls(body, leg, start_pose, end_pose, steps, body.data.ctrl, slide), log
    )
    if not stepped:
        body.move_leg(leg, start_pose, end_pose, steps, recorded(advance, body, log), slide)
    if check is not None:
        check()
    after = body.reading()
    next_state = read_state(after.joint_angles)
    physics = action_physics(body, log)
    return describe(state, action, before, after, next_state, physics, settings, plan.trans)
