"""The sim as a measuring instrument: does the body walk by physics, and do its numbers hold?

A down leg at angle ``+-th`` can carry the hip at most its *kinematic stroke* over a foot that stays
put (:func:`stroke`); a push that goes further is flight or sliding. So every physics step of a
trial is watched (:class:`StepLog`): whether a foot touches the floor, how deep a foot sinks into
it, how fast each touching foot slides; and every action's own figures (its flight, peak torso
acceleration, slip and energy: :class:`mjwalker.physics.measure.ActionPhysics`) judge each move and
each known gait (:func:`move_figures`, :func:`gait_soundness`). :func:`measure` reports those
figures for the ``check`` and the continuous walk of the default body. How they hold as the
physics varies (timestep, friction, masses, servo stiffness, slope, sensor noise):
:mod:`mjwalker.physics.variations`; the figures as a report and a map:
:mod:`mjwalker.app.fidelity_report`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from mjwalker.bodies.layout import Layout
from mjwalker.lab import gaits, table
from mjwalker.lab.settings import EVALUATION_STEPS, WALK_START
from mjwalker.physics import trials
from mjwalker.physics.measure import Body
from mjwalker.physics.model import gravity
from mjwalker.physics.sim import WalkerSim

WALK_STEPS = 160  # 20 cycles of the table's 8-action walk
PAIRS = table.N_STATES * table.N_ACTIONS  # the check's (state, action) pairs


def stroke(model: mujoco.MjModel, plan: Layout) -> float:
    """The hip's travel over one forward push with a fixed foot, from the model's geometry (m).

    The leg joints are put at the down&forward and the down&back targets and the hip's horizontal
    offset from the foot centre is read off the model's kinematics; a sphere foot also rolls, which
    carries the hip a further ``radius x`` the shin's rotation.
    """
    shape = plan.legs[0].shape
    forward, back = (shape.pose_targets(p) for p in (table.Pose.DOWN_FORWARD, table.Pose.DOWN_BACK))
    return leg_travel(model, plan, 0, forward, back)  # the biped's right leg, hexapod's front left


def leg_travel(
    model: mujoco.MjModel, plan: Layout, leg: int, before: np.ndarray, after: np.ndarray
) -> float:
    """How far forward (m) physical leg ``leg``'s joint angles going from ``before`` to ``after``
    carry its hip over a foot that rolls without slipping (:func:`stroke`'s kinematics, for any
    two joint readings)."""
    data = mujoco.MjData(model)
    body = Body(model, data, plan)
    leg_of = plan.legs[leg]
    hip, foot = model.body(leg_of.links[0]).id, model.geom(leg_of.foot).id
    offsets, foot_angles = [], []
    for angles in (before, after):
        data.qpos[body.leg_qpos[plan.joint_slices[leg]]] = angles
        mujoco.mj_kinematics(model, data)
        offsets.append(data.xpos[hip, 0] - data.geom_xpos[foot, 0])
        foot_angles.append(sum(angles))  # the foot's pitch: the leg's joint angles summed
    radius = model.geom_size[foot, 0]
    return float(offsets[1] - offsets[0] + radius * (foot_angles[0] - foot_angles[1]))


@dataclass(frozen=True)
class PushAccount:
    """Where a forward push from rest took the hips, against what the pushing legs measured: the
    hips' travel over each foot from its joint readings before and after (:func:`leg_travel`) and
    each foot's slip. Whatever of ``dx`` these leave unexplained (``residual``) is flight, the
    torso's tilt or sliding the readings missed."""

    state: int
    action: int
    dx: float  # m, the torso's displacement
    travel: float  # m, the pushing legs' mean leg_travel from their measured joint angles
    slip: float  # m, their feet's mean net contact-point displacement, + forward
    tilt: float  # rad, the torso's after the push

    @property
    def residual(self) -> float:
        """m: ``dx`` less the legs' travel and their feet's slip."""
        return self.dx - self.travel - self.slip


