"""mjwalker: teach a two-legged robot to walk with tabular reinforcement learning, in MuJoCo."""

from mjwalker.clients.registration import register_envs
from mjwalker.clients.render import use_egl_by_default
from mjwalker.core.errors import MjwalkerError
from mjwalker.lab.solvers import gait_cycle, policy_iteration, q_learning, rollout
from mjwalker.lab.table import MOVES, REWARDS, TRANS, Environment, Move, Pose

__all__ = [
    "MOVES",
    "REWARDS",
    "TRANS",
    "Environment",
    "MjwalkerError",
    "Move",
    "Pose",
    "gait_cycle",
    "policy_iteration",
    "q_learning",
    "register_envs",
    "rollout",
]

use_egl_by_default()  # none of the imports above loads mujoco: this is still in time
register_envs()
__version__ = "0.3.0"
