"""``WarpBatch``: many bodies stepped together on MuJoCo Warp, with ``WalkerBatch``'s interface.

Each body is made as :class:`mjwalker.physics.batch.WalkerBatch` makes it (its settings and
physics variation, its seed, the state it rests in, all by the C engine), so body ``i`` is
``WalkerSim(**settings, **variations[i], seed=seeds[i])``; only the actions step on Warp. An
action's controls are the C engine's, built by the one action definition
(:func:`mjwalker.physics.action.move_controls`), one row per physics step; every physics step's
sensors are logged as ``WalkerSim`` logs them, and each body's transition is read, measured and
described by the same functions (:meth:`mjwalker.physics.measure.Body.reading`,
:func:`mjwalker.physics.measure.action_physics`, :func:`mjwalker.physics.action.describe`). Its
reading noise is drawn from the body's own generator, as ``WalkerSim`` draws it.

Warp computes in float32, the C engine in float64: a body on Warp follows the C engine's within
the tolerances docs/warp.md states (and tests/test_warp.py holds), not bit for bit.

The bodies' variations go in MuJoCo Warp's per-world model fields (one model, one world a body);
bodies whose actions take different numbers of physics steps (a varied ``timestep`` or
``action_time``) are stepped as separate groups of worlds.
"""

from __future__ import annotations

import importlib.util
import time
from typing import Any

import mujoco
import numpy as np

from mjwalker.core import validate
from mjwalker.core.closing import Closing
from mjwalker.core.errors import InvalidArgumentError, MjwalkerError, PhysicsError
from mjwalker.physics.action import describe, move_controls, slide_of
from mjwalker.physics.batch import MAX_BODIES, BatchTransitions, WalkerBatch
from mjwalker.physics.measure import Body, Reading, action_physics, physics_fault
from mjwalker.physics.sim import WalkerSim

INSTALL = 'the Warp engine needs MuJoCo Warp: pip install "mjwalker[gpu]"'


def available() -> bool:
    """Whether MuJoCo Warp (and Warp) are installed."""
    return all(importlib.util.find_spec(name) is not None for name in ("mujoco_warp", "warp"))


def _engine():
    """:mod:`mjwalker.warp.engine`, or the one line saying how to install what it needs."""
    if not available():
        raise InvalidArgumentError(INSTALL)
    from mjwalker.warp import engine

    return engine


class _Contacts:
    def __init__(self) -> None:
        self.geom = np.zeros((0, 2), dtype=np.int32)


class _Warnings:
    number = np.zeros(mujoco.mjtWarning.mjNWARNING.value, dtype=np.int32)


class _Seen:
    """A body's state as read back from its world, looking like the MjData that
    :class:`mjwalker.physics.measure.Body` reads (qpos, contacts, warnings): so that a
    body on Warp is read by the same code as on the C engine."""

    def __init__(self) -> None:
        self.qpos = np.zeros(0)
        self.ncon = 0
        self.contact = _Contacts()
        self.warning = _Warnings()

    def show(self, qpos: np.ndarray, contacts: np.ndarray) -> None:
        self.qpos, self.ncon, self.contact.geom = qpos, len(contacts), contacts


def _along_the_floor(model: mujoco.MjModel, body: Body) -> list[int]:
    """The qpos of the root's position along the floor (x, and y of a free body) where the
    physics does not depend on it: a joint without stiffness or limits."""
    found = []
    for address in (body.rootx, body.rooty if body.layout.free else None):
        if address is None:
            continue
        joint = int(np.flatnonzero(model.jnt_qposadr <= address)[-1])  # the joint holding it
        free = model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE
        if free or (model.jnt_stiffness[joint] == 0 and not model.jnt_limited[joint]):
            found.append(int(address))
    return found


class _Group:
    """The bodies whose actions take the same physics steps, in worlds of their own."""

    def __init__(self, engine, bodies: list[int], sims: list[WalkerSim], device, sizes) -> None:
        self.bodies = np.array(bodies)
        first = sims[bodies[0]]
        self.steps = first.steps
        rest = mujoco.MjData(first.model)
        mujoco.mj_forward(first.model, rest)
        # reads a world as Body reads a data; a model of the group's timestep for action_physics
        self.reader = Body(first.model, rest, first.layout)
        self.worlds = engine.Worlds(
            [sims[i].model for i in bodies],
            rest,
            self.steps.total,
            device,
            *sizes,
            recentre=_along_the_floor(first.model, self.reader),
        )
        self.seen = _Seen()
        self.reader.data = self.seen


