import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mjwalker import cli, files, sim, solvers, table
from mjwalker.errors import InvalidArgumentError, InvalidFileError, PhysicsError

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "not found"),
        ("", "empty"),
        ("{", "malformed JSON"),
        ('{"Q": []}', 'no "policy" key'),
        ("[0, 1, 2]", "16 actions"),
        (json.dumps([0] * 15 + [4]), "0..3, got 4"),
        (json.dumps([0] * 15 + [1.5]), "integer"),
        ("[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, NaN]", "integer"),
        (json.dumps({"policy": "0" * 16}), "list of 16"),
    ],
)
def test_malformed_policy_files(tmp_path, content, message):
    path = tmp_path / "policy.json"
    if content is not None:
        path.write_text(content)
    with pytest.raises(InvalidFileError, match=message):
        files.read_policy(path)


@pytest.mark.parametrize(
    "argv",
    [
        ["video", "--width", "0"],
        ["video", "--fps", "-1"],
        ["video", "--seconds", "0"],
        ["video", "--seconds", "nan"],
        ["walk", "--action-time", "0"],
        ["walk", "--cycles", "0"],
        ["walk", "--policy", "missing.json"],
        ["learn", "--env", "sim", "--steps", "-5"],
        ["learn", "--q0", "inf"],
        ["check", "--action-time", "-0.1"],
    ],
)
def test_cli_rejects_bad_values_in_one_line(capsys, argv):
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("bad", [4, -1, 1.0, True, None, float("nan"), "2"])
def test_gymnasium_envs_reject_bad_actions(bad):
    import gymnasium as gym

    for env_id in ("mjwalker/WalkerTable-v0", "mjwalker/WalkerSim-v0"):
        env = gym.make(env_id).unwrapped
        env.reset(seed=0)
        with pytest.raises(InvalidArgumentError, match="action"):
            env.step(bad)


# -- physics faults ----------------------------------------------------------------------------


def break_physics(walker):
    walker.data.qvel[:] = np.nan  # MuJoCo will warn and reset the data


@pytest.fixture(autouse=True)
def in_tmp_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings


def test_physics_fault_is_a_specific_error_and_blocks_until_reset():
    walker = sim.WalkerSim(1)
    break_physics(walker)
    with pytest.raises(PhysicsError, match="reset"):
        walker.go(1)
    with pytest.raises(PhysicsError, match="reset\\(\\) the sim first"):
        walker.go(1)
    walker.reset(1)
    assert walker.go(1) == (2, pytest.approx(walker.info["dx"]))


def test_gymnasium_sim_env_ends_the_episode_on_a_fault():
    import gymnasium as gym

    env = gym.make("mjwalker/WalkerSim-v0")
    obs, _ = env.reset(seed=0, options={"state": 1})
    break_physics(env.unwrapped.sim)
    obs2, reward, terminated, truncated, info = env.step(1)
    assert terminated and not truncated and reward == 0.0 and obs2 == obs and info["fault"]
    assert env.observation_space.contains(obs2)


def test_dm_env_ends_the_episode_on_a_fault():
    import mjwalker.dm

    env = mjwalker.dm.load(seed=0)
    first = env.reset()
    env.physics.data.qvel[:] = np.nan
    step = env.step(1)
    assert step.last() and step.discount == 0.0 and step.reward == 0.0
    assert step.observation["state"] == first.observation["state"]
    assert env.step(1).first()  # the next step starts a new episode


# -- interruption and atomic writes -------------------------------------------------------------


def test_interrupted_learning_saves_what_was_learnt(capsys, tmp_path, monkeypatch):
    calls = {"n": 0}
    original = table.Environment.go

    def go_then_interrupt(self, a):
        calls["n"] += 1
        if calls["n"] > 1234:
            raise KeyboardInterrupt
        return original(self, a)

    monkeypatch.setattr(table.Environment, "go", go_then_interrupt)
    out = tmp_path / "policy.json"
    out.write_text("an older file")
    code = cli.main(["learn", "--seed", "0", "--out", str(out)])
    _, err = capsys.readouterr()
    saved = json.loads(out.read_text())
    assert code == 130 and "after 1234 of 10000 steps" in err and str(out) in err
    assert saved["steps"] == 1234 and saved["interrupted"] and len(saved["policy"]) == 16
    assert [p.name for p in tmp_path.iterdir()] == ["policy.json"]  # no temporary left


