"""Third-party clients of the environments: copies, threads, vector envs, shimmy."""

import copy
import os
import pickle
import subprocess
import sys
import textwrap
import threading

import gymnasium as gym
import numpy as np
import pytest

import mjwalker.clients.dm
import mjwalker.clients.envs
import mjwalker.lab.settings
import mjwalker.physics.sim
from mjwalker.lab import solvers, table

WALK = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy
ACTIONS = [1, 3, 0, 1, 0, 2, 3, 2]


def rendering_env():
    return gym.make(mjwalker.clients.envs.SIM_ID, render_mode="rgb_array", width=96, height=72)


def test_the_renderer_is_made_on_the_first_render():
    env = rendering_env()
    assert env.unwrapped._renderer._renderer is None
    env.reset(seed=0)
    env.step(1)
    assert env.unwrapped._renderer._renderer is None
    assert env.render().shape == (72, 96, 3)
    assert env.unwrapped._renderer._renderer is not None
    env.close()


@pytest.mark.parametrize("clone", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))])
def test_a_rendering_env_copies_and_the_copy_steps_and_renders_identically(clone):
    env = rendering_env()
    env.reset(seed=0, options={"state": 1})
    env.step(1)
    env.render()  # a live GL renderer is in the env now
    twin = clone(env)
    for action in ACTIONS:
        assert twin.step(action) == env.step(action)
    assert np.array_equal(twin.render(), env.render())
    twin.close()
    env.close()


def test_rendering_works_from_any_thread():
    env = rendering_env()
    env.reset(seed=0)
    env.step(3)
    frames = [env.render()]
    worker = threading.Thread(target=lambda: frames.append(env.render()))
    worker.start()
    worker.join()
    frames.append(env.render())
    env.close()
    assert len(frames) == 3 and frames[0].min() < frames[0].max()
    assert all(np.array_equal(frame, frames[0]) for frame in frames)


VECTOR_SCRIPT = textwrap.dedent(
    """
    import sys

    import gymnasium as gym
    import numpy as np

    import mjwalker  # noqa: F401  (registers the ids)

    if __name__ == "__main__":
        envs = gym.make_vec(
            "mjwalker/WalkerSim-v0",
            num_envs=2,
            vectorization_mode="async",
            render_mode="rgb_array",
            vector_kwargs={"context": sys.argv[1]},
            width=64,
            height=48,
        )
        envs.reset(seed=0)
        for action in ([1, 3], [3, 1]):
            observations, *_ = envs.step(np.array(action))
        frames = envs.render()
        envs.close()
        print(observations.tolist(), [frame.shape for frame in frames], frames[0].std() > 0)
    """
)


@pytest.mark.parametrize("start_method", ["fork", "spawn", "forkserver"])
def test_async_vector_envs_step_and_render_with_every_start_method(tmp_path, start_method):
    script = tmp_path / "vector.py"
    script.write_text(VECTOR_SCRIPT)
    # the timeout catches the hang of a GL context made before the workers start
    done = subprocess.run(
        [sys.executable, str(script), start_method],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert done.stdout.strip() == "[15, 15] [(48, 64, 3), (48, 64, 3)] True"


def test_the_dm_env_works_under_shimmys_dm_control_wrapper():
    from shimmy.dm_control_compatibility import DmControlCompatibilityV0

    env = DmControlCompatibilityV0(mjwalker.clients.dm.load(seed=0, time_limit=12))
    # What the wrapper does, not how it spells it (Shimmy 2.1 made the space Discrete(4, int32)):
    # four actions, 0..3, each of which it takes.
    space = env.action_space
    assert isinstance(space, gym.spaces.Discrete) and (space.n, space.start) == (4, 0)
    assert [action for action in range(-2, 7) if space.contains(action)] == [0, 1, 2, 3]
    assert env.dt == pytest.approx(mjwalker.lab.settings.DEFAULT_ACTION_TIME)
    observation, _ = env.reset(seed=0)
    rewards = []
    terminated = truncated = False
    while not (terminated or truncated):
        assert env.observation_space.contains(observation)
        action = WALK[int(observation["state"])]
        observation, reward, terminated, truncated, _ = env.step(action)
        rewards.append(reward)
    env.close()
    assert (len(rewards), terminated, truncated) == (12, False, True)
    walker = mjwalker.physics.sim.WalkerSim()
    assert rewards == [walker.go(WALK[walker.state])[1] for _ in rewards]


def test_a_fall_terminates_under_shimmys_wrapper():
    from shimmy.dm_control_compatibility import DmControlCompatibilityV0

    env = DmControlCompatibilityV0(mjwalker.clients.dm.load(start_state=4))
    env.reset(seed=0)
    observation, reward, terminated, truncated, _ = env.step(0)
    assert terminated and not truncated and int(observation["state"]) == 5 and reward < 0
    env.close()


def test_without_a_gl_backend_render_fails_with_one_line_saying_why():
    code = (
        "import gymnasium as gym, mjwalker\n"
        "env = gym.make('mjwalker/WalkerSim-v0', render_mode='rgb_array', width=64, height=48)\n"
        "env.reset()\n"
        "try:\n"
        "    env.render()\n"
        "except mjwalker.MjwalkerError as error:\n"
        "    print(error)\n"
    )
    environment = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    environment["MUJOCO_GL"] = "glfw"  # a window backend with no display to open a window on
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, check=True
    )
    (line,) = done.stdout.splitlines()
    assert "cannot create an OpenGL context with MUJOCO_GL=glfw" in line and "egl" in line
