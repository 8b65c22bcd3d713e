"""The MuJoCo biped in dm_control style: a ``Physics`` with named measurements, the ``Walk`` task
and ``load()``, which returns a ``dm_env.Environment``.

One environment step is one abstract action, done by :func:`mjwalker.physics.action.take_action` as
``WalkerSim.go`` does it: the moving leg's joint targets are eased in, then held for the rest of
the action time. dm_control's ``control.Environment`` steps the physics a fixed number of
substeps with one control per step, so an action does not fit its ``step()``;
``WalkEnvironment`` here is a ``control.Environment`` that keeps its contract (``Task`` hooks,
reset on the step after the last, discount 0 on termination and 1 at the time limit) and lets
``Walk.before_step`` drive the physics through the action.
"""

from __future__ import annotations

import collections
import functools

import dm_env
import numpy as np
from dm_control import mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from mjwalker.bodies import registry
from mjwalker.bodies.biped import BIPED
from mjwalker.bodies.layout import Layout
from mjwalker.core import validate
from mjwalker.core.errors import PhysicsError
from mjwalker.lab import table
from mjwalker.lab.settings import SettingsView, SimSettings
from mjwalker.physics import sim
from mjwalker.physics.action import (
    ActionSteps,
    NativeStepper,
    Transition,
    action_steps,
    take_action,
)
from mjwalker.physics.measure import Body, physics_fault
from mjwalker.physics.model import load_model, varied_model

DEFAULT_TIME_LIMIT = 50  # actions per episode


class Physics(mujoco.Physics):
    """A body's physics with the measurements of :class:`mjwalker.physics.measure.Body` by name;
    :func:`physics_of` gives the class of each body (its ``layout``), so copies keep it."""

    legacy_step = False  # plain mj_step, as WalkerSim steps
    layout: Layout = BIPED

    def _reload_from_data(self, data) -> None:
        super()._reload_from_data(data)
        self.body = Body(self.model.ptr, self.data.ptr, self.layout)

    def x_position(self) -> float:
        """Forward position of the torso origin (the hips), m."""
        return self.body.x_position()

    def torso_z(self) -> float:
        """Height of the torso origin (the hips) above the floor, m."""
        return self.body.torso_z()

    def joint_angles(self) -> np.ndarray:
        """``[right_hip, right_knee, left_hip, left_knee]``, rad."""
        return self.body.joint_angles()

    def foot_heights(self) -> np.ndarray:
        """Height of the bottom of each foot (right, left) over the floor, m."""
        return self.body.foot_heights()

    def state(self) -> int:
        """The joint angles read as a table state (:func:`mjwalker.lab.poses.discretise`)."""
        return sim.read_state(self.joint_angles(), 0.0, None, self.body.layout)

    def fallen(self) -> bool:
        """Whether the body is down: the torso low or touching the floor."""
        return self.body.is_down()

    def rest_in(self, state: int) -> None:
        """Put the body into ``state`` and let it settle on the floor, at x = 0 and time 0."""
        self.body.rest_in(state)


@functools.cache
def physics_of(plan: Layout) -> type[Physics]:
    """The :class:`Physics` of the body ``plan`` defines."""
    return type(f"{plan.name.title()}Physics", (Physics,), {"layout": plan})


def _action(action: object) -> int:
    """An action from a Python or NumPy integer or a 0-d integer array (a DiscreteArray value)."""
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action.item()
    return validate.action(action)


