"""Q-learning on many bodies acting at once: into one shared table (:func:`q_learning_batch`) or
into a table each (:func:`q_learning_each`), each reproducing :func:`mjwalker.lab.qlearning`'s
single-body run bit for bit."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mjwalker.core import validate
from mjwalker.core.keywords import keywords_of
from mjwalker.lab.qlearning import (
    _CHUNK,
    QLearningResult,
    SupportsBatchGo,
    _checked_outcome,
    _QHistory,
    _QRun,
    _random_streams,
    epsilon_greedy,
    q_learning,
    q_update,
)
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS


def q_learning_batch(
    bodies: SupportsBatchGo, steps: int = LAB_Q_SETTINGS.steps, **options: Any
) -> QLearningResult:
    """:func:`q_learning` with ``bodies.n`` bodies exploring into one Q table, for ``steps``
    transitions (rounded up to whole rounds of ``n``); ``options`` are :func:`q_learning`'s
    keyword arguments (``eta``, ``gamma``, ``seed``, ``on_progress``, ...), with its defaults.

    Each round, every body picks its action from the table as it stands (epsilon-greedy, as in
    :func:`q_learning`), all act at once (``bodies.go(actions) -> (states, rewards)``), and then
    their ``n`` transitions update the table one by one, in body order. Transition ``t`` (body
    ``t % n`` of round ``t // n``) draws the random numbers and the epsilon of :func:`q_learning`'s
    step ``t``, so one body learns exactly as :func:`q_learning` does, and ``n`` bodies
    reproduce their table from ``seed`` bit for bit. The result's history is in transition order:
    step ``t`` goes from ``states[t]`` to ``states[t + n]`` (the first ``n``: the bodies' start
    states). ``on_progress(k)`` is told after the round in which every ``progress_every``
    transitions end. Outcomes are checked as :func:`q_learning` checks them, naming the body.
    """
    keywords = keywords_of(q_learning, options, None, steps)  # None: the env, here bodies
    del keywords["env"], keywords["steps"]
    seed, on_progress, progress_every, stop_on_interrupt = (
        keywords.pop(key) for key in ("seed", "on_progress", "progress_every", "stop_on_interrupt")
    )
    name = type(bodies).__name__
    if not callable(getattr(bodies, "go", None)) or not hasattr(bodies, "states"):
        raise TypeError(f"q_learning_batch needs bodies.states and bodies.go(actions); {name}")
    n = validate.positive_int(bodies.n, "bodies.n")
    rounds = -(-validate.steps(steps) // n)
    run = _QRun.of(name, bodies, rounds * n, **keywords)
    progress_every = validate.positive_int(progress_every, "progress_every")
    starts = states = run.starts(bodies)
    history = _QHistory(run.steps)
    draws = _BatchDraws(run, np.random.default_rng(validate.seed(seed)), history)
    q = [[run.q0] * run.n_actions for _ in range(run.n_states)]
    interrupted, told = False, 0
    try:
        for first in range(0, run.steps, n):
            actions = [
                epsilon_greedy(q[state], *draws.of(first + i)) for i, state in enumerate(states)
            ]
            states = _batch_update(run, q, states, actions, bodies.go(actions), history.taken)
            if len(history.taken) >= _CHUNK:
                history.record()
            told = _tell(on_progress, progress_every, told, first + n)
    except KeyboardInterrupt:
        if not stop_on_interrupt:
            raise
        interrupted = True
    history.record()
    if on_progress is not None and history.done > told:
        on_progress(history.done - told)
    return history.result(np.array(q), starts, interrupted)


def q_learning_each(
    bodies: SupportsBatchGo,
    steps: int = LAB_Q_SETTINGS.steps,
    *,
    seeds: Sequence[int | None],
    eta: float = LAB_Q_SETTINGS.eta,
    gamma: float = GAMMA,
    epsilon: float = LAB_Q_SETTINGS.epsilon,
    epsilon_final: float | None = LAB_Q_SETTINGS.epsilon_final,
    q0: float = LAB_Q_SETTINGS.q0,
    n_states: int | None = None,
    n_actions: int | None = None,
) -> list[QLearningResult]:
    """:func:`q_learning` on every body of ``bodies`` at once, each into a table of its own:
    body ``i``'s result is ``q_learning(body_i, steps, seed=seeds[i])``'s bit for bit (for a body
    that acts as its own env would, e.g. a WalkerBatch body as its WalkerSim). One run per seed,
    all stepped together."""
    name = type(bodies).__name__
    n = validate.positive_int(bodies.n, "bodies.n")
    if len(seeds) != n:
        raise validate.InvalidArgumentError(f"{len(seeds)} seeds for {n} bodies: give one each")
    run = _QRun.of(name, bodies, steps, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions)
    starts = run.starts(bodies)
    learners = [_Learner(run, start, seed) for start, seed in zip(starts, seeds, strict=True)]
    for t in range(run.steps):
        actions = [learner.act(t) for learner in learners]
        next_states, rewards = bodies.go(actions)
        for i, learner in enumerate(learners):
            learner.update(i, actions[i], next_states[i], rewards[i])
    return [learner.result() for learner in learners]


class _Learner:
    """One body's Q-learning in :func:`q_learning_each`: its table, its draws, its history."""

    def __init__(self, run: _QRun, start: int, seed: int | None):
        self.run, self.start, self.state = run, start, start
        self.history = _QHistory(run.steps)
        self.draws = _BatchDraws(run, np.random.default_rng(validate.seed(seed)), self.history)
        self.q = [[run.q0] * run.n_actions for _ in range(run.n_states)]

    def act(self, t: int) -> int:
        return epsilon_greedy(self.q[self.state], *self.draws.of(t))

    def update(self, i: int, action: int, next_state: object, reward: object) -> None:
        run = self.run
        name = f"{run.name} body {i}"
        next_state, reward = _checked_outcome(
            name, action, (next_state, reward), run.n_states, run.limit
        )
        q_update(self.q, self.state, action, reward, next_state, run.eta, run.gamma)
        self.history.taken.append((action, reward, next_state))
        if len(self.history.taken) >= _CHUNK:
            self.history.record()
        self.state = next_state

    def result(self) -> QLearningResult:
        self.history.record()
        return self.history.result(np.array(self.q), [self.start], False)


class _BatchDraws:
    """:func:`q_learning`'s random numbers, step by step: drawn a chunk at a time as it draws
    them, so that transition ``t`` of a batch gets its step ``t``'s."""

    def __init__(self, run: _QRun, rng: np.random.Generator, history: _QHistory):
        self.run, self.history = run, history
        self.streams = _random_streams(rng, run.steps, run.n_actions)
        self.first, self.chunk = 0, ([], [], [])

    def of(self, t: int) -> tuple[bool, int, float]:
        """Step ``t``'s (explores, random action, tie break); steps come in order."""
        if t - self.first >= len(self.chunk[0]):
            self.first = t
            n = min(_CHUNK, self.run.steps - t)
            self.chunk = self.run.draws(self.streams, t, n, self.history)
        i = t - self.first
        return self.chunk[0][i], self.chunk[1][i], self.chunk[2][i]


def _batch_update(run, q, states, actions, outcome, taken) -> list[int]:
    """One round's transitions into ``q``, in body order; the bodies' next states."""
    next_states, rewards = outcome
    if len(next_states) != len(states) or len(rewards) != len(states):
        raise validate.InvalidArgumentError(
            f"{run.name}.go returned {len(next_states)} states and {len(rewards)} rewards for "
            f"{len(states)} bodies"
        )
    checked = []
    for i, (state, action) in enumerate(zip(states, actions, strict=True)):
        next_state, reward = _checked_outcome(
            f"{run.name} body {i}",
            action,
            (next_states[i], rewards[i]),
            run.n_states,
            run.limit,
        )
        q_update(q, state, action, reward, next_state, run.eta, run.gamma)
        taken.append((action, reward, next_state))
        checked.append(next_state)
    return checked


def _tell(on_progress, every: int, told: int, done: int) -> int:
    """Tell ``on_progress`` of every whole ``every`` transitions done; the transitions told."""
    if on_progress is not None and done // every > told // every:
        on_progress(done // every * every - told)
        return done // every * every
    return told
