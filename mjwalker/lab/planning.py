"""Policy iteration, the lab's eq. (4), and the exact values of a policy, on deterministic
tables of any size."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mjwalker.core import validate
from mjwalker.lab.cycles import Gait, _gait

# Action values closer than this to the best one count as ties, broken towards the lowest action,
# so that rounding noise never decides between actions that are equally good.
TIE_TOLERANCE = 1e-9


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
