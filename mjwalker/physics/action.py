"""One action: which leg moves from which pose to which (:func:`mjwalker.lab.table.leg_move`),
its joint targets eased in along a cosine ramp over ``EASE_FRACTION`` of the action time, moved
every ``CONTROL_PERIOD`` (:class:`ActionSteps`), then held before the state is read back. The ramp
is slow enough for the push to be quasi-static: the stance foot stays put and the body moves as
far as the leg's stroke carries it (:mod:`mjwalker.physics.fidelity` measures it).

:func:`take_action` does one action on a body and :func:`describe` says what it did, as a
:class:`Transition`: ``WalkerSim``, the dm_control task and the batch all use them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from mjwalker.bodies.layout import Layout
from mjwalker.core import text
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import poses, table
from mjwalker.lab.settings import SimSettings
from mjwalker.physics.measure import (
    CONTROL_PERIOD,
    ActionPhysics,
    Body,
    Reading,
    action_physics,
)
from mjwalker.physics.rules import fall_edge, reward_terms

# An action eases its targets in over EASE_FRACTION of action_time, moving them every
# CONTROL_PERIOD, then holds them. At 0.8 s a push (the hip's 0.36 m stroke) peaks at about 0.6 g
# of torso acceleration, well inside what friction 1 gives, so the stance foot stays put; a few
# big target steps instead would jerk the body.
EASE_FRACTION = 0.9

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
        self,
        start_pose: int,
        end_pose: int,
        slide: poses.SlideDesign | None = None,
        leg: poses.Leg | None = None,
    ) -> Iterator[tuple[np.ndarray, int]]:
        """The moving ``leg``'s joint targets from one pose to the next (as ``slide`` moves a
        sliding leg), each with the physics steps it is held for: the easing chunks, then the
        hold of the last."""
        schedule = poses.ease_schedule(start_pose, end_pose, self.chunks, slide, leg)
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
            f"action_time {action_time:g} s is too short to ease a leg at "
            f"{text.a_or_an(f'{timestep * 1e3:g} ms')} physics step: use at least "
            f"{shortest * timestep:g} s"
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
    :func:`move_leg` sets from targets ``ctrl``: the other leg keeps its targets in ``ctrl``
    (its commanded poses), the moving leg's are overwritten chunk by chunk."""
    rows = np.tile(ctrl, (steps.total, 1))
    shape = moving_leg(body.layout, leg)
    schedule = poses.ease_schedule(start_pose, end_pose, steps.chunks, slide, shape)
    eased = np.empty((steps.total, schedule.shape[1]))
    easing = steps.chunk * steps.chunks
    eased[:easing] = np.repeat(schedule, steps.chunk, axis=0)
    eased[easing:] = schedule[-1]  # the hold
    columns = body.group_ctrl[leg]  # the table leg's physical legs all move alike
    copies = len(columns) // schedule.shape[1]
    rows[:, columns] = eased if copies == 1 else np.tile(eased, (1, copies))
    return rows


def moving_leg(plan: Layout, leg: int) -> poses.Leg:
    """The shape of table leg ``leg``'s physical legs (a tripod's three are alike)."""
    return plan.legs[plan.groups[leg][0]].shape


def move_leg(
    body: Body,
    leg: int,
    start_pose: int,
    end_pose: int,
    steps: ActionSteps,
    advance: Advance,
    slide: poses.SlideDesign | None = None,
) -> None:
    """Ease table leg ``leg``'s targets from one pose to the next, then hold them;
    ``advance(n)`` steps physics ``n`` times."""
    shape = moving_leg(body.layout, leg)
    for targets, n_steps in steps.targets(start_pose, end_pose, slide, shape):
        body.set_joint_targets(leg, targets)
        advance(n_steps)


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
    targets[body.leg_ctrl] = plan.pose_targets(table.decode(state, plan.n_legs))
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
class Transition:
    """What one action did to the body (``WalkerSim.last``)."""

    state: int
    action: int
    next_state: int  # the state read from the body after the action
    expected: int  # the table's next state
    dx: float  # m, forward torso displacement
    x_position: float  # m, after the action
    torso_z: float  # m, after the action
    fell: bool  # the body went from standing to down during this action (fall_edge)
    fallen: bool  # the body is down after it (is_down)
    foot_contacts: tuple[bool, ...]  # right, left (each foot, Layout.feet)
    torso_contact: bool
    reward: float  # the sim's (reward_sim), or the table's R[state, action] (reward_source)
    energy: float  # J (ActionPhysics)
    flight: float  # fraction of the physics steps in the air
    peak_accel: float  # m/s^2
    slip: tuple[float, ...]  # m, right, left (each foot)
    reward_forward: float  # the reward's terms (RewardTerms)
    reward_fall: float
    reward_energy: float
    reward_flight: float
    # The free body's, after the action (0 on the biped's rail; Reading)
    y_position: float = 0.0  # m, sideways, + left
    roll: float = 0.0  # rad
    pitch: float = 0.0  # rad
    yaw: float = 0.0  # rad
    tilt: float = 0.0  # rad, the torso's up axis from the vertical
    split: bool = False  # a tripod's legs ended in different poses: the table's state not reached
    reward_sim: float = 0.0  # the sim's reward, the terms' total, whichever reward was given
    reward_source: str = "sim"  # "sim", or "table": SimSettings.table_reward's R[state, action]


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
    dx = after.x_position - before.x_position
    fell = fall_edge(before.down, after.down)
    terms = reward_terms(dx, fell, physics, settings)
    table_reward = settings.table_reward
    return Transition(
        state=state,
        action=action,
        next_state=next_state,
        expected=trans[state][action],
        dx=dx,
        x_position=after.x_position,
        torso_z=after.torso_z,
        fell=fell,
        fallen=after.down,
        foot_contacts=after.foot_contacts,
        torso_contact=after.torso_contact,
        reward=terms.total if table_reward is None else table_reward[state][action],
        energy=physics.energy,
        flight=physics.flight,
        peak_accel=physics.peak_accel,
        slip=physics.slip,
        reward_forward=terms.forward,
        reward_fall=terms.fall,
        reward_energy=terms.energy,
        reward_flight=terms.flight,
        y_position=after.y_position,
        roll=after.roll,
        pitch=after.pitch,
        yaw=after.yaw,
        tilt=after.tilt,
        split=after.split,
        reward_sim=terms.total,
        reward_source="sim" if table_reward is None else "table",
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
        move_leg(body, leg, start_pose, end_pose, steps, recorded(advance, body, log), slide)
    if check is not None:
        check()
    after = body.reading()
    next_state = read_state(after.joint_angles)
    physics = action_physics(body, log)
    return describe(state, action, before, after, next_state, physics, settings, plan.trans)
