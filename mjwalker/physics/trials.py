"""Trials of the MuJoCo body against the abstract table: the 64-pair check and continuous walks."""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np

from mjwalker.bodies import registry
from mjwalker.core import validate
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import EVALUATION_STEPS, GAMMA, WALK_START, SimSettings
from mjwalker.physics.action import Transition
from mjwalker.physics.sim import WalkerSim

# m: a walk that gets less far forward than this went nowhere, and has no cost of transport
NO_FORWARD_MOTION = 1e-3


@dataclass(frozen=True)
class CheckRow:
    """One (state, action) taken from rest, against the table."""

    state: int
    action: int
    move: table.Move
    expected: int  # the table's next state
    next_state: int  # the sim's
    dx: float  # m
    fell: bool
    reward: float
    energy: float  # J
    flight: float  # fraction of the action's physics steps in the air
    peak_accel: float  # m/s^2
    slip: tuple[float, ...]  # m, right, left (each foot)
    # The free body's, after the action (0 on the biped's rail):
    # mjwalker.physics.action.Transition's
    y_position: float = 0.0  # m, sideways
    roll: float = 0.0  # rad
    pitch: float = 0.0  # rad
    yaw: float = 0.0  # rad
    tilt: float = 0.0  # rad
    split: bool = False  # a tripod's legs ended in different poses

    @property
    def agrees(self) -> bool:
        """The sim reached the table's next state (every leg of each tripod in its pose)."""
        return self.next_state == self.expected and not self.split

    @classmethod
    def of(cls, moved: Transition, n_legs: int = 2) -> CheckRow:
        state, action = moved.state, moved.action
        return cls(
            state,
            action,
            table.classify(state, action, n_legs),
            moved.expected,
            moved.next_state,
            moved.dx,
            moved.fell,
            moved.reward,
            moved.energy,
            moved.flight,
            moved.peak_accel,
            moved.slip,
            moved.y_position,
            moved.roll,
            moved.pitch,
            moved.yaw,
            moved.tilt,
            moved.split,
        )

    def summary(self) -> dict:
        """The row for JSON: the move by its name."""
        return {**asdict(self), "move": self.move.value, "slip": list(self.slip)}


def check(walker: WalkerSim) -> list[CheckRow]:
    """Reset into every state, take every action once, and compare the sim with the table."""
    rows = []
    for state in range(table.N_STATES):
        for action in range(table.N_ACTIONS):
            walker.reset(state)
            walker.go(action)
            rows.append(CheckRow.of(walker.last))
    return rows


def agreement(rows: list[CheckRow]) -> int:
    """How many rows' sim next state is the table's."""
    return sum(row.agrees for row in rows)


def falls_as_table(rows: list[CheckRow]) -> bool:
    """Whether exactly the table's fall pairs fell."""
    fell = {(row.state, row.action) for row in rows if row.fell}
    return fell == set(table.pairs_of(table.Move.FALL))


class Pace:
    """A walk's speed and distance per forward push, from its ``distance`` (m), ``sim_time``
    (s) and ``forward_pushes``."""

    distance: float
    sim_time: float
    forward_pushes: int

    @property
    def speed(self) -> float:
        """m/s of sim time."""
        return self.distance / self.sim_time

    @property
    def distance_per_push(self) -> float:
        return self.distance / self.forward_pushes if self.forward_pushes else float("nan")


@dataclass(frozen=True)
class WalkReport(Pace):
    steps: int  # actions taken
    agree: int  # transitions whose sim next state matched the table
    falls: int
    forward_pushes: int
    distance: float  # m
    sim_time: float  # s
    states: list[int]
    actions: list[int]
    dx: list[float]
    energy: list[float]  # J, each action's positive actuator work
    flight: list[float]  # each action's fraction of physics steps in the air
    peak_accel: list[float]  # m/s^2, each action's
    slip: list[tuple[float, float]]  # m, each action's contact-point slip, right and left
    weight: float  # N, the body's mass times gravity
    # The free body's (0 on the biped's rail), from the readings after each action
    sideways: float = 0.0  # m, the torso's sideways displacement over the walk, + left
    yaw: float = 0.0  # rad, its heading at the end, + left
    tilt_max: float = 0.0  # rad, its largest tilt after an action

    @property
    def cost_of_transport(self) -> float:
        """Positive actuator work per weight and distance, E / (m g d): dimensionless; inf when
        the body did not move forward (by :data:`NO_FORWARD_MOTION` or more; reports write
        :func:`mjwalker.lab.gaits.transport_text`)."""
        if self.distance < NO_FORWARD_MOTION:
            return math.inf
        return sum(self.energy) / (self.weight * self.distance)

    @property
    def flight_fraction(self) -> float:
        """The fraction of the walk's physics steps in the air (every action has as many)."""
        return float(np.mean(self.flight)) if self.flight else 0.0

    @property
    def peak(self) -> float:
        """m/s^2, the torso's largest acceleration over the walk."""
        return max(self.peak_accel, default=0.0)

    def summary(self) -> dict:
        payload = asdict(self)
        payload.update(
            speed=self.speed,
            distance_per_push=self.distance_per_push,
            cost_of_transport=self.cost_of_transport,
            flight_fraction=self.flight_fraction,
            peak=self.peak,
        )
        return payload


