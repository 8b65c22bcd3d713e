"""Where a deterministic policy leads: the states it visits (:func:`rollout`) and the cycle it
settles into, its gait (:func:`gait_cycle`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mjwalker.core import validate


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
