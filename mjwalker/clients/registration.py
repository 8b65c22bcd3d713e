"""Gymnasium registration of mjwalker's environments; imports neither mujoco nor the envs."""

import gymnasium as gym

TABLE_ID = "mjwalker/WalkerTable-v0"
SIM_ID = "mjwalker/WalkerSim-v0"


def register_envs() -> None:
    """Register both environments with Gymnasium; ids already registered are left as they are."""
    for env_id, entry_point, vector_entry_point, max_episode_steps in (
        (TABLE_ID, "mjwalker.clients.envs:WalkerTableEnv", None, 100),
        (
            SIM_ID,
            "mjwalker.clients.envs:WalkerSimEnv",
            "mjwalker.clients.vector_env:WalkerSimVectorEnv",
            200,
        ),
    ):
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point=entry_point,
                vector_entry_point=vector_entry_point,
                max_episode_steps=max_episode_steps,
            )
