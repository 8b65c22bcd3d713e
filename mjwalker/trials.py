"""Trials of the MuJoCo body against the abstract table: the 64-pair check and continuous walks."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from mjwalker import solvers, table, validate
from mjwalker.sim import DEFAULT_ACTION_TIME, WalkerSim

# A gait is measured by walking it continuously, never by adding up probes from rest.
EVALUATION_TRANSITIONS = 80
EVALUATION_START = 1  # the first state of the table's walk gait


@dataclass(frozen=True)
class CheckRow:
    state: int
    action: int
    move: str
    expected: int
    sim: int
    dx: float
    fell: bool


def check(sim: WalkerSim) -> list[CheckRow]:
    """Reset into every state, take every action once, and compare the sim with the table."""
    rows = []
    for state in range(table.N_STATES):
        for action in range(table.N_ACTIONS):
            sim.reset(state)
            next_state, _ = sim.go(action)
            rows.append(
                CheckRow(
                    state,
                    action,
                    table.classify(state, action).value,
                    table.TRANS[state][action],
                    next_state,
                    sim.info["dx"],
                    sim.info["fell"],
                )
            )
    return rows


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
        agree += state == sim.info["expected"]
        falls += sim.info["fell"]
        states.append(state)
        actions.append(action)
        dxs.append(sim.info["dx"])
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


def table_walk_policy() -> np.ndarray:
    """The hand-designed reference: policy iteration on the "walk" preset, gamma 0.9."""
    return solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


def measure_gait(policy: object, action_time: float = DEFAULT_ACTION_TIME) -> WalkReport:
    """Walk ``policy`` EVALUATION_TRANSITIONS actions from EVALUATION_START in a fresh sim."""
    sim = WalkerSim(action_time=action_time)
    return walk(sim, policy, EVALUATION_TRANSITIONS, EVALUATION_START)
