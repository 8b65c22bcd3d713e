"""Gaits by name, in the table's moves: "the 8-step walk: lift, swing, lower, push, ...".

A gait is a cycle of (state, action) pairs (:class:`mjwalker.lab.solvers.Gait`). The gaits the lab's
table knows are named after the reward preset whose optimum they are: the 8-step walk
(``"walk"``) and the 4-step scoot (``"minimal"``, which does not charge for slides); either leg
may lead. The 2-step shuffle, a slide forward and a slide back, is the gait learners found in
physics while a slide threw the body (the plain "sweep" slide, docs/physics.md: The slides).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjwalker.core import text
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import GAMMA, WALK_START

# How a move reads in a gait's story: the table's names, a forward push just "push".
MOVE_WORDS = {move: move.value for move in table.Move} | {table.Move.FORWARD_PUSH: "push"}


def _mirror(state: int) -> int:
    """The state with the legs swapped."""
    return table.encode(tuple(reversed(table.decode(state))))


def _pairs(cycle: list[int], actions: list[int]) -> frozenset[tuple[int, int]]:
    return frozenset(zip(cycle, actions, strict=True))


def _policy(reward: str) -> np.ndarray:
    return solvers.policy_iteration(table.TRANS, table.REWARDS[reward], GAMMA).policy


def _solved(reward: str, start: int) -> solvers.Gait:
    return solvers.gait_cycle(_policy(reward), table.TRANS, start)


def _known_gaits() -> dict[frozenset[tuple[int, int]], str]:
    walk, scoot = _solved("walk", WALK_START), _solved("minimal", 0)
    named = {}
    for pairs, name in (
        (_pairs(walk.cycle, walk.actions), f"the {len(walk.cycle)}-step walk"),
        (_pairs(scoot.cycle, scoot.actions), f"the {len(scoot.cycle)}-step scoot"),
        (_pairs([0, 3], [1, 1]), "the 2-step shuffle"),
    ):
        named[pairs] = name
        named[frozenset((_mirror(s), (a + 2) % table.N_ACTIONS) for s, a in pairs)] = name
    return named


KNOWN_GAITS = _known_gaits()
_WALK = _solved("walk", WALK_START)
TABLE_GAIT = _pairs(_WALK.cycle, _WALK.actions)


def gait_name(gait: solvers.Gait) -> str:
    """ "the 8-step walk", "the 4-step scoot", ... or "a 3-step gait" (either leg first)."""
    return KNOWN_GAITS.get(
        _pairs(gait.cycle, gait.actions), text.a_or_an(f"{len(gait.cycle)}-step gait")
    )


def describe_gait(gait: solvers.Gait) -> str:
    """The gait's name and its cycle of states, e.g. "the 2-step shuffle (0 -> 3 -> 0)"."""
    cycle = " -> ".join(map(str, gait.cycle + gait.cycle[:1]))
    return f"{gait_name(gait)} ({cycle})"


def moves(gait: solvers.Gait) -> list[table.Move]:
    """The table's move of each step of the cycle, from the state the cycle was entered at."""
    return [table.classify(s, a) for s, a in zip(gait.cycle, gait.actions, strict=True)]


# Each known gait's moves as its story tells them: from the state its reference enters it at.
_TOLD = {
    "the 8-step walk": moves(_solved("walk", WALK_START)),
    "the 4-step scoot": moves(_solved("minimal", 0)),
    "the 2-step shuffle": [table.Move.SLIDE, table.Move.SLIDE],
}


def _rotations(steps: list) -> list[list]:
    return [steps[k:] + steps[:k] for k in range(len(steps))]


def told_moves(gait: solvers.Gait) -> list[table.Move]:
    """The cycle's moves in the order its story tells them, wherever the cycle was entered: a
    known gait's as its reference tells them, any other from its lowest state."""
    told = moves(gait)
    reference = _TOLD.get(gait_name(gait))
    if reference is not None and reference in _rotations(told):
        return reference
    return _rotations(told)[gait.cycle.index(min(gait.cycle))] if told else told


def story(gait: solvers.Gait) -> str:
    """The gait in the table's moves: "the 4-step scoot: slide, lift, push, lower"."""
    return f"{gait_name(gait)}: {', '.join(MOVE_WORDS[move] for move in told_moves(gait))}"


def is_table_gait(gait: solvers.Gait) -> bool:
    """Whether ``gait`` is the table's walk (policy iteration on "walk"), either leg first."""
    pairs = _pairs(gait.cycle, gait.actions)
    mirrored = frozenset((_mirror(s), (a + 2) % table.N_ACTIONS) for s, a in TABLE_GAIT)
    return pairs in (TABLE_GAIT, mirrored)


@dataclass(frozen=True)
class NamedGait:
    """A gait the table or its learners know, as a policy and a state on its cycle."""

    story: str
    policy: np.ndarray
    start: int


def _shuffle_policy() -> np.ndarray:
    policy = _policy("walk").copy()
    policy[0] = policy[3] = 1  # slide the right leg forward, then back
    return policy


KNOWN_POLICIES = [
    NamedGait(story(_solved("walk", WALK_START)), _policy("walk"), WALK_START),
    NamedGait(story(_solved("minimal", 0)), _policy("minimal"), 0),
    NamedGait(story(solvers.gait_cycle(_shuffle_policy(), table.TRANS, 0)), _shuffle_policy(), 0),
]


def transport_text(cost_of_transport: float) -> str:
    """How reports write a gait's cost of transport: "cost of transport 0.83", or "no forward
    motion" for one that went nowhere (an infinite cost: :mod:`mjwalker.physics.trials`)."""
    if math.isinf(cost_of_transport):
        return "no forward motion"
    return f"cost of transport {cost_of_transport:.2f}"
