"""Many bodies stepped together: ``WalkerBatch``.

Each body is a :class:`mjwalker.physics.sim.WalkerSim` of its own (its physics variation, its seed,
its MjModel and MjData), so body ``i`` is bit-identical to ``WalkerSim(**settings, **variations[i],
seed=batch.seeds[i])`` given the same actions. ``go`` steps every body's action natively (one
``mujoco.rollout`` call per body, see :class:`mjwalker.physics.action.NativeStepper`) on a pool of
``nthread`` threads: MuJoCo releases Python's lock while it steps, so the bodies run in
parallel, and each is described by :func:`mjwalker.physics.action.describe` as ``WalkerSim.go``
describes it. The thread count never changes a result: each body is stepped by one thread at a time.

A body keeps no MjData between ``reset`` and ``go`` calls (an MjData is about 0.45 MB whatever
the model): each thread lends one to the body it steps
(:meth:`mjwalker.physics.sim.WalkerSim.lent`),
which rebuilds the body's data bit for bit from what it kept. Reading a body's ``data``, or
``each``, gives the body a data of its own from then on. Bodies of the same settings share one
MjModel and its rest states, read only (``configure`` gives a body a model of its own).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

import mujoco
import numpy as np

from mjwalker.core import validate
from mjwalker.core.closing import Closing
from mjwalker.core.errors import InvalidArgumentError, MjwalkerError
from mjwalker.lab.settings import SimSettings
from mjwalker.physics.action import Transition
from mjwalker.physics.model import load_model
from mjwalker.physics.sim import WalkerSim

T = TypeVar("T")
MAX_BODIES = 100_000
MAX_THREADS = 256


@dataclass(frozen=True)
class BatchTransitions:
    """The last action of every body, as arrays of length ``n`` (``WalkerBatch.last``)."""

    dx: np.ndarray  # m, forward torso displacement
    fell: np.ndarray  # bool: went from standing to down during the action
    fallen: np.ndarray  # bool: down after it
    x_position: np.ndarray  # m, after the action
    torso_z: np.ndarray  # m, after the action
    next_state: np.ndarray  # the state read after the action
    expected: np.ndarray  # the table's next state
    reward: np.ndarray
    energy: np.ndarray  # J, positive actuator work (mjwalker.physics.measure.ActionPhysics)
    flight: np.ndarray  # fraction of the action's physics steps in the air
    peak_accel: np.ndarray  # m/s^2
    slip: np.ndarray  # (n, 2) m, right and left foot
    reward_forward: np.ndarray  # the reward's terms (mjwalker.physics.rules.RewardTerms)
    reward_fall: np.ndarray
    reward_energy: np.ndarray
    reward_flight: np.ndarray

    @classmethod
    def of(cls, transitions: Sequence[Transition]) -> BatchTransitions:
        return cls(
            **{
                item.name: np.array([getattr(moved, item.name) for moved in transitions])
                for item in fields(cls)
            }
        )


def body_seeds(seed: int | None, n: int) -> list[int]:
    """``n`` independent seeds drawn from ``seed`` (fresh entropy when ``None``)."""
    return np.random.SeedSequence(validate.seed(seed)).generate_state(n).tolist()


class WalkerBatch(Closing):
    """``n`` walker bodies stepped together: ``reset(states)`` and ``go(actions) -> (states,
    rewards)``, with ``last`` as :class:`BatchTransitions`.

    Args:
        n: how many bodies.
        nthread: threads stepping them (default: the machine's cores); results do not depend
            on it.
        seed: draws each body's seed (``seeds``), which seeds its joint-reading noise and
            ``"random"`` start states.
        seeds: each body's seed instead (e.g. one run per seed, as ``WalkerSim(seed=s)``).
        variations: one dict of :class:`~mjwalker.lab.settings.SimSettings` fields per body (e.g.
            from :func:`mjwalker.lab.settings.draw_variation`), over ``settings``.
        state, model_path, settings: as for ``WalkerSim``, shared by all bodies.
    """

    def __init__(
        self,
        n: int,
        *,
        nthread: int | None = None,
        seed: int | None = None,
        seeds: Sequence[int] | None = None,
        variations: Sequence[Mapping[str, Any]] | None = None,
        state: int = 0,
        model_path: str | Path | None = None,
        **settings: Any,
    ):
        self.n = validate.integer(n, "n", 1, MAX_BODIES)
        self.nthread = validate.integer(
            os.cpu_count() or 1 if nthread is None else nthread, "nthread", 1, MAX_THREADS
        )
        variations = [{}] * self.n if variations is None else list(variations)
        if len(variations) != self.n:
            raise InvalidArgumentError(
                f"variations has {len(variations)} entries for {self.n} bodies: give one per body"
            )
        if seeds is not None and seed is not None:
            raise InvalidArgumentError("give seed (drawing every body's) or seeds, not both")
        if seeds is not None and len(seeds) != self.n:
            raise InvalidArgumentError(
                f"seeds has {len(seeds)} entries for {self.n} bodies: give one per body"
            )
        self.seeds = body_seeds(seed, self.n) if seeds is None else list(seeds)
        first = WalkerSim(state, model_path=model_path, settings=SimSettings.of(None, **settings))
        # 25 kB a body, not 5 MB
        self._nominal = load_model(model_path, textures=False, body=first.layout)
        nominal = self._nominal
        self._scratch = threading.local()  # a data for each thread to lend
        self._family: dict = {}  # one model and its rest states for the bodies of each settings
        self.sims = [
            self._body(first, nominal, i, {**settings, **dict(variation)})
            for i, variation in enumerate(variations)
        ]
        self._pool = ThreadPoolExecutor(self.nthread) if self.nthread > 1 else None
        self.last: BatchTransitions | None = None

    def _body(
        self, first: WalkerSim, nominal: mujoco.MjModel, i: int, changes: dict[str, Any]
    ) -> WalkerSim:
        """Body ``i``: ``first``'s twin on ``nominal``, as ``WalkerSim(**changes,
        seed=seeds[i])``."""
        try:
            return first.twin(
                self.seeds[i],
                SimSettings.of(None, **changes),
                nominal,
                self._scratch_data(),
                self._family,
            )
        except MjwalkerError as error:
            raise type(error)(f"body {i}: {error}") from None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()

    @property
    def states(self) -> np.ndarray:
        """The state each body last read."""
        return np.array([walker.state for walker in self.sims])

    def reset(self, states: object = None) -> np.ndarray:
        """Put every body into its state (``None``: its start state; one state or "random" for
        all, or one per body), at rest at x = 0; returns the states."""
        starts = self._per_body(states, "states")
        self.last = None
        return np.array(self._each(lambda i: self._lent(i, lambda sim: sim.reset(starts[i]))))

    def go(self, actions: object) -> tuple[np.ndarray, np.ndarray]:
        """Take one action on every body (``actions``: one per body); returns the states read
        and the rewards. An error names the first body that failed; the others have acted."""
        actions = self._per_body(actions, "actions", single=False)
        n_actions = self.sims[0].n_actions  # 4, or 12 for the hexapod one leg at a time
        checked = [
            self._checked(lambda a: validate.action(a, n_actions), a, i)
            for i, a in enumerate(actions)
        ]
        self._each(lambda i: self._lent(i, lambda sim: sim.go(checked[i])))
        self.last = BatchTransitions.of([walker.last for walker in self.sims])
        return self.last.next_state.copy(), self.last.reward.copy()

    def each(self, call: Callable[[int, WalkerSim], T]) -> list[T]:
        """``call(i, body)`` for every body, on the pool (one thread at a time on each body), for
        work that steps the bodies on their own (e.g. a check and a walk each)."""
        return self._each(lambda i: call(i, self.sims[i]))

    def lent_each(self, call: Callable[[int, WalkerSim], T]) -> list[T]:
        """``call(i, body)`` for every body, on the pool, each body in a data lent by its thread
        (:meth:`mjwalker.physics.sim.WalkerSim.lent`): ``call`` may only ``reset`` and ``go`` it."""
        return self._each(lambda i: self._lent(i, lambda sim: call(i, sim)))

    def _lent(self, i: int, call: Callable[[WalkerSim], T]) -> T:
        with self.sims[i].lent(self._scratch_data()) as walker:
            return call(walker)

    def _scratch_data(self) -> mujoco.MjData:
        """This thread's data to lend."""
        data = getattr(self._scratch, "data", None)
        if data is None:
            data = self._scratch.data = mujoco.MjData(self._nominal)
        return data

    def _per_body(self, values: object, name: str, single: bool = True) -> list:
        if single and (values is None or isinstance(values, int | str | np.integer)):
            return [values] * self.n
        values = list(np.asarray(values, dtype=object).ravel()) if values is not None else []
        if len(values) != self.n:
            raise InvalidArgumentError(
                f"{name} has {len(values)} entries for {self.n} bodies: give one per body"
            )
        return values

    @staticmethod
    def _checked(check: Callable[[object], T], value: object, i: int) -> T:
        try:
            return check(value)
        except MjwalkerError as error:
            raise type(error)(f"body {i}: {error}") from None

    def _each(self, call: Callable[[int], T]) -> list[T]:
        """``call(i)`` for every body, on the pool; every call completes, then the first error
        is raised, naming its body."""
        outcomes: list = [None] * self.n
        bodies = iter(range(self.n))  # shared: each worker takes the next body left

        def work() -> None:
            for i in bodies:
                outcomes[i] = _outcome(call, i)

        if self._pool is None:
            work()
        else:
            # One task per thread, not per body: a future per body wakes this thread (and
            # takes Python's lock) once per body, which costs the threads 3-5% of their time.
            workers = [self._pool.submit(work) for _ in range(self.nthread)]
            wait(workers)  # every body is done before anything is raised
            for worker in workers:
                worker.result()
        for i, (error, _) in enumerate(outcomes):
            if error is not None:
                raise type(error)(f"body {i}: {error}") from None
        return [result for _, result in outcomes]


def _outcome(call: Callable[[int], T], i: int) -> tuple[MjwalkerError | None, T | None]:
    try:
        return None, call(i)
    except MjwalkerError as error:
        return error, None
