"""Q-learning, the lab's eq. (6), with an epsilon-greedy policy, on one environment.

It sees its environment only through ``env.state`` and ``env.go(a) -> (state, reward)``, so the
abstract table and the MuJoCo sim are interchangeable. Many bodies learning at once:
:mod:`mjwalker.lab.qbatch`.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mjwalker.core import validate
from mjwalker.lab.planning import greedy
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS


class SupportsGo(Protocol):
    """Anything with the lab's interface: the abstract table or the MuJoCo sim."""

    state: int

    def go(self, a: int) -> tuple[int, float]: ...


class SupportsBatchGo(Protocol):
    """Many bodies with the lab's interface, acting at once: a
    :class:`mjwalker.physics.batch.WalkerBatch`."""

    n: int
    states: Sequence[int]

    def go(self, actions: Sequence[int]) -> tuple[Sequence[int], Sequence[float]]: ...


# Q-learning keeps its per-step history (states, actions, rewards, explored) for runs of up to
# TRACE_STEPS steps; longer runs keep the reward curve at a fixed resolution instead (at most
# CURVE_POINTS sums), so that memory does not grow with the number of steps.
TRACE_STEPS = 100_000
CURVE_POINTS = 100_000
_CHUNK = 1 << 16  # steps whose random numbers are drawn at once


