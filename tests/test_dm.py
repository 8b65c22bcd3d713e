"""The dm_env environment (mjwalker.clients.dm)."""

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

import mjwalker.clients.dm
import mjwalker.clients.envs
from mjwalker.bodies.biped import BIPED
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import settings, solvers, table
from mjwalker.physics import sim

WALK = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


class WalkEnvironmentTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return mjwalker.clients.dm.load(seed=0)

    def make_action_sequence(self):
        for _ in range(mjwalker.clients.dm.DEFAULT_TIME_LIMIT):  # the walk: ends at the time limit
            yield np.int32(WALK[self.environment.physics.state()])
        yield from (0, 2, 0)  # the reset step ignores its action; then lift both legs: a fall


def run_episode(env, policy):
    timestep, steps = env.reset(), []
    while not timestep.last():
        timestep = env.step(policy[int(timestep.observation["state"])])
        steps.append(timestep)
    return steps


def test_walk_policy_walks_to_the_time_limit_like_walker_sim():
    steps = run_episode(mjwalker.clients.dm.load(seed=0), WALK)
    assert len(steps) == mjwalker.clients.dm.DEFAULT_TIME_LIMIT
    assert steps[-1].step_type is dm_env.StepType.LAST and steps[-1].discount == 1.0
    assert sum(step.reward for step in steps) > 0
    walker = sim.WalkerSim()
    assert [step.reward for step in steps] == [walker.go(WALK[walker.state])[1] for _ in steps]


def test_a_fall_terminates_with_the_penalty():
    env = mjwalker.clients.dm.load(start_state=4, fall_penalty=0.5)
    env.reset()
    timestep = env.step(0)
    assert timestep.last() and timestep.discount == 0.0
    assert timestep.reward < -0.4
    assert int(timestep.observation["state"]) == 5


def test_random_start_is_seeded_and_standing():
    starts = [
        int(mjwalker.clients.dm.load(seed=seed, start_state="random").reset().observation["state"])
        for seed in (3, 3, 4)
    ]
    assert starts[0] == starts[1]
    assert set(starts) <= set(mjwalker.lab.table.STANDING_STATES)


def test_physics_measurements():
    physics = mjwalker.clients.dm.load().physics
    physics.rest_in(3)
    assert physics.state() == 3
    assert physics.torso_z() > BIPED.fall.height
    assert physics.joint_angles().shape == (4,) and physics.foot_heights().shape == (2,)
    assert not physics.fallen()


def test_settings_are_checked_as_walker_sim_checks_them():
    task = mjwalker.clients.dm.load(action_time=0.3).task
    assert task.settings == settings.SimSettings(action_time=0.3) and task.action_time == 0.3
    for bad, message in (
        ({"fall_penalty": -1}, "fall_penalty"),
        ({"wind": 2}, "unknown sim setting 'wind'"),
    ):
        with pytest.raises(InvalidArgumentError, match=message):
            mjwalker.clients.dm.load(**bad)


def test_a_physics_fault_ends_the_episode(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    env = mjwalker.clients.dm.load(seed=0)
    first = env.reset()
    env.physics.data.qvel[:] = np.nan
    step = env.step(1)
    assert step.last() and step.discount == 0.0 and step.reward == 0.0
    assert step.observation["state"] == first.observation["state"]
    assert env.step(1).first()  # the next step starts a new episode


@pytest.mark.parametrize("action", [4, 1.5, np.array([0, 1]), "2"])
def test_bad_actions_raise(action):
    env = mjwalker.clients.dm.load()
    env.reset()
    with pytest.raises(InvalidArgumentError):
        env.step(action)