def test_q_learning_interrupt_raises_unless_asked_to_stop():
    class Interrupting(table.Environment):
        def go(self, a):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        solvers.q_learning(Interrupting(), 10)
    result = solvers.q_learning(Interrupting(), 10, stop_on_interrupt=True)
    assert result.interrupted and result.steps == 0 and result.states.tolist() == [0]


# -- determinism across processes --------------------------------------------------------------

FINGERPRINT = """
import hashlib, numpy as np
from mjwalker import identify, sim, solvers, table, trials
walker = sim.WalkerSim()
walk = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy
parts = [
    solvers.q_learning(table.Environment(), 3000, seed=7).Q.tobytes(),
    solvers.q_learning(sim.WalkerSim(), 150, seed=7).Q.tobytes(),
    repr(trials.check(walker)).encode(),
    np.array(trials.walk(walker, walk, 40, 1).dx).tobytes(),
]
print(hashlib.sha256(b"".join(parts)).hexdigest())
"""


def test_same_seed_gives_bit_identical_results_across_processes():
    prints = [
        subprocess.run(
            [sys.executable, "-c", FINGERPRINT], capture_output=True, text=True, check=True
        ).stdout
        for _ in range(2)
    ]
    assert prints[0] == prints[1] and len(prints[0].strip()) == 64


# -- properties ----------------------------------------------------------------------------------

actions = st.lists(st.integers(0, 3), min_size=1, max_size=40)


@given(start=st.integers(0, 15), sequence=actions)
def test_table_states_stay_in_range_and_rewards_finite(start, sequence):
    env = table.Environment(start)
    for a in sequence:
        state, reward = env.go(a)
        assert 0 <= state < 16 and np.isfinite(reward)


@pytest.fixture(scope="module")
def walker():
    return sim.WalkerSim()


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(start=st.integers(0, 15), sequence=st.lists(st.integers(0, 3), min_size=1, max_size=25))
def test_sim_agrees_with_the_table_on_every_non_fall_transition(walker, start, sequence):
    state = walker.reset(start)
    for a in sequence:
        next_state, reward = walker.go(a)
        assert 0 <= next_state < 16 and np.isfinite(reward)
        if not walker.info["fell"]:
            assert next_state == table.TRANS[state][a]
        state = next_state


rewards = st.lists(st.floats(-10, 10, allow_nan=False), min_size=64, max_size=64)


@settings(max_examples=40, deadline=None)
@given(values=rewards, gamma=st.floats(0.05, 0.95))
def test_policy_iteration_values_satisfy_the_bellman_equation(values, gamma):
    rew = np.array(values).reshape(16, 4)
    policy, value = solvers.policy_iteration(table.TRANS, rew, gamma)
    q = rew + gamma * value[np.array(table.TRANS)]
    scale = 1 + np.abs(rew).max() / (1 - gamma)
    np.testing.assert_allclose(value, q.max(axis=1), atol=1e-8 * scale)
    np.testing.assert_allclose(value, q[np.arange(16), policy], atol=1e-8 * scale)


# -- soak ----------------------------------------------------------------------------------------


def test_short_soak_is_healthy(tmp_path):
    report_path = tmp_path / "soak.json"
    subprocess.run(
        [
            sys.executable,
            str(SCRIPTS / "soak.py"),
            "--transitions",
            "1500",
            "--json",
            str(report_path),
        ],
        check=True,
        capture_output=True,
    )
    report = json.loads(report_path.read_text())
    assert report["transitions"] == 1500 and report["faults"] == report["warnings"] == 0
    assert report["nan_rewards"] == 0 and report["non_fall_agree"] == report["non_fall_transitions"]
    assert report["falls"] > 0  # random actions do fall, and the sim reports it
