"""How each of the lab's questions is scored, from what a student's code returned.

Each ``score_*`` function takes plain data (the matrices and tables a student's function gave
back, already out of the student's process) and returns a :class:`Score`: points, the most
points, and a line for each point lost; physics is scored in :mod:`mjwalker.course.questions`,
which pairs each question with what the student's code is asked. The autograder
(:mod:`mjwalker.course.grading`) and the tests in a student's kit (:mod:`mjwalker.course.checks`)
score with these same functions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import GAMMA, WALK_START

WALK = table.REWARDS["walk"]  # what a gait earns is measured with the walk preset's reward
WALK_RATE = solvers.gait_cycle(
    solvers.policy_iteration(table.TRANS, WALK, GAMMA).policy, table.TRANS, WALK_START, WALK
).reward_per_step
UNSOUND = {table.Move.FALL, table.Move.BACKWARD_PUSH, table.Move.SLIDE}

HIDDEN_SEED = 2431  # the grader's hidden rewards' seed: a teacher sets another (--hidden-seed)
EPSILON_KEY = "b"  # the epsilon question's answer (its choices are in the reference notebook)
EPSILONS = (0.0, 0.3)  # the question's two learners
Q_STEPS, Q_ETA = 10_000, 0.5  # the lab's budget for Q-learning on the table


# The lab's questions and what each is worth: ten points in all.
WORTH = {
    "q1 reward": 2.0,  # does policy iteration on the student's reward walk?
    "q2 policy iteration": 3.0,  # is their policy iteration optimal on rewards it never saw?
    "q3 Q-learning": 2.0,  # does their Q-learning, seeded, learn the walk on the table?
    "q4 physics": 2.0,  # does the policy walk in physics: speed, falls, soundness?
    "q5 epsilon": 1.0,  # what happens without epsilon-greedy?
}


@dataclass
class Score:
    question: str
    points: float = 0.0
    out_of: float = 0.0
    lost: list[str] = field(default_factory=list)

    def award(self, points: float, worth: float, reason: str) -> None:
        """Add ``points`` of ``worth``; a shortfall is explained by ``reason``."""
        self.points += points
        self.out_of += worth
        if points < worth:
            self.lost.append(f"-{worth - points:g}: {reason}")

    @classmethod
    def zero(cls, question: str, reason: str) -> Score:
        """No points for ``question``, for ``reason``."""
        score = cls(question)
        score.award(0.0, WORTH[question], reason)
        return score


def matrix(values: list | None, shape: tuple[int, ...]) -> np.ndarray | None:
    """A student's returned numbers as an array, or None if any is missing or not finite."""
    if values is None or any(v is None for v in values):
        return None
    return np.array(values, dtype=float).reshape(shape)


def walks_from(policy: np.ndarray, start: int) -> bool:
    """Whether ``policy`` ends in a gait as good as the table's walk, with no unsound move."""
    gait = solvers.gait_cycle(policy, table.TRANS, start, WALK)
    moves = {table.classify(s, a) for s, a in zip(gait.cycle, gait.actions, strict=True)}
    return bool(np.isclose(gait.reward_per_step, WALK_RATE)) and not moves & UNSOUND


def solve(rew: np.ndarray | None, gamma: float) -> tuple[np.ndarray | None, str]:
    """The reference's policy for a student's reward and GAMMA, or None and why there is none."""
    if rew is None:
        return None, "reward() gave no 16x4 matrix of finite numbers"
    try:
        return solvers.policy_iteration(table.TRANS, rew, gamma).policy, ""
    except InvalidArgumentError as error:
        return None, f"reward() and GAMMA: {error}"


def score_reward(rew: np.ndarray | None, gamma: float) -> Score:
    """Q1, 2 points: does policy iteration on the reward walk from every state?"""
    policy, problem = solve(rew, gamma)
    if policy is None:
        return Score.zero("q1 reward", problem)
    score = Score("q1 reward")
    walking = sum(walks_from(policy, s) for s in range(table.N_STATES))
    score.award(
        2 * walking / table.N_STATES,
        2,
        f"policy iteration on it walks the table's gait from {walking} of 16 states",
    )
    return score


GAMMAS = (0.9, 0.5, 0.95, 0.8, 0.99)  # policy iteration is checked at each, on a reward of its own


