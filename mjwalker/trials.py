"""Trials of the MuJoCo body against the abstract table: the 64-pair check and continuous walks."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from mjwalker import solvers, table, validate
from mjwalker.sim import SimSettings, WalkerSim

# A gait is measured by walking it continuously, never by adding up probes from rest.
EVALUATION_TRANSITIONS = 80
EVALUATION_START = 1  # the first state of the table's walk gait


@dataclass(frozen=True)
class CheckRow:
    state: int
    action: int
    move: table.Move
    expected: int
    sim: int
    dx: float
    fell: bool

    def summary(self) -> dict:
        """The row for JSON: the move by its name."""
        return {**asdict(self), "move": self.move.value}


def check(sim: WalkerSim) -> list[CheckRow]:
    """Reset into every state, take every action once, and compare the sim with the table."""
    rows = []
    for state in range(table.N_STATES):
        for action in range(table.N_ACTIONS):
            sim.reset(state)
            sim.go(action)
            moved = sim.last
            rows.append(
                CheckRow(
                    state,
                    action,
                    table.classify(state, action),
                    moved.expected,
                    moved.next_state,
                    moved.dx,
                    moved.fell,
                )
            )
    return rows


def agreement(rows: list[CheckRow]) -> int:
    """How many rows' sim next state is the table's."""
    return sum(row.sim == row.expected for row in rows)


@dataclass(frozen=True)
class WalkReport:
    transitions: int
    agree: int  # transitions whose sim next state matched the table
    falls: int
    forward_pushes: int
    distance: float  # m
    sim_time: float  # s
    states: list[int]
    actions: list[int]
    dx: list[float]

    @property
    def speed(self) -> float:
        """m/s of sim time."""
        return self.distance / self.sim_time

    @property
    def distance_per_push(self) -> float:
        return self.distance / self.forward_pushes if self.forward_pushes else float("nan")

    def summary(self) -> dict:
        payload = asdict(self)
        payload.update(speed=self.speed, distance_per_push=self.distance_per_push)
        return payload


def transitions_for(policy: np.ndarray, start: int, cycles: int) -> int:
    """How many actions ``cycles`` gait cycles of ``policy`` take on the table, from ``start``."""
    gait = solvers.gait_cycle(policy, table.TRANS, start)
    return len(gait.prefix) + validate.positive_int(cycles, "cycles") * len(gait.cycle)


def walk(sim: WalkerSim, policy: object, transitions: int, start: int | None = None) -> WalkReport:
    """Run ``policy`` in the sim without resets, acting on the sim's own discretised state."""
    policy = validate.policy(policy)
    state = sim.reset(start)
    x0 = sim.body.torso_x()
    t0 = sim.data.time
    states, actions, dxs = [state], [], []
    agree = falls = pushes = 0
    for _ in range(validate.positive_int(transitions, "transitions")):
        action = int(policy[state])
        pushes += table.classify(state, action) is table.Move.FORWARD_PUSH
        state, _ = sim.go(action)
        agree += state == sim.last.expected
        falls += sim.last.fell
        states.append(state)
        actions.append(action)
        dxs.append(sim.last.dx)
    return WalkReport(
        transitions=len(actions),
        agree=agree,
        falls=falls,
        forward_pushes=pushes,
        distance=sim.body.torso_x() - x0,
        sim_time=sim.data.time - t0,
        states=states,
        actions=actions,
        dx=dxs,
    )


def walk_cycles(sim: WalkerSim, policy: object, cycles: int, start: int) -> WalkReport:
    """Walk ``cycles`` gait cycles of ``policy`` (counted on the table) from ``start``."""
    return walk(sim, policy, transitions_for(policy, start, cycles), start)


def table_walk_policy() -> np.ndarray:
    """The hand-designed reference: policy iteration on the "walk" preset, gamma 0.9."""
    return solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


def measure_gait(
    policy: object, settings: SimSettings | None = None, seed: int | None = 0
) -> WalkReport:
    """Walk ``policy`` EVALUATION_TRANSITIONS actions from EVALUATION_START in a fresh sim
    (seeded with ``seed``, so that gaits are compared under the same reading noise)."""
    sim = WalkerSim(settings=settings, seed=seed)
    return walk(sim, policy, EVALUATION_TRANSITIONS, EVALUATION_START)


class GaitCache:
    """:func:`measure_gait` remembered by the path a policy takes on the table: the sim follows
    the table (100% agreement in the soak), so policies that differ only in states off that path
    walk the same. For searches that walk thousands of policies."""

    def __init__(self, settings: SimSettings | None = None):
        self.settings = settings
        self._walks: dict[tuple[int, ...], WalkReport] = {}

    def __len__(self) -> int:
        return len(self._walks)

    def measure(self, policy: object) -> WalkReport:
        path = tuple(solvers.rollout(policy, table.TRANS, EVALUATION_START, 24))
        if path not in self._walks:
            self._walks[path] = measure_gait(policy, self.settings)
        return self._walks[path]