class Walk(base.Task, SettingsView):
    """Walk forward by the abstract robot's actions.

    - Action: ``DiscreteArray(4)``: 0 right up/down, 1 right back/forward, 2 left up/down,
      3 left back/forward (as in :mod:`mjwalker.lab.table`).
    - Observation: ``state`` (int32, the table state of the joint angles), ``x_position`` (m),
      ``torso_z`` (m, the torso origin's height) and ``joint_angles`` (4 floats, rad).
    - Reward: :func:`mjwalker.physics.rules.reward_terms` as the settings weigh them, by default the
      torso's forward displacement during the action (m), minus ``fall_penalty`` when the
      action takes the body from standing to down; ``energy_cost_weight`` and
      ``flight_cost_weight`` charge for the action's actuator work and time in the air.
    - Termination (discount 0): the body falls, when ``terminate_on_fall``.
    - Start: the body at rest at x = 0 in ``start_state`` (0..15, or "random": a standing state
      drawn with the task's ``random``).
    - Settings: ``settings`` (a :class:`mjwalker.lab.settings.SimSettings`) and any keyword argument
      named after one of its fields, as ``WalkerSim`` takes them. The task itself uses
      ``action_time``, the reward's weights, ``slide`` and ``joint_noise``; the physics
      variations (timestep, friction, masses, kp, slope) change the model, which :func:`load`
      does.

    Each step is :func:`mjwalker.physics.action.take_action`, as in ``WalkerSim``; ``last`` is its
    :class:`mjwalker.physics.action.Transition`, with the action's physics figures (``energy``,
    ``flight``, ``peak_accel``, ``slip``) and the reward's terms (``reward_forward``, ...).
    """

    def __init__(
        self,
        start_state: int | str = 0,
        *,
        terminate_on_fall: bool = True,
        random: int | np.random.RandomState | None = None,
        settings: SimSettings | None = None,
        **changes: object,
    ):
        super().__init__(random=random)
        self.start_state = sim.check_start(start_state)
        self.settings = SimSettings.of(settings, **changes)
        self.terminate_on_fall = bool(terminate_on_fall)
        self._state = 0  # the state last read, with the sensor noise of ``joint_noise``
        self._native = NativeStepper()
        self.last: Transition | None = None

    def initialize_episode(self, physics: Physics) -> None:
        self._state = sim.pick_start(self.start_state, self.random)
        physics.rest_in(self._state)
        self.last = None
        super().initialize_episode(physics)

    def before_step(self, action: object, physics: Physics) -> None:
        """Do the whole action: ease the moving leg's targets in, hold them, read the state.
        Raises PhysicsError on a physics fault, as WalkerSim checks it."""
        self.last = take_action(
            physics.body,
            self._state,
            _action(action),
            self.steps(physics),
            physics.step,
            read_state=self._read_state,
            settings=self.settings,
            check=lambda: _check(physics),
            native=lambda controls, log: self._native(
                physics.model.ptr, physics.data.ptr, controls, log
            ),
        )
        self._state = self.last.next_state

    def _read_state(self, joint_angles: np.ndarray) -> int:
        plan = registry.get(self.settings.body)
        return sim.read_state(joint_angles, self.settings.joint_noise, self.random, plan)

    def steps(self, physics: Physics) -> ActionSteps:
        """The physics steps of an action, as WalkerSim takes them."""
        return action_steps(self.action_time, physics.timestep())

    def action_spec(self, physics: Physics) -> specs.DiscreteArray:
        return specs.DiscreteArray(table.N_ACTIONS, name="action")

    def observation_spec(self, physics: Physics) -> collections.OrderedDict:
        return collections.OrderedDict(
            state=specs.BoundedArray((), np.int32, 0, table.N_STATES - 1, name="state"),
            x_position=specs.Array((), np.float64, name="x_position"),
            torso_z=specs.Array((), np.float64, name="torso_z"),
            joint_angles=specs.Array(
                (len(physics.body.layout.joints),), np.float64, name="joint_angles"
            ),
        )

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        return collections.OrderedDict(
            state=np.array(self._state, dtype=np.int32),
            x_position=np.array(physics.x_position()),
            torso_z=np.array(physics.torso_z()),
            joint_angles=physics.joint_angles(),
        )

    def get_reward(self, physics: Physics) -> float:
        return self.last.reward

    def get_termination(self, physics: Physics) -> float | None:
        return 0.0 if self.terminate_on_fall and self.last.fell else None


def _check(physics: Physics) -> None:
    fault = physics_fault(physics.body)
    if fault:
        raise PhysicsError(fault)


class WalkEnvironment(control.Environment):
    """A ``control.Environment`` of a physics and a task whose ``before_step`` does a whole action.

    ``step()`` calls the task's ``before_step``, ``after_step``, ``get_reward``,
    ``get_observation`` and ``get_termination``; an episode ends on termination (discount 0)
    or after ``time_limit`` steps (discount 1), and the step after its last starts a new one.
    Being a ``control.Environment``, it is what dm_control's clients expect, e.g. shimmy's
    ``DmControlCompatibilityV0`` (Gymnasium's dm_control wrapper).
    """

    def __init__(self, physics: Physics, task: Walk, time_limit: int = DEFAULT_TIME_LIMIT):
        # control_timestep() is then one action's sim time; the task's before_step steps it.
        super().__init__(
            physics,
            task,
            n_sub_steps=task.steps(physics).total,
            legacy_step=False,
        )
        self.time_limit = validate.positive_int(time_limit, "time_limit")
        self._steps = 0

    def reset(self) -> dm_env.TimeStep:
        self._reset_next_step = False
        self._steps = 0
        with self._physics.reset_context():
            self._task.initialize_episode(self._physics)
        self._observation = self._task.get_observation(self._physics)
        return dm_env.restart(self._observation)

    def step(self, action: object) -> dm_env.TimeStep:
        if self._reset_next_step:
            return self.reset()
        try:
            self._task.before_step(action, self._physics)
        except (PhysicsError, control.PhysicsError):  # dm_control checks MuJoCo's warnings too
            self._reset_next_step = True  # end the episode on its last good observation
            return dm_env.termination(0.0, self._observation)
        self._task.after_step(self._physics)
        reward = self._task.get_reward(self._physics)
        observation = self._observation = self._task.get_observation(self._physics)
        self._steps += 1
        if self._task.get_termination(self._physics) is not None:
            timestep = dm_env.termination(reward, observation)
        elif self._steps >= self.time_limit:
            timestep = dm_env.truncation(reward, observation)
        else:
            timestep = dm_env.transition(reward, observation)
        self._reset_next_step = timestep.last()
        return timestep


def load(
    seed: int | None = None, time_limit: int = DEFAULT_TIME_LIMIT, **task_kwargs
) -> WalkEnvironment:
    """The walk environment: ``Walk(**task_kwargs)`` seeded with ``seed``, ``time_limit``
    actions per episode. ``task_kwargs`` take the :class:`mjwalker.lab.settings.SimSettings` fields
    too."""
    task = Walk(random=validate.seed(seed), **task_kwargs)
    # The model WalkerSim loads, with the same physics variations, so both sims step the same.
    plan = registry.get(task.settings.body)
    model = varied_model(load_model(body=plan), task.settings, plan)
    physics = physics_of(plan).from_model(wrapper.MjModel(model))
    return WalkEnvironment(physics, task, time_limit)