def push_account(walker: WalkerSim, state: int, action: int) -> PushAccount:
    """Take the push ``(state, action)`` from rest and account for its displacement."""
    body, model = walker.body, walker.model
    legs = body.layout.groups[table.LEG_MOVES[state][action][0]]
    walker.reset(state)
    before, x0 = body.joint_angles(), body.x_position()
    feet0 = walker.data.geom_xpos[body.feet[list(legs)], 0].copy()
    walker.go(action)
    after = body.joint_angles()
    feet1 = walker.data.geom_xpos[body.feet[list(legs)], 0]
    travel, slip = [], []
    for leg, start, end in zip(legs, feet0, feet1, strict=True):
        angles = body.layout.joint_slices[leg]
        travel.append(leg_travel(model, body.layout, leg, before[angles], after[angles]))
        # the foot centre's own roll is radius x the foot's rotation; the rest is slip
        rolled = body.foot_radius[leg] * (before[angles].sum() - after[angles].sum())
        slip.append(end - start - rolled)
    tilt = body.orientation()[3]
    return PushAccount(
        state, action, body.x_position() - x0, float(np.mean(travel)), float(np.mean(slip)), tilt
    )


def push_accounts(walker: WalkerSim) -> list[PushAccount]:
    """Every forward push of the table from rest, accounted for (:func:`push_account`)."""
    return [
        push_account(walker, state, action)
        for state in range(table.N_STATES)
        for action in range(table.N_ACTIONS)
        if table.MOVES[state][action] is table.Move.FORWARD_PUSH
    ]


class StepLog:
    """An observer for :meth:`WalkerSim.watch` that records every physics step: feet on the floor,
    the deepest foot penetration, each foot's sliding speed at its contact point and the torso's
    height."""

    def __init__(self, walker: WalkerSim):
        self.walker = walker
        self._feet = walker.body.feet.tolist()
        self._radius = walker.model.geom_size[walker.body.feet, 0].tolist()
        self._velocity = np.zeros(6)
        self.on_floor: list[tuple[bool, ...]] = []
        self.slip_speed: list[tuple[float, ...]] = []  # m/s, signed, 0 for a foot in the air
        self.penetration: list[float] = []  # m, deepest foot below the floor surface (>= 0)
        self.torso_z: list[float] = []
        self.tilt: list[float] = []  # rad, the torso's up axis from the vertical (free bodies)

    def __call__(self) -> None:
        # Plain Python over the few contacts: at every physics step, numpy's per-call cost on
        # arrays this small would be most of the trial's time.
        model, data, body = self.walker.model, self.walker.data, self.walker.body
        ncon, floor = data.ncon, body.floor
        nearest: dict[int, float] = {}  # foot geom -> its deepest contact's distance
        for (geom1, geom2), dist in zip(
            data.contact.geom[:ncon].tolist(), data.contact.dist[:ncon].tolist(), strict=True
        ):
            other = geom2 if geom1 == floor else geom1 if geom2 == floor else None
            if other is not None and dist < nearest.get(other, math.inf):
                nearest[other] = dist
        slip, depth = [], 0.0
        for foot, radius in zip(self._feet, self._radius, strict=True):
            if foot in nearest:
                depth = max(depth, -nearest[foot])
                # the foot's velocity at its lowest point: centre velocity + omega x (0, 0, -r)
                mujoco.mj_objectVelocity(
                    model, data, mujoco.mjtObj.mjOBJ_GEOM, foot, self._velocity, 0
                )
                slip.append(float(self._velocity[3] - radius * self._velocity[1]))
            else:
                slip.append(0.0)
        self.on_floor.append(tuple(foot in nearest for foot in self._feet))
        self.slip_speed.append(tuple(slip))
        self.penetration.append(depth)
        self.torso_z.append(body.torso_z())
        if body.layout.free:
            self.tilt.append(body.orientation()[3])

    def __len__(self) -> int:
        return len(self.on_floor)