@dataclass(frozen=True)
class QLearningResult:
    Q: np.ndarray  # (n_states, n_actions) learned action values
    steps: int  # actions taken
    reward_sums: np.ndarray  # reward summed over each run of curve_step steps (the last: fewer)
    curve_step: int  # steps per entry of reward_sums: 1 for runs of up to TRACE_STEPS steps
    # The per-step history, kept for runs of up to TRACE_STEPS steps (None for longer runs):
    # (steps + n,) visited states, from the env's start state (n = 1), or from the n bodies'
    # start states (q_learning_batch): step t goes from states[t] to states[t + n]
    states: np.ndarray | None = None
    actions: np.ndarray | None = None  # (steps,) actions taken
    rewards: np.ndarray | None = None  # (steps,) rewards received
    explored: np.ndarray | None = None  # (steps,) bool: the action was a random (epsilon) one
    interrupted: bool = False  # Ctrl-C (or SIGTERM in the CLI) ended learning early

    @property
    def policy(self) -> np.ndarray:
        return greedy(self.Q)

    def curve_steps(self) -> np.ndarray:
        """The number of steps done at each point of :meth:`reward_rate`."""
        ends = np.arange(1, len(self.reward_sums) + 1) * self.curve_step
        return np.minimum(ends, self.steps)

    def reward_rate(self, window: int = 100) -> np.ndarray:
        """Reward per step, averaged over the last ``window`` steps (a learning curve): one point
        per step for runs of up to TRACE_STEPS steps, else one per ``curve_step`` steps (the
        window then rounded up to a whole number of them)."""
        window = validate.positive_int(window, "window")
        bins = -(-window // self.curve_step)
        totals = np.cumsum(np.concatenate([[0.0], self.reward_sums]))
        done = self.curve_steps()
        # the last bin may be partial: reach back far enough to cover the whole window
        first = np.maximum((done - bins * self.curve_step) // self.curve_step, 0)
        counts = done - first * self.curve_step
        return (totals[1:] - totals[first]) / counts


def _random_streams(
    rng: np.random.Generator, steps: int, n_actions: int
) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """Three generators that draw, chunk by chunk, exactly what ``rng.random(steps)``,
    ``rng.integers(n_actions, size=steps)`` and ``rng.random(steps)`` would draw in turn: the same
    seed gives the same run as drawing everything up front, in constant memory."""

    def copy(source: np.random.Generator) -> np.random.Generator:
        bits = type(source.bit_generator)()
        bits.state = source.bit_generator.state
        return np.random.Generator(bits)

    explore = copy(rng)
    rng.bit_generator.advance(steps)  # past the explore draws: one 64-bit word each
    actions = copy(rng)
    for first in range(0, steps, _CHUNK):  # past the action draws (their count varies)
        rng.integers(n_actions, size=min(_CHUNK, steps - first))
    return explore, actions, copy(rng)


def _explore_rates(epsilon: float, final: float | None, steps: int, first: int, n: int):
    """Epsilon for steps ``first .. first + n - 1``, as ``np.linspace(epsilon, final, steps)``
    computes it (bit for bit), or the constant ``epsilon``."""
    if final is None or steps == 1:
        return epsilon
    step = (final - epsilon) / (steps - 1)
    if step == 0:
        return np.full(n, epsilon)
    rates = np.arange(first, first + n) * step + epsilon
    if first + n == steps:
        rates[-1] = final
    return rates


def _check_env(env: object) -> str:
    """The env's name, once it has the lab's interface; a TypeError saying how to get one."""
    name = type(env).__name__
    if callable(getattr(env, "go", None)) and hasattr(env, "state"):
        return name
    if callable(getattr(env, "step", None)) and hasattr(env, "action_space"):
        raise TypeError(
            f"q_learning needs the lab's interface (env.state and env.go(a) -> (state, reward)), "
            f"and {name} is a Gymnasium env: pass mjwalker's own (table.Environment, "
            f"sim.WalkerSim, or env.unwrapped.sim of WalkerSim-v0), or wrap yours in an object "
            f"whose go(a) calls step(a), sets .state to the observation and returns "
            f"(observation, reward)"
        )
    raise TypeError(
        f"q_learning needs env.state and env.go(a) -> (state, reward); {name} has "
        f"{'no go()' if not callable(getattr(env, 'go', None)) else 'no state'}"
    )


def _start(name: str, what: str, state: object, n_states: int) -> int:
    """A state an env starts from, or an error naming the env."""
    try:
        return validate.state(state, n_states)
    except validate.InvalidArgumentError as error:
        raise validate.InvalidArgumentError(f"{name}.{what}: {error}") from None


def _checked_outcome(
    name: str, action: int, outcome: object, n_states: int, reward_limit: float
) -> tuple[int, float]:
    """``env.go``'s ``(state, reward)`` as an int and a float, or an error naming the env."""
    call = f"{name}.go({action})"
    if not isinstance(outcome, tuple | list) or len(outcome) != 2:
        raise validate.InvalidArgumentError(
            f"{call} must return (state, reward), got {validate._describe(outcome)}"
        )
    state, reward = outcome
    if (
        isinstance(state, bool | np.bool_)
        or not isinstance(state, numbers.Integral)
        or not 0 <= state < n_states
    ):
        raise validate.InvalidArgumentError(
            f"{call} returned state {validate._describe(state)}: states must be integers in "
            f"0..{n_states - 1}"
        )
    if isinstance(reward, bool | np.bool_) or not isinstance(reward, numbers.Real):
        raise validate.InvalidArgumentError(
            f"{call} returned reward {validate._describe(reward)}: rewards must be numbers"
        )
    if not -reward_limit <= float(reward) <= reward_limit:
        raise validate.InvalidArgumentError(
            f"{call} returned reward {float(reward)!r}: rewards must be finite and at most "
            f"{reward_limit:.3g} in size at this gamma"
        )
    return int(state), float(reward)


def epsilon_greedy(row: list[float], explore: bool, random_action: int, tie_break: float) -> int:
    """Eq. (6)'s behaviour policy for one step: ``random_action`` when exploring, else the
    greedy action of ``row`` (one state's Q values), ties broken by ``tie_break`` in [0, 1)."""
    if explore:
        return random_action
    best = max(row)
    if row.count(best) == 1:
        return row.index(best)
    ties = [a for a in range(len(row)) if row[a] == best]
    return ties[int(tie_break * len(ties))]


def q_update(
    q: list[list[float]],
    state: int,
    action: int,
    reward: float,
    next_state: int,
    eta: float,
    gamma: float,
) -> None:
    """Eq. (6): ``Q(s,a) += eta [r + gamma max_a' Q(s',a') - Q(s,a)]``, in place."""
    row = q[state]
    row[action] += eta * (reward + gamma * max(q[next_state]) - row[action])


def q_learning(
    env: SupportsGo,
    steps: int = LAB_Q_SETTINGS.steps,
    *,
    eta: float = LAB_Q_SETTINGS.eta,
    gamma: float = GAMMA,
    epsilon: float = LAB_Q_SETTINGS.epsilon,
    epsilon_final: float | None = LAB_Q_SETTINGS.epsilon_final,
    seed: int | None = None,
    q0: float = LAB_Q_SETTINGS.q0,
    n_states: int | None = None,
    n_actions: int | None = None,
    on_progress: Callable[[int], None] | None = None,
    progress_every: int = 1000,
    stop_on_interrupt: bool = False,
) -> QLearningResult:
    """Q-learning with an epsilon-greedy policy, the lab's eq. (6), for ``steps`` actions.

    Each step picks a random action with probability ``epsilon`` (falling linearly to
    ``epsilon_final`` over the run, when given) and otherwise the greedy one (ties broken at
    random), then updates ``Q(s,a) += eta [r + gamma max_a' Q(s',a') - Q(s,a)]``. The
    table sizes come from ``env.n_states``/``env.n_actions`` unless given. All randomness comes
    from ``numpy.random.default_rng(seed)``. ``on_progress(k)`` is called after every
    ``progress_every`` steps with the number of steps done since its last call. With
    ``stop_on_interrupt``, Ctrl-C ends learning early and returns what was learnt so far
    (``result.interrupted`` is then true).

    Every state and reward ``env.go`` returns is checked: a state that is not an integer in
    ``0..n_states-1``, or a reward that is not a finite number (at most
    ``MAX_VALUE_SCALE * (1 - gamma)`` in size), raises InvalidArgumentError naming the env. An env
    without ``state`` and ``go`` (a Gymnasium env, say) raises TypeError. ``steps`` is at most
    ``validate.MAX_STEPS``; memory stays bounded however many (see TRACE_STEPS).
    """
    run = _QRun.checked(env, steps, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions)
    progress_every = validate.positive_int(progress_every, "progress_every")
    rng = np.random.default_rng(validate.seed(seed))
    history = _QHistory(run.steps)
    streams = _random_streams(rng, run.steps, run.n_actions)
    q = [[run.q0] * run.n_actions for _ in range(run.n_states)]
    state, interrupted = run.start, False
    report_every = progress_every if on_progress is not None else 0
    try:
        for first in range(0, run.steps, _CHUNK):
            n = min(_CHUNK, run.steps - first)
            draws = run.draws(streams, first, n, history)
            state = _learn(
                run, env.go, q, state, draws, history.taken, first, report_every, on_progress
            )
            history.record()
    except KeyboardInterrupt:
        if not stop_on_interrupt:
            raise
        interrupted = True
        history.record()
    if on_progress is not None and history.done % progress_every:
        on_progress(history.done % progress_every)
    return history.result(np.array(q), [run.start], interrupted)


@dataclass(frozen=True)
class _QRun:
    """Q-learning's checked arguments, and what follows from them."""

    name: str  # the env, for error messages
    steps: int
    eta: float
    gamma: float
    epsilon: float
    epsilon_final: float | None
    q0: float
    n_states: int
    n_actions: int
    start: int  # the env's state when learning starts
    limit: float  # the largest reward magnitude at this gamma

    @classmethod
    def checked(
        cls, env, steps, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions
    ) -> _QRun:
        return cls.of(
            _check_env(env), env, steps, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions
        )

    @classmethod
    def of(
        cls, name, env, steps, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions
    ) -> _QRun:
        """The run on ``env`` (named ``name``), which starts from ``env.state``, or from the
        first of ``env.states`` (a batch, whose every state :meth:`starts` checks)."""
        gamma = validate.gamma(gamma)
        n_states = validate.integer(
            n_states or getattr(env, "n_states", 16), "n_states", 1, validate.MAX_STATES
        )
        n_actions = validate.integer(
            n_actions or getattr(env, "n_actions", 4), "n_actions", 1, validate.MAX_ACTIONS
        )
        state = env.state if hasattr(env, "state") else env.states[0]
        return cls(
            name=name,
            steps=validate.steps(steps),
            eta=validate.eta(eta),
            gamma=gamma,
            epsilon=validate.epsilon(epsilon),
            epsilon_final=None if epsilon_final is None else validate.epsilon(epsilon_final),
            q0=validate.q0(q0),
            n_states=n_states,
            n_actions=n_actions,
            start=_start(name, "state", state, n_states),
            limit=validate.MAX_VALUE_SCALE * (1.0 - gamma),
        )

    def starts(self, bodies: SupportsBatchGo) -> list[int]:
        """Every body's state, checked."""
        return [
            _start(self.name, f"states[{i}]", state, self.n_states)
            for i, state in enumerate(bodies.states)
        ]

    def draws(self, streams, first: int, n: int, history: _QHistory) -> tuple[list, list, list]:
        """Steps ``first .. first + n - 1``'s random numbers: whether each explores, its random
        action and its tie break, as plain Python lists (several times faster to index)."""
        explore_rng, action_rng, tie_rng = streams
        rates = _explore_rates(self.epsilon, self.epsilon_final, self.steps, first, n)
        explore = explore_rng.random(n) < rates
        history.explored(explore)
        random_actions = action_rng.integers(self.n_actions, size=n).tolist()
        return explore.tolist(), random_actions, tie_rng.random(n).tolist()


def _learn(run, go, q, state, draws, taken, first, report_every, on_progress) -> int:
    """One chunk of steps of eq. (6), each appended to ``taken`` as (action, reward, next
    state); the state it ends in. :func:`epsilon_greedy` and :func:`q_update`, inlined: function
    calls would cost ~20% here (tests/test_live.py checks that the two give the same Q tables)."""
    explore, random_actions, tie_breaks = draws
    eta, gamma, limit, n_states, n_actions = (
        run.eta,
        run.gamma,
        run.limit,
        run.n_states,
        run.n_actions,
    )
    record = taken.append
    for t in range(len(explore)):
        row = q[state]
        if explore[t]:
            action = random_actions[t]
        else:
            best = max(row)
            if row.count(best) == 1:
                action = row.index(best)
            else:
                ties = [a for a in range(n_actions) if row[a] == best]
                action = ties[int(tie_breaks[t] * len(ties))]
        outcome = go(action)
        try:
            next_state, reward = outcome
        except (TypeError, ValueError):
            next_state = reward = None
        if (
            type(next_state) is not int
            or not 0 <= next_state < n_states
            or type(reward) is not float
            or not -limit <= reward <= limit
        ):
            next_state, reward = _checked_outcome(run.name, action, outcome, n_states, limit)
        row[action] += eta * (reward + gamma * max(q[next_state]) - row[action])
        record((action, reward, next_state))
        state = next_state
        if report_every and (first + t + 1) % report_every == 0:
            on_progress(report_every)
    return state


class _QHistory:
    """What a run of Q-learning keeps of its steps: every step for runs of up to TRACE_STEPS,
    else reward sums over bins of ``curve_step`` steps, so that memory stays flat."""

    def __init__(self, steps: int):
        self.keep_trace = steps <= TRACE_STEPS
        self.curve_step = 1 if self.keep_trace else -(-steps // CURVE_POINTS)
        self.reward_sums = np.zeros(0 if self.keep_trace else -(-steps // self.curve_step))
        self.trace: list[tuple[int, float, int]] = []  # (action, reward, next state) each step
        self._explored: list[np.ndarray] = []
        self.taken: list[tuple[int, float, int]] = []  # the steps not recorded yet
        self.done = 0  # steps recorded

    def explored(self, explore: np.ndarray) -> None:
        if self.keep_trace:
            self._explored.append(explore)

    def record(self) -> None:
        taken = self.taken
        if self.keep_trace:
            self.trace.extend(taken)
        elif taken:  # one reward sum per curve_step steps
            rewards = np.array([reward for _, reward, _ in taken])
            first_bin = self.done // self.curve_step
            bins = (self.done + np.arange(len(taken))) // self.curve_step - first_bin
            sums = np.bincount(bins, weights=rewards)
            self.reward_sums[first_bin : first_bin + len(sums)] += sums
        self.done += len(taken)
        self.taken = []

    def result(self, q: np.ndarray, starts: Sequence[int], interrupted: bool) -> QLearningResult:
        done, reward_sums, history = self.done, self.reward_sums, {}
        if self.keep_trace:
            actions, rewards, next_states = (
                zip(*self.trace, strict=True) if self.trace else ((), (), ())
            )
            explored = self._explored
            history = {
                "states": np.array([*starts, *next_states], dtype=np.int64),
                "actions": np.array(actions, dtype=np.int64),
                "rewards": np.array(rewards, dtype=float),
                "explored": np.concatenate(explored)[:done] if explored else np.zeros(0, bool),
            }
            reward_sums = history["rewards"]  # curve_step is 1
        return QLearningResult(
            Q=q,
            steps=done,
            reward_sums=reward_sums[: -(-done // self.curve_step)],
            curve_step=self.curve_step,
            interrupted=interrupted,
            **history,
        )
