"""The MuJoCo body with the lab's interface: ``WalkerSim``, its sensor model and start states.

``WalkerSim`` holds a :class:`mjwalker.physics.measure.Body` and acts on it with
:func:`mjwalker.physics.action.take_action`; its settings are a
:class:`mjwalker.lab.settings.SimSettings`. The sensor model (:func:`read_state`) reads
the joint angles, with Gaussian reading noise when ``joint_noise`` is set, as a table state
(:meth:`mjwalker.bodies.layout.Layout.discretise`).
"""

from __future__ import annotations

import contextlib
import copy
import threading
from collections.abc import Callable, Iterator
from dataclasses import asdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjwalker.bodies import registry
from mjwalker.bodies.biped import BIPED
from mjwalker.bodies.layout import Layout
from mjwalker.core import validate
from mjwalker.core.errors import ConcurrentUseError, PhysicsError
from mjwalker.lab import table
from mjwalker.lab.settings import SettingsView, SimSettings
from mjwalker.physics.action import (
    ActionSteps,
    NativeStepper,
    Transition,
    action_steps,
    take_action,
)
from mjwalker.physics.measure import Body, physics_fault
from mjwalker.physics.model import gravity, load_model, set_physics

SAVED_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def check_start(spec: object, n_legs: int = 2) -> int | str:
    """A start state: 0..15 (of ``n_legs`` table legs), or "random" (a standing state drawn when
    the episode starts)."""
    if isinstance(spec, str) and spec == "random":
        return spec
    return validate.state(spec, table.n_states(n_legs))


def standing_states(n_legs: int = 2) -> list[int]:
    """The states with a table leg on the floor."""
    if n_legs == 2:
        return table.STANDING_STATES
    return [s for s in range(table.n_states(n_legs)) if not table.all_up(s, n_legs)]


def pick_start(
    spec: object, rng: np.random.Generator | np.random.RandomState, n_legs: int = 2
) -> int:
    """``spec`` as a state, or a standing state drawn with ``rng`` when ``spec`` is "random"."""
    spec = check_start(spec, n_legs)
    return int(rng.choice(standing_states(n_legs))) if spec == "random" else spec


def read_state(
    joint_angles: np.ndarray,
    noise: float,
    rng: np.random.Generator | np.random.RandomState,
    plan: Layout = BIPED,
) -> int:
    """The state read from joint angles after Gaussian reading noise of std ``noise`` (rad),
    drawn with ``rng``: the sensor model of both sims. A body whose table legs are groups of
    legs (the hexapod's tripods) reads each group as one pose (:meth:`Layout.discretise`)."""
    if noise:
        joint_angles = joint_angles + rng.normal(0.0, noise, np.shape(joint_angles))
    return plan.discretise(joint_angles)