@dataclass(frozen=True)
class PushFigures:
    """What the forward pushes of a trial did, against the kinematic stroke."""

    count: int  # the figures below are None when there was no push
    stroke_ratio_mean: float | None  # torso displacement per push / stroke
    stroke_ratio_min: float | None
    stroke_ratio_max: float | None
    slip_max: float | None  # m, worst push: path length the stance foot slid at its contact point
    slip_net_max: float | None  # m, worst push: the stance foot contact point's net displacement
    peak_acceleration: float | None  # m/s^2, the torso's, over all pushes
    friction_use: float | None  # peak_acceleration / (friction g cos slope): < 1 or a foot slides


@dataclass(frozen=True)
class TrialFigures:
    steps: int  # actions
    agree: int
    falls: int
    falls_as_table: bool  # exactly the table's fall pairs fell (check) / no fall (walk)
    distance: float | None  # m (walks only)
    speed: float | None  # m/s (walks only)
    flight_steps: int  # physics steps with no foot on the floor (walks only)
    physics_steps: int
    penetration_max: float  # m, deepest foot below the floor surface
    torso_z_min: float | None  # m (walks only)
    pushes: PushFigures
    moves: list[MoveFigures] = field(default_factory=list)  # the check's, move by move
    # The free body's (0 on the biped's rail)
    tilt_max: float = 0.0  # rad, the torso's largest tilt at any physics step
    sideways: float = 0.0  # m, the walk's sideways drift, + left (walks only)
    yaw: float = 0.0  # rad, the walk's heading at its end, + left (walks only)


def _watched(walker: WalkerSim, run) -> tuple[object, StepLog]:
    """``run()`` with every physics step logged."""
    log = StepLog(walker)
    walker.watch(log, walker.model.opt.timestep)
    try:
        return run(), log
    finally:
        walker.watch(None)


@dataclass(frozen=True)
class Push:
    """A forward push of a trial: its action's index, the leg that pushed and what it did."""

    index: int
    leg: int
    dx: float  # m
    peak_accel: float  # m/s^2, the action's (ActionPhysics)
    slip: float  # m, the pushing foot's contact-point path (ActionPhysics)


def _push_figures(walker: WalkerSim, log: StepLog, pushes: list[Push]) -> PushFigures:
    """Every action takes ``walker.n_substeps`` physics steps, and resets take none."""
    dt, length, n = (
        walker.model.opt.timestep,
        stroke(walker.model, walker.layout),
        walker.n_substeps,
    )
    slip = np.array(log.slip_speed)
    groups = walker.body.layout.groups  # the feet of each table leg: the biped's one, a tripod's
    nets = [
        max(
            abs(float(slip[push.index * n : (push.index + 1) * n, foot].sum() * dt))
            for foot in groups[push.leg]
        )
        for push in pushes
    ]
    paths, peaks = [push.slip for push in pushes], [push.peak_accel for push in pushes]
    if not pushes:
        return PushFigures(0, *[None] * 7)
    ratios = [push.dx / length for push in pushes]
    normal = friction_g(walker)
    return PushFigures(
        count=len(pushes),
        stroke_ratio_mean=float(np.mean(ratios)),
        stroke_ratio_min=min(ratios),
        stroke_ratio_max=max(ratios),
        slip_max=max(paths),
        slip_net_max=max(nets),
        peak_acceleration=max(peaks),
        friction_use=max(peaks) / normal,
    )


# The soundness targets of a move or a gait: at most this fraction of its physics steps in the
# air, and torso peaks of at most this many times friction x g.
FLIGHT_LIMIT = 0.01
PEAK_LIMIT = 1.5


@dataclass(frozen=True)
class MoveFigures:
    """One of the table's moves over its pairs from rest: its physics at its worst."""

    move: str  # the table's move, or "crouch" for every move out of a both-up state
    pairs: int
    flight_max: float  # fraction of an action's physics steps in the air
    peak_accel_max: float  # m/s^2
    slip_max: float  # m, a foot's contact-point path in one action
    energy_mean: float  # J per action
    dx_min: float  # m
    dx_max: float  # m
    sound: bool | None  # the targets hold (None for falls and the crouch, which are excepted)


