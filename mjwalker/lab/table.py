"""The lab's abstract walking robot: poses, states, the transition table, moves and rewards.

Each leg is in one of four poses (:class:`Pose`). With legs numbered ``0`` (right) and ``1``
(left), a state packs the poses in base 4, ``s = right + 4 * left``, and action ``2*leg`` toggles
that leg up/down while action ``2*leg + 1`` toggles it back/forward. The rules are written for any
number of legs: two legs give the lab's 16x4 table.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError

N_POSES = 4
LEG_NAMES = ("right", "left")


class Pose(enum.IntEnum):
    """A leg pose; the robot faces +x, so "forward" means the foot is ahead of the hip."""

    DOWN_BACK = 0
    UP_BACK = 1
    UP_FORWARD = 2
    DOWN_FORWARD = 3

    @property
    def up(self) -> bool:
        return self in (Pose.UP_BACK, Pose.UP_FORWARD)

    @property
    def forward(self) -> bool:
        return self in (Pose.UP_FORWARD, Pose.DOWN_FORWARD)

    @property
    def label(self) -> str:
        return f"{'up' if self.up else 'down'}&{'forward' if self.forward else 'back'}"


def toggle_up_down(pose: int) -> Pose:
    """Action 0/2: 0 <-> 1 and 2 <-> 3."""
    return Pose(pose ^ 1)


def toggle_back_forward(pose: int) -> Pose:
    """Action 1/3: 0 <-> 3 and 1 <-> 2."""
    return Pose(3 - pose)


def n_states(n_legs: int = 2) -> int:
    return N_POSES**n_legs


def encode(poses: Sequence[int]) -> int:
    """The state of a tuple of leg poses, first leg least significant: ``right + 4 * left``."""
    return sum(int(pose) * N_POSES**leg for leg, pose in enumerate(poses))


def decode(state: int, n_legs: int = 2) -> tuple[Pose, ...]:
    """The leg poses of a state, ``(right, left)`` for the biped."""
    return _decode(validate.state(state, n_states(n_legs)), n_legs)


@functools.lru_cache(maxsize=1 << 16)  # a many-legged body's tables decode every state many times
def _decode(state: int, n_legs: int) -> tuple[Pose, ...]:
    return tuple(Pose(state // N_POSES**leg % N_POSES) for leg in range(n_legs))


def all_up(state: int, n_legs: int = 2) -> bool:
    """No leg is down: the body cannot stand, it rests on its bent legs (a crouch)."""
    return all(pose.up for pose in decode(state, n_legs))


def leg_move(state: int, action: int, n_legs: int = 2) -> tuple[int, Pose, Pose]:
    """What an action does: ``(leg, start_pose, end_pose)``, the leg it moves and from which pose
    to which. Action ``2*leg`` toggles that leg up/down, ``2*leg + 1`` back/forward."""
    leg, toggles_back_forward = divmod(validate.action(action, 2 * n_legs), 2)
    start = decode(state, n_legs)[leg]
    toggle = toggle_back_forward if toggles_back_forward else toggle_up_down
    return leg, start, toggle(start)


def next_state(state: int, action: int, n_legs: int = 2) -> int:
    leg, _, end = leg_move(state, action, n_legs)
    poses = list(decode(state, n_legs))
    poses[leg] = end
    return encode(poses)


def transition_table(n_legs: int = 2) -> tuple[tuple[int, ...], ...]:
    """``delta(s, a)`` for every state and action, as a tuple of tuples (the lab's ``trans``)."""
    return tuple(
        tuple(next_state(state, action, n_legs) for action in range(2 * n_legs))
        for state in range(n_states(n_legs))
    )


TRANS = transition_table(2)
N_STATES = len(TRANS)
N_ACTIONS = len(TRANS[0])
# leg_move of every biped (state, action), looked up on every sim action
LEG_MOVES = tuple(
    tuple(leg_move(state, action) for action in range(N_ACTIONS)) for state in range(N_STATES)
)
# States with a leg on the floor, and the crouches (5, 6, 9, 10), where both legs are up
STANDING_STATES = [s for s in range(N_STATES) if not all_up(s)]
CROUCH_STATES = [s for s in range(N_STATES) if all_up(s)]
# What each action does, by action number (the lab's Table 1)
ACTION_NAMES = ("right up/down", "right back/forward", "left up/down", "left back/forward")


def action_name(action: int, leg_names: Sequence[str] = LEG_NAMES) -> str:
    """Table 1's name of ``action`` (:data:`mjwalker.lab.ACTION_NAMES`), its leg named as
    the body names its table legs (``Layout.leg_names``): the hexapod's a2 is "tripod_b up/down"."""
    leg = action // 2
    return leg_names[leg] + ACTION_NAMES[action].removeprefix(LEG_NAMES[leg])


def describe_state(state: int, leg_names: Sequence[str] = LEG_NAMES) -> str:
    """A state and the pose of each table leg, named by ``leg_names``: "3  (right down&forward,
    left down&back)"."""
    poses = zip(leg_names, decode(state), strict=True)
    return f"{state}  ({', '.join(f'{name} {pose.label}' for name, pose in poses)})"


class Move(enum.Enum):
    """What an action does to the body, read off the poses before and after it."""

    FORWARD_PUSH = "forward push"  # the only down leg sweeps forward -> back: the body moves ahead
    BACKWARD_PUSH = "backward push"  # the only down leg sweeps back -> forward: the body moves back
    FALL = "fall"  # lifting a leg leaves no leg down
    SLIDE = "slide"  # a down leg sweeps while another leg is down too: a foot must slide
    LIFT = "lift"
    LOWER = "lower"
    SWING = "swing"  # an up leg moves back or forward in the air


def classify(state: int, action: int, n_legs: int = 2) -> Move:
    leg, pose, _ = leg_move(state, action, n_legs)
    toggles_back_forward = action % 2
    poses = decode(state, n_legs)
    others_down = sum(not other.up for i, other in enumerate(poses) if i != leg)
    if not toggles_back_forward:
        if pose.up:
            return Move.LOWER
        return Move.LIFT if others_down else Move.FALL
    if pose.up:
        return Move.SWING
    if others_down:
        return Move.SLIDE
    return Move.FORWARD_PUSH if pose.forward else Move.BACKWARD_PUSH


def move_table(n_legs: int = 2) -> tuple[tuple[Move, ...], ...]:
    return tuple(
        tuple(classify(state, action, n_legs) for action in range(2 * n_legs))
        for state in range(n_states(n_legs))
    )


MOVES = move_table(2)


def pairs_of(move: Move) -> list[tuple[int, int]]:
    """Every ``(state, action)`` of the biped that makes ``move``, in state order."""
    return [(s, a) for s in range(N_STATES) for a in range(N_ACTIONS) if MOVES[s][a] is move]


def reward_from_moves(weights: dict[Move, float], n_legs: int = 2) -> np.ndarray:
    """A reward matrix giving ``weights[move]`` to each pair of that move (0 for the others)."""
    return np.array(
        [[weights.get(move, 0.0) for move in row] for row in move_table(n_legs)], dtype=float
    )


REWARDS: dict[str, np.ndarray] = {
    # The lab's suggestion: reward moving forward, penalise falls and moving backward.
    "minimal": reward_from_moves(
        {Move.FORWARD_PUSH: 1.0, Move.FALL: -1.0, Move.BACKWARD_PUSH: -1.0}
    ),
    # Penalising slides too rules out scooting on both feet and leaves the alternating walk.
    "walk": reward_from_moves(
        {Move.FORWARD_PUSH: 1.0, Move.FALL: -1.0, Move.BACKWARD_PUSH: -1.0, Move.SLIDE: -1.0}
    ),
}
DEFAULT_REWARD = "walk"
for _matrix in REWARDS.values():
    _matrix.setflags(write=False)


def rewards(spec: str | Path | object = DEFAULT_REWARD) -> np.ndarray:
    """A 16x4 reward matrix from a preset name, a JSON/CSV file path, or a matrix."""
    if isinstance(spec, str) and spec in REWARDS:
        return REWARDS[spec]
    if isinstance(spec, Path) or (
        isinstance(spec, str) and spec.lower().endswith((".json", ".csv"))
    ):
        from mjwalker.core.files import read_reward_file

        return read_reward_file(spec)
    if isinstance(spec, str):
        raise InvalidArgumentError(
            f"unknown reward preset {spec!r}: use one of {', '.join(sorted(REWARDS))} "
            f"or a .json/.csv file of 16 rows of 4 numbers{validate.did_you_mean(spec, REWARDS)}"
        )
    return validate.matrix(spec, "reward matrix", (N_STATES, N_ACTIONS))


class Environment:
    """The lab's environment: the transition and reward tables behind ``go()``.

    ``go(a)`` performs action ``a`` from the current state and returns ``(next_state, reward)``.
    """

    n_states = N_STATES
    n_actions = N_ACTIONS

    def __init__(self, state: int = 0, rew: str | Path | object = DEFAULT_REWARD):
        self.state = validate.state(state, N_STATES)
        self.trans = TRANS
        self.rew = tuple(tuple(float(r) for r in row) for row in rewards(rew))

    def go(self, a: int) -> tuple[int, float]:
        a = validate.action(a, N_ACTIONS)
        r = self.rew[self.state][a]
        self.state = self.trans[self.state][a]
        return self.state, r