def steps_for(policy: np.ndarray, start: int, cycles: int) -> int:
    """How many actions ``cycles`` gait cycles of ``policy`` take on the table, from ``start``."""
    gait = solvers.gait_cycle(policy, table.TRANS, start)
    return len(gait.prefix) + cycles * len(gait.cycle)


def walk(walker: WalkerSim, policy: object, steps: int, start: int | None = None) -> WalkReport:
    """Run ``policy`` in the sim for ``steps`` actions without resets, acting on the sim's own
    discretised state."""
    policy = validate.policy(policy, walker.n_states, walker.n_actions)
    steps = validate.positive_int(steps, "steps")
    return _walk(walker, policy, steps, start)


def _walk(walker: WalkerSim, policy: np.ndarray, steps: int, start: int | None) -> WalkReport:
    state = walker.reset(start)
    x0, y0, t0 = walker.body.x_position(), walker.body.y_position(), walker.data.time
    states, actions, moved = [state], [], []
    agree = falls = pushes = 0
    for _ in range(steps):
        action = int(policy[state])
        pushes += walker.layout.moves[state][action] is table.Move.FORWARD_PUSH
        state, _ = walker.go(action)
        agree += state == walker.last.expected and not walker.last.split
        falls += walker.last.fell
        states.append(state)
        actions.append(action)
        moved.append(walker.last)
    return WalkReport(
        steps=len(actions),
        agree=agree,
        falls=falls,
        forward_pushes=pushes,
        distance=walker.body.x_position() - x0,
        sim_time=walker.data.time - t0,
        states=states,
        actions=actions,
        dx=[m.dx for m in moved],
        energy=[m.energy for m in moved],
        flight=[m.flight for m in moved],
        peak_accel=[m.peak_accel for m in moved],
        slip=[m.slip for m in moved],
        weight=walker.weight,
        sideways=walker.body.y_position() - y0,
        yaw=walker.body.orientation()[2],
        tilt_max=max((m.tilt for m in moved), default=0.0),
    )


def walk_cycles(walker: WalkerSim, policy: object, cycles: int, start: int) -> WalkReport:
    """Walk ``cycles`` gait cycles of ``policy`` (counted on the table) from ``start``."""
    policy = validate.policy(policy)
    cycles = validate.positive_int(cycles, "cycles")
    return _walk(walker, policy, steps_for(policy, start, cycles), start)


def table_walk_policy() -> np.ndarray:
    """The hand-designed reference: policy iteration on the "walk" preset at the lab's gamma."""
    return solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], GAMMA).policy


def measure_gait(
    policy: object,
    settings: SimSettings | None = None,
    seed: int | None = 0,
    steps: int = EVALUATION_STEPS,
) -> WalkReport:
    """Walk ``policy`` ``steps`` actions from WALK_START in a fresh sim (seeded with ``seed``, so
    that gaits are compared under the same reading noise)."""
    return walk(WalkerSim(settings=settings, seed=seed), policy, steps, WALK_START)


def table_walk(settings: SimSettings | None = None, steps: int = EVALUATION_STEPS) -> WalkReport:
    """:func:`measure_gait` of the table's walk gait: the reference that learnt gaits are set
    against. A fresh sim walks it bit for bit the same each time, so it is walked once a process
    for each settings and length, unless the body is a pose map file of the user's (which may
    change). Shared: treat it as read-only."""
    if settings is not None and str(settings.body) not in registry.names():
        return measure_gait(table_walk_policy(), settings, steps=steps)
    return _table_walk(settings, steps)


@functools.lru_cache(maxsize=64)
def _table_walk(settings: SimSettings | None, steps: int) -> WalkReport:
    return measure_gait(table_walk_policy(), settings, steps=steps)


class GaitCache:
    """:func:`measure_gait` remembered by the path a policy takes on the table: the sim follows
    the table (100% agreement in the soak), so policies that differ only in states off that path
    walk the same. For searches that walk thousands of policies."""

    def __init__(self, settings: SimSettings | None = None, steps: int = EVALUATION_STEPS):
        self.settings, self.steps = settings, steps
        self._walks: dict[tuple[int, ...], WalkReport] = {}

    def __len__(self) -> int:
        return len(self._walks)

    def measure(self, policy: object) -> WalkReport:
        path = tuple(solvers.rollout(policy, table.TRANS, WALK_START, 24))
        if path not in self._walks:
            self._walks[path] = measure_gait(policy, self.settings, steps=self.steps)
        return self._walks[path]