def friction_g(walker: WalkerSim) -> float:
    """m/s^2: friction x g on the walker's floor (the acceleration friction can give a foot)."""
    slope = math.cos(math.radians(walker.settings.slope))
    return float(walker.model.geom("floor").friction[0]) * gravity(walker.model) * slope


def sound(flight: float, peak_accel: float, walker: WalkerSim) -> bool:
    """Whether a move or gait meets the soundness targets on ``walker``'s floor."""
    return flight <= FLIGHT_LIMIT and peak_accel <= PEAK_LIMIT * friction_g(walker)


def walk_is_sound(walked: trials.WalkReport, walker: WalkerSim) -> bool:
    """Whether a gait walked on ``walker`` meets the soundness targets and never fell."""
    return sound(walked.flight_fraction, walked.peak, walker) and not walked.falls


def move_figures(walker: WalkerSim, rows: list[trials.CheckRow]) -> list[MoveFigures]:
    """Each move's figures over the check's pairs from standing states, and the crouch's."""
    groups: dict[str, list[trials.CheckRow]] = {}
    for row in rows:
        name = "crouch" if row.state in table.CROUCH_STATES else row.move.value
        groups.setdefault(name, []).append(row)
    figures_of = []
    for name, group in groups.items():
        flight = max(row.flight for row in group)
        peak = max(row.peak_accel for row in group)
        excepted = name in ("crouch", table.Move.FALL.value)
        figures_of.append(
            MoveFigures(
                move=name,
                pairs=len(group),
                flight_max=flight,
                peak_accel_max=peak,
                slip_max=max(max(row.slip) for row in group),
                energy_mean=float(np.mean([row.energy for row in group])),
                dx_min=min(row.dx for row in group),
                dx_max=max(row.dx for row in group),
                sound=None if excepted else sound(flight, peak, walker),
            )
        )
    return figures_of


@dataclass(frozen=True)
class GaitSoundness:
    """A named gait walked in the sim, judged as a physicist would."""

    gait: str  # in the table's moves (mjwalker.lab.gaits.story)
    speed: float  # m/s
    cost_of_transport: float
    flight: float  # fraction of the walk's physics steps in the air
    peak_accel: float  # m/s^2
    falls: int
    sound: bool


def gait_soundness(walker: WalkerSim, steps: int = EVALUATION_STEPS) -> list[GaitSoundness]:
    """The gaits the table and its learners know (mjwalker.lab.gaits), each walked ``steps``
    actions from a state on its cycle."""
    judged = []
    for gait in gaits.KNOWN_POLICIES:
        walked = trials.walk(walker, gait.policy, steps, gait.start)
        judged.append(
            GaitSoundness(
                gait=gait.story,
                speed=walked.speed,
                cost_of_transport=walked.cost_of_transport,
                flight=walked.flight_fraction,
                peak_accel=walked.peak,
                falls=walked.falls,
                sound=walk_is_sound(walked, walker),
            )
        )
    return judged


def check_trial(walker: WalkerSim) -> TrialFigures:
    """The 64-pair check from rest (:func:`mjwalker.physics.trials.check`), every physics step
    watched.
    Flight is not counted here: a fall lifts both feet by design."""
    rows, log = _watched(walker, lambda: trials.check(walker))
    pushes = [
        _push(walker, i, row.state, row.action, row.dx, row.peak_accel, row.slip)
        for i, row in enumerate(rows)
        if row.move is table.Move.FORWARD_PUSH
    ]
    return TrialFigures(
        steps=len(rows),
        agree=trials.agreement(rows),
        falls=sum(row.fell for row in rows),
        falls_as_table=trials.falls_as_table(rows),
        distance=None,
        speed=None,
        flight_steps=0,
        physics_steps=len(log),
        penetration_max=max(log.penetration),
        torso_z_min=None,
        pushes=_push_figures(walker, log, pushes),
        moves=move_figures(walker, rows),
        tilt_max=max(log.tilt, default=0.0),
    )