class WarpBatch(Closing):
    """``n`` walker bodies stepped together on MuJoCo Warp: ``reset(states)`` and ``go(actions)
    -> (states, rewards)``, with ``last`` as :class:`~mjwalker.physics.batch.BatchTransitions`,
    as :class:`~mjwalker.physics.batch.WalkerBatch` (and within docs/warp.md's tolerances of it).

    Args:
        n: how many bodies (one Warp world each).
        device: the Warp device: ``"cuda"`` (a GPU), ``"cpu"`` (Warp's CPU device: for checks,
            it is slower than the C engine), or None for Warp's default (a GPU if there is one).
        nconmax, njmax: MuJoCo Warp's contacts and constraint rows a world (default: its
            guess from the model); an action that overflows them is a ``PhysicsError``.
        bodies: ``WalkerBatch``'s arguments (``seed``, ``seeds``, ``variations``, ``state``,
            ``model_path``, the settings), which make the bodies; its ``nthread``: the threads
            of the C engine that makes them and their rest states.

    Needs ``pip install "mjwalker[gpu]"``; without it, making one says so in one line.
    """

    def __init__(
        self,
        n: int,
        *,
        device: str | None = None,
        nconmax: int | None = None,
        njmax: int | None = None,
        **bodies: Any,
    ):
        engine = _engine()
        self.n = validate.integer(n, "n", 1, MAX_BODIES)
        self.device = engine.device_of(device)
        # The bodies as the C engine makes them: settings, models, seeds and rest states.
        self._c = WalkerBatch(self.n, **bodies)
        self.seeds = self._c.seeds
        self.sims = self._c.sims  # each body's settings, steps and generator (its physics: here)
        self.n_states, self.n_actions = self.sims[0].n_states, self.sims[0].n_actions
        by_steps: dict = {}
        for i, walker in enumerate(self.sims):
            key = (walker.steps, walker.model.opt.timestep)
            by_steps.setdefault(key, []).append(i)
        sizes = (nconmax, njmax)
        self._groups = [
            _Group(engine, bodies, self.sims, self.device, sizes) for bodies in by_steps.values()
        ]
        self._where = np.empty((self.n, 2), dtype=int)  # each body's group and world
        for g, group in enumerate(self._groups):
            self._where[group.bodies, 0] = g
            self._where[group.bodies, 1] = np.arange(len(group.bodies))
        nu = self.sims[0].model.nu
        self._ctrl = np.zeros((self.n, nu))  # each body's commanded targets
        self._before: list[Reading | None] = [None] * self.n
        self._states = np.zeros(self.n, dtype=int)
        self._fault = [""] * self.n
        self._controls: dict = {}  # an action's controls, by all they depend on
        self.last: BatchTransitions | None = None
        # each body's last action as WalkerSim.last holds it (with what BatchTransitions leaves
        # out: the tripods' split, the free body's pose)
        self.transitions: list = []
        self.physics_seconds = 0.0  # wall time spent stepping the worlds (and reading them)

    def close(self) -> None:
        self._c.close()

    @property
    def states(self) -> np.ndarray:
        """The state each body last read."""
        return self._states.copy()

    @property
    def readings(self) -> list[Reading | None]:
        """Each body's reading that its next action starts from (after ``reset``: the C
        engine's, at rest)."""
        return list(self._before)

    @property
    def physics_steps(self) -> int:
        """Physics steps of one action of every body."""
        return sum(group.steps.total * len(group.bodies) for group in self._groups)

    def reset(self, states: object = None) -> np.ndarray:
        """Put every body into its state (``None``: its start state; one state or "random" for
        all, or one per body), at rest at x = 0; returns the states."""

        def rest(i: int, walker: WalkerSim) -> tuple:
            state = walker.reset(starts[i])  # the C engine's rest state (and "random"'s draw)
            data = walker.data  # lent by the thread, read only
            kept = (data.qpos, data.qvel, data.act, data.ctrl, data.qacc_warmstart)
            return state, walker.body.reading(), [a.copy() for a in kept], data.time

        starts = _per_body(states, self.n, "states")
        rested = self._c.lent_each(rest)
        for i, (state, reading, _, _) in enumerate(rested):
            self._states[i], self._before[i], self._fault[i] = state, reading, ""
            self._ctrl[i] = rested[i][2][3]
        engine = _engine()
        for group in self._groups:
            parts = [rested[i][2] for i in group.bodies]
            group.worlds.put(
                engine.WorldState(
                    *(np.stack([part[k] for part in parts]) for k in range(5)),
                    time=np.array([rested[i][3] for i in group.bodies]),
                )
            )
        self.last, self.transitions = None, []
        return self._states.copy()

    def go(self, actions: object) -> tuple[np.ndarray, np.ndarray]:
        """Take one action on every body (``actions``: one per body); returns the states read
        and the rewards. An error names the first body that failed; the others have acted."""
        actions = _per_body(actions, self.n, "actions", single=False)
        checked = [_action(a, self.n_actions, i) for i, a in enumerate(actions)]
        for i, fault in enumerate(self._fault):
            if fault:
                raise PhysicsError(
                    f"body {i}: the last action failed ({fault}): reset() the batch first"
                )
        if any(reading is None for reading in self._before):
            self.reset()
        moved: list = [None] * self.n
        errors: list[str] = []
        engine = _engine()
        for group in self._groups:
            controls = np.stack([self._action_controls(i, checked[i], group) for i in group.bodies])
            started = time.perf_counter()
            stepped = group.worlds.act(controls)
            self.physics_seconds += time.perf_counter() - started
            for world, i in enumerate(group.bodies):
                self._ctrl[i] = controls[world, -1]
                moved[i] = self._described(i, checked[i], group, world, stepped, engine, errors)
        if errors:
            raise PhysicsError(errors[0])
        self.last, self.transitions = BatchTransitions.of(moved), moved
        return self.last.next_state.copy(), self.last.reward.copy()

    def _action_controls(self, i: int, action: int, group: _Group) -> np.ndarray:
        """Body ``i``'s controls for ``action``, one row a physics step, by the one action
        definition (as ``WalkerSim.go`` sets them), made once for each state, action, slide
        and the targets it starts from."""
        walker, state = self.sims[i], int(self._states[i])
        ctrl = self._ctrl[i]
        key = (state, action, walker.settings.slide, group.steps, ctrl.tobytes())
        rows = self._controls.get(key)
        if rows is None:
            plan = walker.layout
            leg, start_pose, end_pose = plan.leg_moves[state][action]
            slide = slide_of(state, action, walker.settings.slide, plan.moves)
            rows = move_controls(group.reader, leg, start_pose, end_pose, group.steps, ctrl, slide)
            if len(self._controls) < 100_000:
                self._controls[key] = rows
        return rows

    def _described(self, i, action, group, world, stepped, engine, errors):
        """Body ``i``'s transition, read from its world as ``take_action`` reads a data."""
        walker, reader = self.sims[i], group.reader
        group.seen.show(stepped.qpos[world], stepped.contacts[world])
        fault = physics_fault(reader)
        if not fault and stepped.overflow[world]:
            fault = (
                f"MuJoCo Warp overflowed {engine.overflow_text(int(stepped.overflow[world]))}: "
                "give the batch a larger nconmax or njmax"
            )
        if fault:
            self._fault[i] = fault
            errors.append(f"body {i}: {fault}: reset() the batch")
            return None
        after = reader.reading()
        next_state = walker.read_state(after.joint_angles)
        physics = action_physics(reader, stepped.log[world].astype(np.float64))
        before, state = self._before[i], int(self._states[i])
        moved = describe(
            state, action, before, after, next_state, physics, walker.settings, walker.layout.trans
        )
        self._before[i], self._states[i] = after, next_state
        return moved


def _per_body(values: object, n: int, name: str, single: bool = True) -> list:
    """One value a body: ``values`` given once for all (``single``) or one per body."""
    if single and (values is None or isinstance(values, int | str | np.integer)):
        return [values] * n
    values = list(np.asarray(values, dtype=object).ravel()) if values is not None else []
    if len(values) != n:
        raise InvalidArgumentError(
            f"{name} has {len(values)} entries for {n} bodies: give one per body"
        )
    return values


def _action(value: object, n_actions: int, i: int) -> int:
    try:
        return validate.action(value, n_actions)
    except MjwalkerError as error:
        raise type(error)(f"body {i}: {error}") from None
