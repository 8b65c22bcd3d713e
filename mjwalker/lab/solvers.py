"""Tabular solvers: policy iteration (the lab's eq. 4) and Q-learning (eq. 6, epsilon-greedy).

Both work on any number of states and actions; Q-learning sees its environment only through
``env.state`` and ``env.go(a) -> (state, reward)``, so the abstract table and the MuJoCo sim are
interchangeable.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from mjwalker.core import validate
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS

# Action values closer than this to the best one count as ties, broken towards the lowest action,
# so that rounding noise never decides between actions that are equally good.
TIE_TOLERANCE = 1e-9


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


class Solution(NamedTuple):
    policy: np.ndarray  # (n_states,) int: the action to take in each state
    value: np.ndarray  # (n_states,) float: discounted return of following the policy


def _tables(trans: object, rew: object) -> tuple[np.ndarray, np.ndarray]:
    trans = validate.transition_table(trans)
    return trans, validate.matrix(rew, "reward matrix", trans.shape)


def _check_value_scale(rew: np.ndarray, gamma: float) -> None:
    """Refuse rewards whose discounted values could overflow: ``max|r| / (1 - gamma)``."""
    scale = float(np.abs(rew).max()) / (1.0 - gamma)
    if not scale <= validate.MAX_VALUE_SCALE:
        raise validate.InvalidArgumentError(
            f"rewards up to {np.abs(rew).max():.3g} with gamma {gamma} give values up to "
            f"{scale:.3g}, beyond {validate.MAX_VALUE_SCALE:g}: scale the rewards down"
        )


def greedy(q: np.ndarray, tolerance: float = TIE_TOLERANCE) -> np.ndarray:
    """The best action in each row of ``q``, ties (within ``tolerance``) going to the lowest."""
    return np.argmax(q >= q.max(axis=1, keepdims=True) - tolerance, axis=1)


@dataclass(frozen=True)
class MDP:
    """A deterministic table checked once (:meth:`checked`): next states, rewards and the
    discount. Its solvers trust it, so a table carried through several of them (solve, evaluate,
    walk its gait) is checked only where it entered."""

    trans: np.ndarray  # (n_states, n_actions) next states
    rew: np.ndarray  # (n_states, n_actions) rewards
    gamma: float

    @classmethod
    def checked(cls, trans: object, rew: object, gamma: float) -> MDP:
        trans, rew = _tables(trans, rew)
        gamma = validate.gamma(gamma)
        _check_value_scale(rew, gamma)
        return cls(trans, rew, gamma)

    def solve(self, *, tol: float = 1e-10, max_iterations: int = 100_000) -> Solution:
        """:func:`policy_iteration` of this table."""
        trans, rew, gamma = self.trans, self.rew, self.gamma
        states = np.arange(trans.shape[0])
        value = np.zeros(trans.shape[0])
        policy = np.full(trans.shape[0], -1)
        # Eq. (4)'s sweeps settle in a few rounds for the lab's tables; with gamma very close to
        # 1 the finite-horizon policies may keep changing, so Howard's rounds take over after a
        # while.
        for _ in range(min(max_iterations, 16 + trans.shape[0])):
            improved = greedy(rew + gamma * value[trans], _tie_tolerance(value))
            if np.array_equal(improved, policy):
                break
            policy = improved
            value = rew[states, policy] + gamma * value[trans[states, policy]]
        return _howard(policy, trans, rew, gamma, tol, max_iterations)

    def evaluate(self, policy: Sequence[int]) -> np.ndarray:
        """:func:`evaluate` of ``policy`` on this table."""
        return _evaluate(self._policy(policy), self.trans, self.rew, self.gamma)

    def gait(self, policy: Sequence[int], start: int = 0) -> Gait:
        """:func:`gait_cycle` of ``policy`` on this table, from ``start``, with its rewards."""
        start = validate.state(start, self.trans.shape[0])
        return _gait(self._policy(policy), self.trans, start, self.rew)

    def _policy(self, policy: Sequence[int]) -> np.ndarray:
        return validate.policy(policy, *self.trans.shape)


def policy_iteration(
    trans: object, rew: object, gamma: float, *, tol: float = 1e-10, max_iterations: int = 100_000
) -> Solution:
    """The lab's policy iteration, eq. (4): improve the policy and back up the values together.

    ``pi_k(s) = argmax_a [r(s,a) + gamma V_k(delta(s,a))]`` then
    ``V_{k+1}(s) = r(s, pi_k(s)) + gamma V_k(delta(s, pi_k(s)))``, starting from ``V_0 = 0``.

    Stopping rule: when a sweep leaves the policy unchanged, its values are computed exactly
    (:func:`evaluate`, a linear solve); if the policy is still greedy on them, within ``tol`` (or
    the rounding noise of values that large, when more), it is optimal and is returned with those
    values. Otherwise Howard's policy iteration goes on from there: an action changes only where
    another is better by more than that tolerance, so it ends in finitely many rounds for every
    gamma in (0, 1) and every reward matrix whose values stay below MAX_VALUE_SCALE.
    """
    return MDP.checked(trans, rew, gamma).solve(tol=tol, max_iterations=max_iterations)


def _tie_tolerance(value: np.ndarray) -> float:
    """Action values closer than this count as equal: TIE_TOLERANCE, or the rounding noise of
    values this large when that is more."""
    return max(TIE_TOLERANCE, 64 * np.finfo(float).eps * float(np.abs(value).max(initial=0.0)))


def _howard(
    policy: np.ndarray,
    trans: np.ndarray,
    rew: np.ndarray,
    gamma: float,
    tol: float,
    max_iterations: int,
) -> Solution:
    """Howard's policy iteration from ``policy``: exact values, then strict improvements only."""
    states = np.arange(trans.shape[0])
    for _ in range(max_iterations):
        exact = _evaluate(policy, trans, rew, gamma)
        q = rew + gamma * exact[trans]
        slack = max(tol, _tie_tolerance(exact))
        gain = q.max(axis=1) - q[states, policy]
        if np.max(gain) <= slack:
            return Solution(policy, exact)
        policy = np.where(gain > slack, greedy(q, slack), policy)
    raise RuntimeError(f"policy iteration did not converge in {max_iterations} rounds")