class WalkerSim(SettingsView):
    """The MuJoCo biped with the lab's interface: ``state`` and ``go(a) -> (state, reward)``.

    ``reward`` is the forward torso displacement in metres, minus ``fall_penalty`` when the action
    takes the body from standing to down. ``last`` is the last
    :class:`mjwalker.physics.action.Transition`
    (``None`` after a reset). Same inputs give bit-identical results.

    Args:
        state: start state (0..15) that ``reset()`` returns to by default.
        model_path: an MJCF scene to load instead of the packaged one of ``body``
            (``models/scene.xml``, ``models/hexapod_scene.xml``).
        seed: seeds ``np_random``, which draws the joint-reading noise and ``"random"`` start
            states (default: fresh entropy).
        settings: a :class:`SimSettings` (default: the defaults), changed by any keyword argument
            named after one of its fields: ``action_time`` (sim seconds per action, default 0.8),
            ``fall_penalty`` (reward subtracted for a fall, default 1.0), and the physics
            variations ``timestep`` (s) and ``friction`` (feet and floor; None: the model's),
            ``torso_mass_scale``, ``leg_mass_scale``, ``kp_scale`` (factors, default 1),
            ``slope`` (degrees, + uphill, as tilted gravity) and ``joint_noise`` (std in rad of
            Gaussian noise added to the joint reading before discretisation, drawn from
            ``np_random``); and ``body``: a name of :func:`mjwalker.bodies.registry.names`
            ("biped", the default, on its planar rail; "hexapod", a free body, its tripods the
            table's two legs; "hexapod_legs", each leg its own table leg: 4096 states, 12
            actions; every pose map in the models folder), or a pose map file (docs/bodies.md:
            Your own body).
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
        body = SimSettings.of(settings, **changes).body
        self.model_path = model_path  # None: the packaged scene
        self._in_use = threading.Lock()
        self._load(body)
        self.start_state = validate.state(state, self.n_states)
        self._observer: Callable[[], None] | None = None
        self._native = NativeStepper()
        self.np_random = np.random.default_rng(validate.seed(seed))
        self.configure(settings, **changes)

    def _load(self, body: str) -> None:
        """Load ``body``'s model (or ``model_path``, holding that body)."""
        self.layout = registry.get(body)
        self.n_states, self.n_actions = self.layout.n_states, self.layout.n_actions
        self.model = load_model(self.model_path, body=body)
        self._nominal = copy.copy(self.model)
        self._shares_model = False  # a twin's model may be its family's (see twin)
        self._data: mujoco.MjData | None = mujoco.MjData(self.model)
        self._recipe: tuple[str, Any] | None = None  # how to rebuild a parked data
        self._owns_data = True
        self.body = Body(self.model, self._data, self.layout)

    def configure(self, settings: SimSettings | None = None, **changes: Any) -> None:
        """Change the settings (``settings``, then any field given by keyword; unchanged fields
        keep their current values) and reset the sim into its start state. A new ``body`` loads
        its model and starts it in state 0 if the start state is not one of its states."""
        settings = SimSettings.of(settings or getattr(self, "settings", None), **changes)
        if registry.get(settings.body) != self.layout:  # equal also in a pickled sim
            with self._using():
                self._load(settings.body)
            if self.start_state >= self.n_states:
                self.start_state = 0
        steps = action_steps(settings.action_time, settings.timestep or self._nominal.opt.timestep)
        with self._using():
            if self._shares_model:  # never change the family's: a model of its own from now on
                self.model = self.body.model = copy.copy(self._nominal)
                self._shares_model = False
            set_physics(self.model, settings, self._nominal, self.layout)
            self._settle(settings, steps, {})

    def _settle(
        self, settings: SimSettings, steps: ActionSteps, rested: dict[int, np.ndarray]
    ) -> None:
        """Take ``settings``, with the rest states already made for them, and reset."""
        self.settings, self.steps = settings, steps
        self._rested = rested
        self._reset(None, None)

    def twin(
        self,
        seed: int | None,
        settings: SimSettings,
        nominal: mujoco.MjModel | None = None,
        scratch: mujoco.MjData | None = None,
        family: dict[SimSettings, tuple[mujoco.MjModel, dict]] | None = None,
    ) -> WalkerSim:
        """A WalkerSim on this one's loaded model, or on ``nominal`` (the same scene, e.g.
        without textures), shared read only, with physics and data of its own: bit-identical to
        ``WalkerSim(self.start_state, settings=settings, seed=seed)``, without loading again.

        Given ``scratch`` (a data of the same scene), the twin is made in it and parked (see
        :meth:`lent`): it holds no MjData until one is lent to it or ``data`` is read. Given
        ``family`` (a dict shared by twins of one ``nominal``), twins of the same settings share
        one model and its rest states, read only, until one is configured again."""
        twin = copy.copy(self)
        twin._nominal = self._nominal if nominal is None else nominal
        kin = None if family is None else family.get(settings)
        twin.model = copy.copy(twin._nominal) if kin is None else kin[0]
        twin._shares_model = family is not None
        twin._data = mujoco.MjData(twin.model) if scratch is None else scratch
        twin._recipe, twin._owns_data = None, scratch is None
        twin.body = Body(twin.model, twin._data, twin.layout)
        twin._in_use, twin._native = threading.Lock(), NativeStepper()
        twin._observer = None
        twin.np_random = np.random.default_rng(validate.seed(seed))
        steps = action_steps(settings.action_time, settings.timestep or twin._nominal.opt.timestep)
        if kin is None:
            set_physics(twin.model, settings, twin._nominal, twin.layout)
        twin._settle(settings, steps, {} if kin is None else kin[1])
        if family is not None and kin is None:
            family[settings] = (twin.model, twin._rested)
        if scratch is not None:
            twin._park()
        return twin

    # -- data: its own, or lent ------------------------------------------------------------------

    @property
    def data(self) -> mujoco.MjData:
        """The MjData of the body. A parked body (see :meth:`lent`) gets one of its own here,
        rebuilt exactly as it was."""
        if self._data is None:
            own = mujoco.MjData(self.model)
            self._rebuild(own)
            self._owns_data = True
        return self._data

    @property
    def parked(self) -> bool:
        """Whether the sim holds no MjData now (see :meth:`lent`)."""
        return self._data is None

    @contextlib.contextmanager
    def lent(self, scratch: mujoco.MjData) -> Iterator[WalkerSim]:
        """The sim acting in ``scratch`` (a data of the same scene, e.g. one per thread of a
        WalkerBatch) for the body of ``with``, then parked: a parked sim keeps no MjData, only
        what rebuilds its data bit for bit (the state it rested in, or the state before the
        last physics step of a natively stepped action, which is stepped again), so that many
        bodies share a few datas. Only ``reset``, ``configure`` and ``go`` may act on it
        meanwhile; a sim with a data of its own (or one stepped some other way) keeps it."""
        if self._data is None:
            self._rebuild(scratch)
        try:
            yield self
        finally:
            self._park()

    def _park(self) -> None:
        if self._owns_data:
            return
        if self._recipe is None:  # stepped in Python: keep a copy, it cannot be rebuilt
            own = mujoco.MjData(self.model)
            mujoco.mj_copyData(own, self.model, self._data)
            self._attach(own)
            self._owns_data = True
            return
        self._attach(None)

    def _attach(self, data: mujoco.MjData | None) -> None:
        self._data = self.body.data = data

    def _rebuild(self, data: mujoco.MjData) -> None:
        """``data`` made as this sim's was when it was parked."""
        self._attach(data)
        kind, saved = self._recipe
        mujoco.mj_resetData(self.model, data)
        mujoco.mj_setState(self.model, data, saved, SAVED_STATE)
        if kind == "rested":
            mujoco.mj_forward(self.model, data)
        else:  # the state before the action's last step: step it again
            mujoco.mj_step(self.model, data)

    @property
    def n_substeps(self) -> int:
        """Physics steps per action."""
        return self.steps.total

    @property
    def action_time(self) -> float:
        """Sim seconds per action as stepped: ``settings.action_time`` rounded to whole steps."""
        return self.steps.total * self.model.opt.timestep

    @property
    def weight(self) -> float:
        """The body's mass times gravity, N (for the cost of transport)."""
        return float(self.model.body_mass.sum()) * gravity(self.model)

    @property
    def info(self) -> dict:
        """The last transition as a dict (``{}`` after a reset)."""
        return {} if self.last is None else asdict(self.last)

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
        start = self.start_state if state is None else state
        state = pick_start(start, self.np_random, self.layout.n_legs)
        if state not in self._rested:
            self._rested[state] = self._rest_in(state)
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, self._rested[state], SAVED_STATE)
        mujoco.mj_forward(self.model, self.data)
        self._recipe = ("rested", self._rested[state])
        self._state = state
        self._fault = ""
        self.last: Transition | None = None
        return state

    def _rest_in(self, state: int) -> np.ndarray:
        mujoco.mj_resetData(self.model, self.data)
        self.body.rest_in(state)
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
        a = validate.action(a, self.n_actions)
        with self._using():
            return self._go(a)

    def _go(self, a: int) -> tuple[int, float]:
        if self._fault:
            raise PhysicsError(f"the last action failed ({self._fault}): reset() the sim first")
        self._recipe = None  # until the action is stepped natively
        moved = take_action(
            self.body,
            self._state,
            a,
            self.steps,
            self._advance,
            read_state=self.read_state,
            settings=self.settings,
            check=self._check_physics,
            native=self._step_natively if self._observer is None else None,
        )
        self.last, self._state = moved, moved.next_state
        return moved.next_state, moved.reward

    def read_state(self, joint_angles: np.ndarray) -> int:
        """The state the sim reads from joint angles (:func:`read_state`, noise from
        ``np_random``)."""
        return read_state(joint_angles, self.settings.joint_noise, self.np_random, self.layout)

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

    def _step_natively(self, controls: np.ndarray, log: np.ndarray) -> bool:
        """The action but its last step in one ``mujoco.rollout`` call (nothing watches between
        steps), then the last step, from a state kept to rebuild the data (:meth:`lent`); each
        step's sensors into the rows of ``log``."""
        model, data = self.model, self.data
        if not self._native(model, data, controls[:-1], log[:-1]):
            return False
        data.ctrl[:] = controls[-1]
        before_last = np.empty(mujoco.mj_stateSize(model, SAVED_STATE))
        mujoco.mj_getState(model, data, before_last, SAVED_STATE)
        mujoco.mj_step(model, data)
        log[-1] = data.sensordata
        self._recipe = ("stepped", before_last)
        return True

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
