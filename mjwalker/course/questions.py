"""The lab's five questions: what each asks of the student's code (a probe of
:mod:`mjwalker.course.sandbox`) and how its answer is scored, the walk in physics included."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mjwalker.course.scoring import (
    GAMMAS,
    WORTH,
    Score,
    convergence_runs,
    epsilon_runs,
    matrix,
    random_rewards,
    score_convergence,
    score_epsilon,
    score_policy_iteration,
    score_reward,
    solve,
)
from mjwalker.lab import gaits, solvers, table
from mjwalker.lab.settings import EVALUATION_STEPS, WALK_START
from mjwalker.physics import fidelity, trials
from mjwalker.physics.sim import WalkerSim

SPEED_SHARE = 0.9  # of the table's walk, in physics


def score_walk(policy: np.ndarray | None, source: str) -> Score:
    """Q4, 2 points: does the policy walk in physics, as fast as the table's gait, never falling,
    and soundly (feet on the floor, no violent accelerations)?"""
    if policy is None:
        return Score.zero("q4 physics", f"no policy to walk: {source}")
    walker = WalkerSim(seed=0)
    walked = trials.walk(walker, policy, EVALUATION_STEPS, WALK_START)
    share = walked.speed / trials.table_walk().speed
    name = gaits.gait_name(solvers.gait_cycle(policy, table.TRANS, WALK_START))
    if share < SPEED_SHARE:
        return Score.zero(
            "q4 physics",
            f"{source}: {name} moves at {share:.2f}x the speed of the table's gait in physics "
            f"(it needs {SPEED_SHARE:g}x before its falls and soundness count)",
        )
    score = Score("q4 physics")
    score.award(1, 1, "")
    score.award(
        0.5 if not walked.falls else 0,
        0.5,
        f"{source}: it fell {walked.falls} times in {EVALUATION_STEPS} actions",
    )
    sound = fidelity.sound(walked.flight_fraction, walked.peak, walker)
    score.award(
        0.5 if sound else 0,
        0.5,
        f"{source}: unsound: in the air {walked.flight_fraction:.1%} of the time, "
        f"peak {walked.peak:.1f} m/s^2",
    )
    return score


def _reward_of(outputs: dict) -> tuple[np.ndarray | None, float]:
    return matrix(outputs["reward"], (16, 4)), outputs["gamma"]


def _tables(outputs: dict) -> list[np.ndarray | None]:
    return [matrix(q, (16, 4)) for q in outputs["q"]]


def _walk_of_reward(outputs: dict) -> Score:
    policy, problem = solve(*_reward_of(outputs))
    return score_walk(policy, problem or "the policy of your reward")


@dataclass(frozen=True)
class Question:
    """One question: what to ask of the student's code (a probe of
    :mod:`mjwalker.course.sandbox`, with arguments drawn from the rewards' seed) and how to score
    what it gave back."""

    name: str
    probe: str
    args: Callable[[int], dict]
    score: Callable[[dict, int], Score]


QUESTIONS = [
    Question(
        "q1 reward",
        "reward",
        lambda seed: {},
        lambda outputs, seed: score_reward(*_reward_of(outputs)),
    ),
    Question(
        "q2 policy iteration",
        "policy_iteration",
        lambda seed: {
            "rewards": [r.tolist() for r in random_rewards(seed)],
            "gammas": list(GAMMAS),
        },
        lambda outputs, seed: score_policy_iteration(
            outputs["solved"], random_rewards(seed), GAMMAS
        ),
    ),
    Question(
        "q3 Q-learning",
        "q_learning",
        lambda seed: {"runs": convergence_runs()},
        lambda outputs, seed: score_convergence(_tables(outputs)),
    ),
    Question(
        "q4 physics", "reward", lambda seed: {}, lambda outputs, seed: _walk_of_reward(outputs)
    ),
    Question(
        "q5 epsilon",
        "q_learning",
        lambda seed: {"runs": epsilon_runs(), "answer": True},
        lambda outputs, seed: score_epsilon(_tables(outputs), outputs["answer"]),
    ),
]
assert [q.name for q in QUESTIONS] == list(WORTH)