def _evaluate(policy: np.ndarray, trans: np.ndarray, rew: np.ndarray, gamma: float) -> np.ndarray:
    """The policy's values exactly: the solution of ``(I - gamma P_pi) v = r_pi``.

    The states on the policy's cycles are solved together by ``numpy.linalg.solve``; every other
    state then follows from the one it leads to, ``v = r + gamma v[next]``, nearest the cycles
    first. Same solution as one dense solve, at the cost of a small one (a dense solve of every
    state is slow on big tables, and slower still where BLAS threads share busy cores)."""
    n_states = trans.shape[0]
    states = np.arange(n_states)
    following, reward = trans[states, policy], rew[states, policy]
    ahead = following
    for _ in range(n_states.bit_length()):  # 2^k >= n steps on, every state is on a cycle
        ahead = ahead[ahead]
    known = np.zeros(n_states, dtype=bool)
    known[ahead] = True  # the states on cycles
    cycle = np.flatnonzero(known)
    position = np.empty(n_states, dtype=np.int64)
    position[cycle] = np.arange(len(cycle))
    system = np.eye(len(cycle))
    np.subtract.at(system, (np.arange(len(cycle)), position[following[cycle]]), gamma)
    value = np.empty(n_states)
    value[cycle] = np.linalg.solve(system, reward[cycle])
    while not known.all():
        ready = ~known & known[following]
        value[ready] = reward[ready] + gamma * value[following[ready]]
        known |= ready
    return value


def evaluate(policy: Sequence[int], trans: object, rew: object, gamma: float) -> np.ndarray:
    """The exact discounted value of a deterministic policy on deterministic ``trans``."""
    return MDP.checked(trans, rew, gamma).evaluate(policy)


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


def q_learning_batch(
    bodies: SupportsBatchGo,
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
    """:func:`q_learning` with ``bodies.n`` bodies exploring into one Q table, for ``steps``
    transitions (rounded up to whole rounds of ``n``).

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
    name = type(bodies).__name__
    if not callable(getattr(bodies, "go", None)) or not hasattr(bodies, "states"):
        raise TypeError(f"q_learning_batch needs bodies.states and bodies.go(actions); {name}")
    n = validate.positive_int(bodies.n, "bodies.n")
    rounds = -(-validate.steps(steps) // n)
    run = _QRun.of(
        name, bodies, rounds * n, eta, gamma, epsilon, epsilon_final, q0, n_states, n_actions
    )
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


class Gait(NamedTuple):
    prefix: list[int]  # states visited before the cycle starts
    cycle: list[int]  # the states of the cycle the policy settles into, in order
    actions: list[int]  # the action taken in each cycle state
    reward_per_step: float  # mean reward over one cycle (nan when no reward matrix was given)


def rollout(policy: Sequence[int], trans: object, start: int, steps: int) -> list[int]:
    """The ``steps + 1`` states visited by following ``policy`` on ``trans`` from ``start``."""
    trans = validate.transition_table(trans)
    policy = validate.policy(policy, trans.shape[0], trans.shape[1])
    return _rollout(
        policy, trans, validate.state(start, trans.shape[0]), validate.integer(steps, "steps", 0)
    )


def _rollout(policy: np.ndarray, trans: np.ndarray, state: int, steps: int) -> list[int]:
    """:func:`rollout` of arguments already checked."""
    states = [state]
    for _ in range(steps):
        state = int(trans[state, policy[state]])
        states.append(state)
    return states


def gait_cycle(policy: Sequence[int], trans: object, start: int = 0, rew: object = None) -> Gait:
    """The cycle a deterministic policy settles into from ``start``, and its reward per step."""
    trans = validate.transition_table(trans)
    policy = validate.policy(policy, trans.shape[0], trans.shape[1])
    start = validate.state(start, trans.shape[0])
    rew = None if rew is None else validate.matrix(rew, "reward matrix", trans.shape)
    return _gait(policy, trans, start, rew)


def _gait(policy: np.ndarray, trans: np.ndarray, start: int, rew: np.ndarray | None) -> Gait:
    """:func:`gait_cycle` of arguments already checked."""
    states = _rollout(policy, trans, start, trans.shape[0])
    first_repeat = next(i for i, s in enumerate(states) if s in states[:i])
    cycle_start = states.index(states[first_repeat])
    cycle = states[cycle_start:first_repeat]
    actions = [int(policy[s]) for s in cycle]
    if rew is None:
        rate = float("nan")
    else:
        rate = float(np.mean([rew[s, a] for s, a in zip(cycle, actions, strict=True)]))
    return Gait(states[:cycle_start], cycle, actions, rate)
