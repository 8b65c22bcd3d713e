"""Tabular solvers: policy iteration (the lab's eq. 4) and Q-learning (eq. 6, epsilon-greedy).

Both work on any number of states and actions; Q-learning sees its environment only through
``env.state`` and ``env.go(a) -> (state, reward)``, so the abstract table and the MuJoCo sim are
interchangeable. This module gathers the solvers' public names; they are defined in
:mod:`~mjwalker.lab.planning` (policy iteration, exact values), :mod:`~mjwalker.lab.qlearning`
(Q-learning on one environment), :mod:`~mjwalker.lab.qbatch` (on many bodies at once) and
:mod:`~mjwalker.lab.cycles` (rollouts and gait cycles).
"""

from mjwalker.lab.cycles import Gait, gait_cycle, rollout
from mjwalker.lab.planning import (
    MDP,
    TIE_TOLERANCE,
    Solution,
    evaluate,
    greedy,
    policy_iteration,
)
from mjwalker.lab.qbatch import q_learning_batch, q_learning_each
from mjwalker.lab.qlearning import (
    CURVE_POINTS,
    TRACE_STEPS,
    QLearningResult,
    SupportsBatchGo,
    SupportsGo,
    epsilon_greedy,
    q_learning,
    q_update,
)

__all__ = [
    "CURVE_POINTS",
    "MDP",
    "TIE_TOLERANCE",
    "TRACE_STEPS",
    "Gait",
    "QLearningResult",
    "Solution",
    "SupportsBatchGo",
    "SupportsGo",
    "epsilon_greedy",
    "evaluate",
    "gait_cycle",
    "greedy",
    "policy_iteration",
    "q_learning",
    "q_learning_batch",
    "q_learning_each",
    "q_update",
    "rollout",
]