def _push(
    walker: WalkerSim,
    index: int,
    state: int,
    action: int,
    dx: float,
    peak: float,
    slip: tuple[float, ...],
) -> Push:
    """The push of ``(state, action)``, its slip the most any foot of the pushing leg slid."""
    leg = table.LEG_MOVES[state][action][0]
    feet = walker.body.layout.groups[leg]
    return Push(index, leg, dx, peak, max(slip[foot] for foot in feet))


def walk_trial(
    walker: WalkerSim, policy: object = None, steps: int = WALK_STEPS, start: int = WALK_START
) -> TrialFigures:
    """The table's walk gait (or ``policy``) walked continuously, every physics step watched."""
    policy = trials.table_walk_policy() if policy is None else policy
    walked, log = _watched(walker, lambda: trials.walk(walker, policy, steps, start))
    actions = zip(
        walked.states, walked.actions, walked.dx, walked.peak_accel, walked.slip, strict=False
    )
    pushes = [
        _push(walker, i, *action)
        for i, action in enumerate(actions)
        if table.MOVES[action[0]][action[1]] is table.Move.FORWARD_PUSH
    ]
    return TrialFigures(
        steps=walked.steps,
        agree=walked.agree,
        falls=walked.falls,
        falls_as_table=walked.falls == 0,
        distance=walked.distance,
        speed=walked.speed,
        flight_steps=sum(not any(feet) for feet in log.on_floor),
        physics_steps=len(log),
        penetration_max=max(log.penetration),
        torso_z_min=min(log.torso_z),
        pushes=_push_figures(walker, log, pushes),
        tilt_max=max(log.tilt, default=0.0),
        sideways=walked.sideways,
        yaw=walked.yaw,
    )


def crouch_height(walker: WalkerSim) -> float:
    """The highest torso of the four both-legs-up states at rest (m)."""
    heights = []
    for state in table.CROUCH_STATES:
        walker.reset(state)
        heights.append(walker.body.torso_z())
    return max(heights)


@dataclass(frozen=True)
class Fidelity:
    stroke: float  # m
    geometric_speed: float  # m/s, the walk's pushes times the stroke over its sim time
    check: TrialFigures
    walk: TrialFigures
    crouch_height: float  # m
    fall_height: float  # m
    walk_margin: float  # m, lowest torso height of the walk above the fall line
    crouch_margin: float  # m, crouch rest height below the fall line
    gaits: list[GaitSoundness] = field(default_factory=list)
    push_accounts: list[PushAccount] = field(default_factory=list)  # the check's pushes
    convergence: list[dict] = field(default_factory=list)
    sweeps: dict[str, list[dict]] = field(default_factory=dict)
    random: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return asdict(self)


def measure(walk_steps: int = WALK_STEPS, **settings: object) -> Fidelity:
    """The fidelity figures of a body (WalkerSim keywords), its walk ``walk_steps`` actions long,
    without convergence and sweeps."""
    walker = WalkerSim(**settings)
    length = stroke(walker.model, walker.layout)
    checked, walked = check_trial(walker), walk_trial(walker, steps=walk_steps)
    crouch = crouch_height(walker)
    return Fidelity(
        stroke=length,
        geometric_speed=walked.pushes.count
        * length
        / (walked.physics_steps * walker.model.opt.timestep),
        check=checked,
        walk=walked,
        crouch_height=crouch,
        fall_height=walker.layout.fall.height,
        walk_margin=walked.torso_z_min - walker.layout.fall.height,
        crouch_margin=walker.layout.fall.height - crouch,
        gaits=gait_soundness(walker),
        push_accounts=push_accounts(walker),
    )
