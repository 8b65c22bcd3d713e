"""Tabular solvers: policy iteration (the lab's eq. 4) and Q-learning (eq. 6, epsilon-greedy).

Both work on any number of states and actions; Q-learning sees its environment only through
``env.state`` and ``env.go(a) -> (state, reward)``, so the abstract table and the MuJoCo sim are
interchangeable.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import NamedTuple, Protocol

import numpy as np

from mjwalker import validate

# Action values closer than this to the best one count as ties, broken towards the lowest action,
# so that rounding noise never decides between actions that are equally good.
TIE_TOLERANCE = 1e-9


class SupportsGo(Protocol):
    """Anything with the lab's interface: the abstract table or the MuJoCo sim."""

    state: int

    def go(self, a: int) -> tuple[int, float]: ...


class Solution(NamedTuple):
    policy: np.ndarray  # (n_states,) int: the action to take in each state
    value: np.ndarray  # (n_states,) float: discounted return of following the policy


def _tables(trans: object, rew: object) -> tuple[np.ndarray, np.ndarray]:
    trans = np.asarray(trans, dtype=np.int64)
    if trans.ndim != 2:
        raise validate.InvalidArgumentError(
            "trans must be a matrix: one row of next states per state"
        )
    rew = validate.matrix(rew, "reward matrix", trans.shape)
    if trans.min() < 0 or trans.max() >= trans.shape[0]:
        raise validate.InvalidArgumentError(f"trans must hold states in 0..{trans.shape[0] - 1}")
    return trans, rew


def greedy(q: np.ndarray) -> np.ndarray:
    """The best action in each row of ``q``, ties (within TIE_TOLERANCE) going to the lowest."""
    return np.argmax(q >= q.max(axis=1, keepdims=True) - TIE_TOLERANCE, axis=1)


def policy_iteration(
    trans: object, rew: object, gamma: float, *, tol: float = 1e-10, max_iterations: int = 100_000
) -> Solution:
    """The lab's policy iteration, eq. (4): improve the policy and back up the values together.

    ``pi_k(s) = argmax_a [r(s,a) + gamma V_k(delta(s,a))]`` then
    ``V_{k+1}(s) = r(s, pi_k(s)) + gamma V_k(delta(s, pi_k(s)))``, starting from ``V_0 = 0``.

    Stopping rule: when a sweep leaves the policy unchanged, its values are computed exactly
    (:func:`evaluate`, the fixed point the backups converge to); if the policy is still greedy on
    them, within ``tol``, it is optimal and is returned with those values. Otherwise the sweeps go
    on from the exact values. The returned values satisfy the Bellman optimality equation to
    ``tol``; eq. (4) alone would need about ``log(tol) / log(gamma)`` sweeps to get there.
    """
    trans, rew = _tables(trans, rew)
    gamma = validate.gamma(gamma)
    states = np.arange(trans.shape[0])
    value = np.zeros(trans.shape[0])
    policy = np.full(trans.shape[0], -1)
    for _ in range(max_iterations):
        improved = greedy(rew + gamma * value[trans])
        if np.array_equal(improved, policy):
            exact = _evaluate(policy, trans, rew, gamma)
            q = rew + gamma * exact[trans]
            if np.max(q.max(axis=1) - exact) <= tol:
                return Solution(policy, exact)
            value = exact
            improved = greedy(q)
        policy = improved
        value = rew[states, policy] + gamma * value[trans[states, policy]]
    raise RuntimeError(f"policy iteration did not converge in {max_iterations} sweeps")


def _evaluate(policy: np.ndarray, trans: np.ndarray, rew: np.ndarray, gamma: float) -> np.ndarray:
    """``sum_t gamma^t r(s_t, pi(s_t))`` from every state, by doubling the horizon: after k rounds
    ``value`` holds the first 2^k terms and ``ahead`` the state 2^k steps on."""
    states = np.arange(trans.shape[0])
    value = rew[states, policy].astype(float)
    ahead = trans[states, policy]
    discount = gamma
    while discount > 1e-18:  # the terms left weigh less than 1e-18 / (1 - gamma) of the rewards
        value = value + discount * value[ahead]
        ahead = ahead[ahead]
        discount *= discount
    return value


def evaluate(policy: Sequence[int], trans: object, rew: object, gamma: float) -> np.ndarray:
    """The exact discounted value of a deterministic policy on deterministic ``trans``."""
    trans, rew = _tables(trans, rew)
    gamma = validate.gamma(gamma)
    policy = validate.policy(policy, trans.shape[0], trans.shape[1])
    return _evaluate(policy, trans, rew, gamma)


@dataclass(frozen=True)
class QLearningResult:
    Q: np.ndarray  # (n_states, n_actions) learned action values
    states: np.ndarray  # (steps + 1,) visited states, starting with the environment's start state
    actions: np.ndarray  # (steps,) actions taken
    rewards: np.ndarray  # (steps,) rewards received
    explored: np.ndarray  # (steps,) bool: the action was a random (epsilon) one
    interrupted: bool = False  # Ctrl-C ended learning before all steps were taken

    @property
    def policy(self) -> np.ndarray:
        return greedy(self.Q)

    @property
    def steps(self) -> int:
        return len(self.actions)

    def reward_rate(self, window: int = 100) -> np.ndarray:
        """Reward per step, averaged over the last ``window`` steps (a learning curve)."""
        window = validate.positive_int(window, "window")
        totals = np.cumsum(np.concatenate([[0.0], self.rewards]))
        counts = np.minimum(np.arange(1, self.steps + 1), window)
        return (totals[1:] - totals[np.maximum(np.arange(1, self.steps + 1) - window, 0)]) / counts


