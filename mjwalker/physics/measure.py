"""Named measurements of a body on MuJoCo's MjModel/MjData, like dm_control's Physics.

:class:`Body` names what is read off the model and data (the torso's position and orientation,
the joint angles, floor contacts, foot heights and the sensors the body's layout derives) and
:meth:`Body.reading` takes them together as a :class:`Reading`. :func:`action_physics` reads an
action's sensor log, one row per physics step, as an :class:`ActionPhysics`: its positive work,
its time in the air, its peak torso acceleration and each foot's slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mjwalker.bodies.layout import Layout
from mjwalker.lab import table

SETTLE_TIME = 0.5  # s the body rests after being put into a state
CONTROL_PERIOD = 0.002  # s between servo target updates: the period power is averaged over
# m, torso x outside this (or z outside 0..2 m) counts as a physics fault; the longest walk the
# CLI allows (validate.MAX_CYCLES cycles of at most 16 actions) covers well under 1e4 m.
ARENA = (-1e6, 1e6)


def orientation(quat: np.ndarray) -> tuple[float, float, float, float]:
    """``(roll, pitch, yaw, tilt)`` of a unit quaternion ``(w, x, y, z)``, rad: its Z-Y-X Euler
    angles and the angle of its z axis from the vertical."""
    w, x, y, z = (float(q) for q in quat)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    tilt = math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))
    return roll, pitch, yaw, tilt


@dataclass(frozen=True)
class Reading:
    """What is measured of the body at one instant."""

    x_position: float  # m, forward position of the torso origin (the hips)
    torso_z: float  # m, height of the torso origin above the floor
    joint_angles: np.ndarray  # rad, [right_hip, right_knee, left_hip, left_knee] (per leg)
    foot_contacts: tuple[bool, ...]  # each foot on the floor: right, left (Layout.feet)
    torso_contact: bool  # the torso touches the floor
    # The free body's (0 on the biped's rail): sideways position and orientation, Z-Y-X Euler
    y_position: float = 0.0  # m, + left
    roll: float = 0.0  # rad, about the forward axis
    pitch: float = 0.0  # rad, + nose down
    yaw: float = 0.0  # rad, + turning left
    tilt: float = 0.0  # rad, the torso's up axis from the vertical
    split: bool = False  # the legs of a table leg (a tripod) are not all in one pose
    down: bool = False  # the body is down (its Layout.fall rule)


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
    """Named measurements of the body ``layout`` defines on MuJoCo's MjModel/MjData (ids looked
    up once)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, layout: Layout):
        self.model, self.data = model, data
        self.layout = plan = layout
        self._root(model, plan)
        self.leg_qpos = np.array([model.joint(name).qposadr[0] for name in plan.joints])
        self.leg_ctrl = np.array([model.actuator(name).id for name in plan.joints])
        # Each table leg's controls, those of each of its physical legs in turn
        self.group_ctrl = [
            np.concatenate([self.leg_ctrl[plan.joint_slices[leg]] for leg in group])
            for group in plan.groups
        ]
        # ... as a slice when adjacent: cheaper than fancy indexing.
        self._leg_ctrl_index = [
            slice(int(cols[0]), int(cols[0]) + len(cols)) if (np.diff(cols) == 1).all() else cols
            for cols in self.group_ctrl
        ]
        self._group_size = [len(group) for group in plan.groups]
        self.floor = model.geom("floor").id
        self.torso_geom = model.geom(plan.torso).id
        self.feet = np.array([model.geom(name).id for name in plan.feet])
        self.foot_radius = model.geom_size[self.feet, 0]  # m, a sphere's or a capsule's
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

    def _root(self, model: mujoco.MjModel, plan: Layout) -> None:
        """The root's qpos indices, public so that readers of raw state vectors can share them.
        A free root's qpos is (x, y, z, quaternion), its body's position already in it; a planar
        root's pitch is its hinge ``rooty``."""
        self.rooty = self.root_quat = self.pitch = None
        if plan.free:
            root = model.joint("root").qposadr[0]
            self.rootx, self.rooty, self.rootz = root, root + 1, root + 2
            self.root_quat = slice(root + 3, root + 7)
            self.torso_origin = np.zeros(3)
            return
        self.rootx = model.joint("rootx").qposadr[0]
        self.rootz = model.joint("rootz").qposadr[0]
        if plan.root == "planar":
            self.pitch = model.joint("rooty").qposadr[0]
        self.torso_origin = model.body(plan.torso).pos.copy()

    # The torso is read from qpos, not xpos: after mj_step, xpos still holds the previous step.
    def x_position(self, qpos: np.ndarray | None = None) -> float:
        """Forward position of the torso origin (the hips), m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootx] + self.torso_origin[0])

    def torso_z(self, qpos: np.ndarray | None = None) -> float:
        """Height of the torso origin (the hips) above the floor, m; of ``qpos`` when given."""
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rootz] + self.torso_origin[2])

    def y_position(self, qpos: np.ndarray | None = None) -> float:
        """Sideways position of the torso origin, m, + left; 0 on the biped's rail."""
        if self.rooty is None:
            return 0.0
        qpos = self.data.qpos if qpos is None else qpos
        return float(qpos[self.rooty])

    def orientation(self, qpos: np.ndarray | None = None) -> tuple[float, float, float, float]:
        """The torso's ``(roll, pitch, yaw, tilt)``, rad: Z-Y-X Euler angles of its frame and the
        angle of its up axis from the vertical; all 0 on the biped's rail, pitch alone on a
        planar root."""
        qpos = self.data.qpos if qpos is None else qpos
        if self.root_quat is not None:
            return orientation(qpos[self.root_quat])
        if self.pitch is not None:
            pitch = float(qpos[self.pitch])
            return 0.0, pitch, 0.0, abs(pitch)
        return 0.0, 0.0, 0.0, 0.0

    def joint_angles(self) -> np.ndarray:
        """Every leg joint's angle, rad, in ``layout.joints`` order (the biped's
        ``[right_hip, right_knee, left_hip, left_knee]``)."""
        return self.data.qpos[self.leg_qpos].copy()

    def set_joint_targets(self, leg: int, targets: np.ndarray | tuple[float, ...]) -> None:
        """Set table leg ``leg``'s joint targets (a physical leg's), on each of its physical
        legs."""
        size = self._group_size[leg]
        self.data.ctrl[self._leg_ctrl_index[leg]] = targets if size == 1 else np.tile(targets, size)

    def foot_heights(self) -> np.ndarray:
        """Height of the bottom of each foot over the floor (right, left), m."""
        return self.data.geom_xpos[self.feet, 2] - self.foot_radius

    # Sensors are computed in mj_step's forward pass, before it integrates: after a step they
    # describe the state the step started from, as the contacts and actuator forces do.
    def sensor(self, name: str) -> np.ndarray:
        """The reading of the model's sensor ``name`` (one of ``layout.sensors``)."""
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
        """Every leg servo's torque, N m, in ``layout.joints`` order."""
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
        angles, x, z = self.joint_angles(), self.x_position(), self.torso_z()
        if self.layout.root == "rail":
            down = self.layout.fall.down(z, torso_contact)
            return Reading(x, z, angles, feet, torso_contact, down=down)
        roll, pitch, yaw, tilt = self.orientation()
        return Reading(
            x,
            z,
            angles,
            feet,
            torso_contact,
            y_position=self.y_position(),
            roll=roll,
            pitch=pitch,
            yaw=yaw,
            tilt=tilt,
            split=self.layout.split(angles),
            down=self.layout.fall.down(z, torso_contact, tilt),
        )

    def is_down(self) -> bool:
        """Whether the body is down now (its ``layout.fall`` rule)."""
        return self.reading().down

    def put_in_pose(self, leg_poses: list[table.Pose]) -> None:
        """Set the joints and their targets to ``leg_poses`` and lower the body onto the floor."""
        targets = self.layout.pose_targets(leg_poses)
        self.data.qpos[self.leg_qpos] = targets
        self.data.ctrl[self.leg_ctrl] = targets
        self.data.qpos[self.rootx] = 0.0
        self.data.qpos[self.rootz] = 0.0
        if self.layout.free:
            self.data.qpos[self.rooty] = 0.0
            self.data.qpos[self.root_quat] = (1.0, 0.0, 0.0, 0.0)
        if self.pitch is not None:
            self.data.qpos[self.pitch] = 0.0
        mujoco.mj_kinematics(self.model, self.data)
        self.data.qpos[self.rootz] = -float(self.foot_heights().min())

    def rest_in(self, state: int) -> None:
        """Put the body into ``state``'s poses and let it settle on the floor, then move it to
        x = 0 and time 0."""
        self.put_in_pose(list(table.decode(state, self.layout.n_legs)))
        mujoco.mj_step(self.model, self.data, round(SETTLE_TIME / self.model.opt.timestep))
        self.data.qpos[self.rootx] -= self.x_position()
        if self.layout.free:
            self.data.qpos[self.rooty] -= self.y_position()
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)