def random_rewards(seed: int) -> list[np.ndarray]:
    """A reward for each of GAMMAS, drawn from ``seed``: small integers, dense, so that the
    policy and the values are not those of any preset."""
    rng = np.random.default_rng(seed)
    shape = (table.N_STATES, table.N_ACTIONS)
    return [rng.integers(-2, 3, size=shape).astype(float) for _ in GAMMAS]


def score_policy_iteration(
    solved: list[dict], rewards: list[np.ndarray], gammas: list[float]
) -> Score:
    """Q2, 3 points: is the student's policy iteration optimal on rewards it has not seen?"""
    score = Score("q2 policy iteration")
    worth = 3 / len(rewards)
    for number, (answer, rew, gamma) in enumerate(zip(solved, rewards, gammas, strict=True), 1):
        policy, value = matrix(answer["policy"], (16,)), matrix(answer["value"], (16,))
        best = solvers.policy_iteration(table.TRANS, rew, gamma).value
        reason = _policy_iteration_error(policy, value, best, rew, gamma)
        score.award(0 if reason else worth, worth, f"hidden reward {number}: {reason}")
    return score


def _policy_iteration_error(policy, value, best, rew, gamma) -> str | None:
    if policy is None or value is None:
        return "no policy and value of 16 finite numbers"
    if not np.array_equal(policy, np.round(policy)) or not ((policy >= 0) & (policy < 4)).all():
        return "the policy is not an action 0..3 in every state"
    tolerance = 1e-3 * max(1.0, float(np.abs(best).max()))
    achieved = solvers.evaluate(policy.astype(int), table.TRANS, rew, gamma)
    if not np.allclose(achieved, best, atol=tolerance):
        worst = int(np.argmax(best - achieved))
        return (
            f"the policy is not optimal (state {worst} earns {achieved[worst]:.4g}, "
            f"optimal {best[worst]:.4g})"
        )
    if not np.allclose(value, best, atol=tolerance):
        worst = int(np.argmax(np.abs(value - best)))
        return f"the values are off (V({worst}) = {value[worst]:.4g}, should be {best[worst]:.4g})"
    return None


def q_runs(epsilon: float, seeds: range) -> list[dict]:
    return [
        {"steps": Q_STEPS, "eta": Q_ETA, "gamma": GAMMA, "epsilon": epsilon, "seed": seed}
        for seed in seeds
    ]


CONVERGENCE_SEEDS = range(5)


def convergence_runs() -> list[dict]:
    """Q3's runs: five seeds at epsilon 0.3, then the first seed again."""
    runs = q_runs(EPSILONS[1], CONVERGENCE_SEEDS)
    return [*runs, runs[0]]


def finds_the_walk(q: np.ndarray | None) -> bool:
    return q is not None and walks_from(solvers.greedy(q), 0)


def score_convergence(tables: list[np.ndarray | None]) -> Score:
    """Q3, 2 points: does Q-learning, seeded, learn the walk on the table, and repeat itself?"""
    score = Score("q3 Q-learning")
    *runs, again = tables
    found = sum(map(finds_the_walk, runs))
    score.award(
        1.5 * found / len(runs),
        1.5,
        f"{found} of {len(runs)} seeded runs learn the walk (greedy from state 0)",
    )
    repeats = runs[0] is not None and again is not None and np.array_equal(runs[0], again)
    score.award(0.5 if repeats else 0, 0.5, "the same seed gave a different Q: seed the rng")
    return score


EPSILON_SEEDS = range(10)


def epsilon_runs() -> list[dict]:
    """Q5's runs: ten seeds without exploration, then ten with."""
    return [run for epsilon in EPSILONS for run in q_runs(epsilon, EPSILON_SEEDS)]


def score_epsilon(tables: list[np.ndarray | None], answer: str | None) -> Score:
    """Q5, 1 point: the lab's "what happens if you don't [explore]?", answered and shown."""
    score = Score("q5 epsilon")
    greedy, exploring = (
        sum(map(finds_the_walk, tables[i * len(EPSILON_SEEDS) : (i + 1) * len(EPSILON_SEEDS)]))
        for i in range(len(EPSILONS))
    )
    shown = exploring > greedy
    score.award(
        0.5 if shown else 0,
        0.5,
        f"your learner found the walk {greedy}/10 times with epsilon 0 and {exploring}/10 "
        "with 0.3: exploring should find it more often",
    )
    given = (answer or "").strip().lower()
    score.award(
        0.5 if given == EPSILON_KEY else 0,
        0.5,
        f"EPSILON_ANSWER is {given or 'empty'!r}, not the answer",
    )
    return score