@dataclass(frozen=True)
class QSettings:
    """Q-learning's hyper-parameters but the discount; the defaults are :func:`q_learning`'s, the
    lab's (``mjwalker.learning.SIM_Q_SETTINGS`` holds the sim's)."""

    steps: int = 10_000
    eta: float = 0.5
    epsilon: float = 0.3
    epsilon_final: float | None = None  # None: epsilon stays constant
    q0: float = 0.0  # initial Q values

    def options(self) -> dict:
        """The keyword arguments of :func:`q_learning` but ``steps``."""
        return {name: value for name, value in asdict(self).items() if name != "steps"}


LAB_Q_SETTINGS = QSettings()


def q_learning(
    env: SupportsGo,
    steps: int = LAB_Q_SETTINGS.steps,
    *,
    eta: float = LAB_Q_SETTINGS.eta,
    gamma: float = 0.9,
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
    """
    steps = validate.steps(steps)
    eta, gamma, epsilon = validate.eta(eta), validate.gamma(gamma), validate.epsilon(epsilon)
    q0 = validate.real(q0, "q0", -1e12, 1e12)
    progress_every = validate.positive_int(progress_every, "progress_every")
    n_states = validate.positive_int(n_states or getattr(env, "n_states", 16), "n_states")
    n_actions = validate.positive_int(n_actions or getattr(env, "n_actions", 4), "n_actions")
    rng = np.random.default_rng(validate.seed(seed))

    # Draw all randomness up front; the loop then works on plain Python numbers, which is several
    # times faster than indexing numpy arrays one element at a time.
    if epsilon_final is None:
        explore_rate: float | np.ndarray = epsilon
    else:  # shift linearly towards the greedy policy, as the lab suggests
        explore_rate = np.linspace(epsilon, validate.epsilon(epsilon_final), steps)
    explored = rng.random(steps) < explore_rate
    random_actions = rng.integers(n_actions, size=steps).tolist()
    tie_breaks = rng.random(steps).tolist()
    explore = explored.tolist()
    q = [[q0] * n_actions for _ in range(n_states)]
    state = validate.state(env.state, n_states)
    start, taken = state, []  # taken: (action, reward, next state), one append per step
    interrupted = False
    next_report = progress_every - 1 if on_progress is not None else steps
    try:
        for t in range(steps):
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
            next_state, reward = env.go(action)
            row[action] += eta * (reward + gamma * max(q[next_state]) - row[action])
            taken.append((action, reward, next_state))
            state = next_state
            if t == next_report:
                on_progress(progress_every)
                next_report += progress_every
    except KeyboardInterrupt:
        if not stop_on_interrupt:
            raise
        interrupted = True
    done = len(taken)
    if on_progress is not None and done % progress_every:
        on_progress(done % progress_every)
    actions, rewards, next_states = zip(*taken, strict=True) if taken else ((), (), ())
    return QLearningResult(
        Q=np.array(q),
        states=np.array([start, *next_states]),
        actions=np.array(actions, dtype=np.int64),
        rewards=np.array(rewards, dtype=float),
        explored=explored[:done],
        interrupted=interrupted,
    )


class Gait(NamedTuple):
    prefix: list[int]  # states visited before the cycle starts
    cycle: list[int]  # the states of the cycle the policy settles into, in order
    actions: list[int]  # the action taken in each cycle state
    reward_per_step: float  # mean reward over one cycle (nan when no reward matrix was given)


def rollout(policy: Sequence[int], trans: object, start: int, steps: int) -> list[int]:
    """The ``steps + 1`` states visited by following ``policy`` on ``trans`` from ``start``."""
    trans = np.asarray(trans, dtype=np.int64)
    policy = validate.policy(policy, trans.shape[0], trans.shape[1])
    state = validate.state(start, trans.shape[0])
    states = [state]
    for _ in range(validate.integer(steps, "steps", 0)):
        state = int(trans[state, policy[state]])
        states.append(state)
    return states


def gait_cycle(policy: Sequence[int], trans: object, start: int = 0, rew: object = None) -> Gait:
    """The cycle a deterministic policy settles into from ``start``, and its reward per step."""
    trans = np.asarray(trans, dtype=np.int64)
    policy = validate.policy(policy, trans.shape[0], trans.shape[1])
    states = rollout(policy, trans, start, trans.shape[0])
    first_repeat = next(i for i, s in enumerate(states) if s in states[:i])
    cycle_start = states.index(states[first_repeat])
    cycle = states[cycle_start:first_repeat]
    actions = [int(policy[s]) for s in cycle]
    if rew is None:
        rate = float("nan")
    else:
        rew = validate.matrix(rew, "reward matrix", trans.shape)
        rate = float(np.mean([rew[s, a] for s, a in zip(cycle, actions, strict=True)]))
    return Gait(states[:cycle_start], cycle, actions, rate)