def physics_fault(body: Body) -> str:
    """What is physically wrong with the body now ("" when nothing): MuJoCo warnings, NaN or inf
    in the state, or the torso outside a sane box."""
    counts = body.data.warning.number
    if counts.any():
        warned = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
        return f"MuJoCo warned {', '.join(warned)}"
    # MuJoCo itself warns on NaN/inf in qpos, qvel or qacc (mjWARN_BADQPOS, ...).
    x, z = body.x_position(), body.torso_z()
    if not (math.isfinite(x) and math.isfinite(z)):
        return "the state holds NaN or inf"
    if not ARENA[0] < x < ARENA[1]:
        return f"the torso walked out of the arena (x={x:.0f} m, the bound is {ARENA[1]:g} m)"
    if not 0.0 < z < 2.0:
        return f"the torso left the arena (z={z:.2f} m, outside 0..2 m)"
    return ""


@dataclass(frozen=True)
class ActionPhysics:
    """What one action did physically, from its sensor log: one row per physics step, each
    describing the state that step started from.

    Power and acceleration are averaged over windows before they are judged: at the physics
    step, the stiff servos and soft contacts chatter, and a figure taken step by step changes
    with the timestep (positive work by 8% at each halving, peaks by 20%); averaged over the
    servos' CONTROL_PERIOD and over ACCEL_WINDOW they hold within 0.5% (docs/physics.md: Every
    action's physics).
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
    dt, at = body.model.opt.timestep, body.log_columns
    touching = log[:, at.touch] > 0
    slip = []
    for foot, (velocity, spin) in enumerate(zip(at.foot_velocity, at.foot_spin, strict=True)):
        v, w, radius = log[:, velocity], log[:, spin], float(body.foot_radius[foot])
        # the velocity of the foot's lowest point: centre velocity + spin x (0, 0, -radius)
        speed = np.sqrt((v[:, 0] - radius * w[:, 1]) ** 2 + (v[:, 1] + radius * w[:, 0]) ** 2)
        slip.append(float(speed[touching[:, foot]].sum() * dt))
    return ActionPhysics(
        energy=positive_work(log[:, at.force] * log[:, at.speed], dt),
        flight=float(np.count_nonzero(~touching.any(axis=1)) / len(log)),
        peak_accel=peak_acceleration(log[:, at.torso_velocity], dt),
        slip=tuple(slip),
    )
