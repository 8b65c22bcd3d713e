"""The Gymnasium environments (mjwalker.clients.envs)."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjwalker.clients.envs
import mjwalker.lab.settings
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import solvers, table

mjwalker.clients.envs.register_envs()
WALK = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


@pytest.fixture
def sim_env():
    env = gym.make(mjwalker.clients.envs.SIM_ID)
    yield env
    env.close()


@pytest.mark.parametrize("env_id", [mjwalker.clients.envs.TABLE_ID, mjwalker.clients.envs.SIM_ID])
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped)
    env.close()


def test_register_envs_is_idempotent():
    mjwalker.clients.envs.register_envs()
    assert gym.spec(mjwalker.clients.envs.TABLE_ID).max_episode_steps == 100
    assert gym.spec(mjwalker.clients.envs.SIM_ID).max_episode_steps == 200


def test_table_p_is_the_transition_and_reward_tables():
    env = gym.make(mjwalker.clients.envs.TABLE_ID).unwrapped
    for s in range(table.N_STATES):
        for a in range(table.N_ACTIONS):
            assert env.P[s][a] == [(1.0, table.TRANS[s][a], table.REWARDS["walk"][s, a], False)]


def test_table_step_follows_p_and_reports_the_move():
    env = gym.make(mjwalker.clients.envs.TABLE_ID, rew="minimal")
    assert env.reset(options={"state": 4}) == (4, {"prob": 1.0})
    state, reward, terminated, truncated, info = env.step(0)
    assert (state, reward, terminated, truncated) == (5, -1.0, False, False)
    assert info == {"move": "fall", "prob": 1.0}


def test_table_ansi_render_shows_the_figure():
    env = gym.make(mjwalker.clients.envs.TABLE_ID, render_mode="ansi")
    env.reset(options={"state": 3})
    text = env.render()
    assert "[==>]" in text
    assert "state 3: right down&forward, left down&back" in text


def test_table_rgb_render_is_an_image():
    env = gym.make(mjwalker.clients.envs.TABLE_ID, render_mode="rgb_array")
    env.reset()
    image = env.render()
    assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
    assert image.min() < image.max()


def test_walk_policy_walks_in_the_sim(sim_env):
    state, info = sim_env.reset(seed=0)
    xs, total = [info["x_position"]], 0.0
    for _ in range(40):
        state, reward, terminated, truncated, info = sim_env.step(WALK[state])
        assert not (terminated or truncated)
        assert info["x_position"] - xs[-1] == pytest.approx(info["reward_forward"], abs=1e-12)
        assert reward == info["reward_forward"] + info["reward_fall"]  # the terms add up
        assert info["expected"] == state and not info["fell"]
        xs.append(info["x_position"])
        total += reward
    assert total > 0
    assert xs[-1] > xs[len(xs) // 2] > xs[0]


def test_a_fall_terminates(sim_env):
    sim_env.reset(options={"state": 4})
    _, reward, terminated, _, info = sim_env.step(0)
    assert terminated and info["fell"] and info["fallen"]
    assert info["expected"] == 5
    assert info["reward_fall"] == -mjwalker.lab.settings.DEFAULT_FALL_PENALTY
    assert reward == info["reward_forward"] + info["reward_fall"]


def test_random_start_states_stand(sim_env):
    starts = {sim_env.reset(seed=seed, options={"state": "random"})[0] for seed in range(20)}
    assert starts <= set(mjwalker.lab.table.STANDING_STATES) and len(starts) > 3
    assert (
        sim_env.reset(seed=7, options={"state": "random"})[0]
        == sim_env.reset(seed=7, options={"state": "random"})[0]
    )


@pytest.mark.parametrize("action", [4, -1, 1.0, "0", True, None, float("nan")])
def test_bad_actions_raise(sim_env, action):
    sim_env.reset()
    with pytest.raises(InvalidArgumentError, match="action"):
        sim_env.unwrapped.step(action)
    table_env = gym.make(mjwalker.clients.envs.TABLE_ID).unwrapped
    table_env.reset(seed=0)
    with pytest.raises(InvalidArgumentError, match="action"):
        table_env.step(action)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"render_mode": "human"},
        {"start_state": 16},
        {"width": 0},
        {"height": 10_000},
        {"camera": "top"},
        {"fall_penalty": float("nan")},
        {"wind": 5.0},
    ],
)
def test_bad_sim_arguments_raise(kwargs):
    with pytest.raises(InvalidArgumentError):
        mjwalker.clients.envs.WalkerSimEnv(**kwargs)


def test_sim_settings_pass_through_to_the_sim():
    env = gym.make(mjwalker.clients.envs.SIM_ID, action_time=0.3, fall_penalty=0.4)
    expected = mjwalker.lab.settings.SimSettings(action_time=0.3, fall_penalty=0.4)
    assert env.unwrapped.sim.settings == expected
    env.reset(options={"state": 4})
    assert env.step(0)[4]["reward_fall"] == -0.4
    env.close()


def test_a_physics_fault_ends_the_episode_on_the_last_good_observation(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    env = gym.make(mjwalker.clients.envs.SIM_ID)
    obs, _ = env.reset(seed=0, options={"state": 1})
    env.unwrapped.sim.data.qvel[:] = np.nan
    obs2, reward, terminated, truncated, info = env.step(1)
    assert terminated and not truncated and reward == 0.0 and obs2 == obs
    assert "mjWARN_BADQVEL" in info["fault"] and env.observation_space.contains(obs2)


def test_sim_rgb_render():
    env = gym.make(mjwalker.clients.envs.SIM_ID, render_mode="rgb_array", width=160, height=120)
    env.reset()
    env.step(2)
    image = env.render()
    env.close()
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    assert image.min() < image.max()


def _vector_run(mode: str, **kwargs) -> list:
    envs = gym.make_vec(mjwalker.clients.envs.SIM_ID, num_envs=3, vectorization_mode=mode, **kwargs)
    observation, info = envs.reset(seed=11, options={"state": 1})
    record = [(observation.tolist(), pickle.dumps(info))]
    for actions in np.random.default_rng(3).integers(4, size=(14, 3)):
        observation, reward, terminated, truncated, info = envs.step(actions)
        record.append(
            (
                observation.tolist(),
                reward.tobytes(),
                terminated.tolist(),
                truncated.tolist(),
                pickle.dumps(info),
            )
        )
    envs.close()
    return record


@pytest.mark.parametrize(
    "kwargs", [{"max_episode_steps": 4}, {"randomise": True, "joint_noise": 0.1}]
)
def test_the_native_vector_env_matches_sync_vector_env(kwargs):
    envs = gym.make_vec(
        mjwalker.clients.envs.SIM_ID, num_envs=2, vectorization_mode="vector_entry_point"
    )
    assert isinstance(envs, gym.vector.VectorEnv)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    envs.close()
    native = _vector_run("vector_entry_point", **kwargs)
    assert native == _vector_run("sync", **kwargs)
    if "max_episode_steps" in kwargs:  # episodes ended, and were reset
        assert sum(any(step[3]) for step in native[1:]) >= 2


def test_the_native_vector_env_is_public_vector_env_api_on_one_batch():
    from mjwalker.physics.batch import WalkerBatch

    envs = gym.make_vec(
        mjwalker.clients.envs.SIM_ID, num_envs=3, vectorization_mode="vector_entry_point", nthread=1
    )
    assert not isinstance(envs, gym.vector.SyncVectorEnv)
    assert isinstance(envs.unwrapped.batch, WalkerBatch) and envs.unwrapped.batch.n == 3
    with pytest.raises(gym.error.ResetNeeded):
        envs.step([0, 0, 0])
    envs.close()
    assert _vector_run("vector_entry_point", nthread=1) == _vector_run("vector_entry_point")


def test_the_native_vector_env_renders_a_frame_per_body_as_sync_does():
    frames = {}
    for mode in ("vector_entry_point", "sync"):
        envs = gym.make_vec(
            mjwalker.clients.envs.SIM_ID,
            num_envs=2,
            vectorization_mode=mode,
            render_mode="rgb_array",
            width=80,
            height=60,
        )
        envs.reset(seed=5)
        envs.step([1, 3])
        frames[mode] = envs.render()
        envs.close()
    native = frames["vector_entry_point"]
    assert isinstance(native, tuple) and len(native) == 2
    assert all(frame.shape == (60, 80, 3) and frame.dtype == np.uint8 for frame in native)
    assert all(np.array_equal(a, b) for a, b in zip(native, frames["sync"], strict=True))
