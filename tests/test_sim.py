"""WalkerSim and its rules (mjwalker.physics.sim): settings, rest, one action, falls, reward,
faults."""

import contextlib
import io
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given
from hypothesis import settings as hypothesis_settings
from hypothesis import strategies as st

from mjwalker.bodies.biped import BIPED
from mjwalker.core.errors import InvalidArgumentError, PhysicsError
from mjwalker.lab import settings, table
from mjwalker.physics import rules, sim
from mjwalker.physics.action import ActionSteps, Transition
from mjwalker.physics.rules import fall_edge, fall_term

CROUCH_STATES = {5, 6, 9, 10}  # both legs up: the body rests on its bent legs


@pytest.fixture(scope="module")
def walker():
    return sim.WalkerSim()


def test_settings_are_checked_once_and_taken_by_keyword():
    assert settings.SimSettings() == settings.SimSettings(action_time=0.8, fall_penalty=1.0)
    walker = sim.WalkerSim(fall_penalty=0.5, action_time=0.2)
    assert walker.settings == settings.SimSettings(action_time=0.2, fall_penalty=0.5)
    assert walker.n_substeps == 200  # 0.2 s at the model's 1 ms
    # targets move every 2 ms over 90% of the action, then hold
    assert walker.steps == ActionSteps(chunk=2, chunks=90, hold=20)
    changed = settings.SimSettings.of(walker.settings, fall_penalty=2)
    assert changed.fall_penalty == 2.0 and type(changed.fall_penalty) is float


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"action_time": 0}, "action_time must be in"),
        ({"action_time": 11}, "action_time must be in"),
        ({"fall_penalty": float("nan")}, "fall_penalty must be in"),
        ({"fall_penalty": "1"}, "fall_penalty must be a number"),
        ({"wind": 1.0}, "unknown sim setting 'wind': use one of action_time, "),
    ],
)
def test_bad_settings_are_rejected(changes, message):
    with pytest.raises(InvalidArgumentError, match=message):
        sim.WalkerSim(**changes)


def test_bad_start_state_is_rejected():
    with pytest.raises(InvalidArgumentError, match="state"):
        sim.WalkerSim(state=16)


def test_fall_rule_and_reward():
    assert BIPED.fall.down(BIPED.fall.height - 0.01) and BIPED.fall.down(0.49, torso_contact=True)
    assert not BIPED.fall.down(BIPED.fall.height + 0.01)
    assert [fall_edge(was, now) for was in (False, True) for now in (False, True)] == [
        False,
        True,
        False,
        False,
    ]  # only standing -> down is a fall: staying down is not
    assert rules.reward(0.4, False, 1.0) == 0.4
    assert rules.reward(0.4, True, 1.0) == pytest.approx(-0.6)
    assert fall_term(False, 1.0) == 0.0 and fall_term(True, 0.3) == -0.3


@pytest.mark.parametrize("state", range(16))
def test_reset_rests_on_the_floor(walker, state):
    assert walker.reset(state) == state and walker.last is None and walker.info == {}
    feet, torso = walker.body.floor_contacts()
    assert walker.state == state and not torso
    for leg, pose in enumerate(table.decode(state)):
        if state in CROUCH_STATES:
            assert feet[leg]  # the crouch: both bent legs carry the body
        else:
            assert feet[leg] == (not pose.up)
    assert (walker.body.torso_z() < BIPED.fall.height) == (state in CROUCH_STATES)
    assert walker.body.x_position() == pytest.approx(0.0, abs=1e-12)


def test_a_push_is_described_by_last():
    walker = sim.WalkerSim()
    walker.reset(7)
    state, reward = walker.go(1)  # the right leg pushes: 7 -> 4
    moved = walker.last
    assert isinstance(moved, Transition)
    assert (moved.state, moved.action, moved.next_state, moved.expected) == (7, 1, 4, 4)
    assert state == 4 and reward == moved.reward == moved.dx > 0.3
    assert moved.x_position == pytest.approx(walker.body.x_position()) == pytest.approx(moved.dx)
    assert moved.torso_z > BIPED.fall.height
    assert moved.foot_contacts == (True, False) and not (moved.fell or moved.fallen)
    assert walker.info["dx"] == moved.dx and walker.info["x_position"] == moved.x_position


def test_a_fall_costs_the_penalty_once():
    walker = sim.WalkerSim(fall_penalty=0.7)
    walker.reset(4)
    _, reward = walker.go(0)  # lift the last down leg: 4 -> 5, a fall into the crouch
    fall = walker.last
    assert fall.fell and fall.fallen and fall.torso_z < BIPED.fall.height
    assert reward == rules.reward(fall.dx, True, 0.7)
    _, reward = walker.go(1)  # swinging a leg in the crouch: still down, no second fall
    assert walker.last.fallen and not walker.last.fell and reward == walker.last.dx


@pytest.mark.parametrize("bad", [4, -1, 0.5, None, "1", True])
def test_bad_actions_are_rejected(walker, bad):
    walker.reset(0)
    with pytest.raises(InvalidArgumentError, match="action"):
        walker.go(bad)


def test_random_reset_draws_a_standing_state_from_the_seed(walker):
    drawn = [walker.reset("random", seed=seed) for seed in range(12)]
    assert set(drawn) <= set(table.STANDING_STATES) and len(set(drawn)) > 3
    assert walker.reset("random", seed=5) == walker.reset("random", seed=5)
    with pytest.raises(InvalidArgumentError, match="state"):
        walker.reset("anywhere")


def break_physics(walker):
    walker.data.qvel[:] = np.nan  # MuJoCo will warn and reset the data


def test_physics_fault_is_a_specific_error_and_blocks_until_reset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    walker = sim.WalkerSim(1)
    break_physics(walker)
    with pytest.raises(PhysicsError, match=r"MuJoCo warned mjWARN_BADQVEL.*reset"):
        walker.go(1)
    with pytest.raises(PhysicsError, match="reset\\(\\) the sim first"):
        walker.go(1)
    walker.reset(1)
    assert walker.go(1) == (2, walker.last.dx)


@hypothesis_settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(start=st.integers(0, 15), sequence=st.lists(st.integers(0, 3), min_size=1, max_size=25))
def test_sim_agrees_with_the_table_on_every_non_fall_transition(walker, start, sequence):
    state = walker.reset(start)
    for a in sequence:
        next_state, _ = walker.go(a)
        if not walker.last.fell:
            assert next_state == table.TRANS[state][a]
        state = next_state


def test_a_reset_restores_the_same_rest_state(walker):
    def run():
        walker.reset(1)
        return [walker.go(a)[1] for a in (1, 0, 2, 1, 3, 2, 0, 3)]

    first = run()
    qpos = walker.data.qpos.tobytes()
    assert run() == first and walker.data.qpos.tobytes() == qpos


FINGERPRINT = """
import hashlib, numpy as np
from mjwalker.lab import solvers, table
from mjwalker.physics import sim, trials
walker = sim.WalkerSim()
parts = [
    solvers.q_learning(table.Environment(), 3000, seed=7).Q.tobytes(),
    solvers.q_learning(sim.WalkerSim(), 30, seed=7).Q.tobytes(),
    repr(trials.check(walker)).encode(),
    np.array(trials.walk(walker, trials.table_walk_policy(), 24, 1).dx).tobytes(),
    # the reading noise comes from the seed too
    repr(trials.walk(sim.WalkerSim(seed=3, joint_noise=0.3), [1] * 16, 24, 0).states).encode(),
]
print(hashlib.sha256(b"".join(parts)).hexdigest())
"""


def test_same_seed_gives_bit_identical_results_across_processes():
    # This process (which has run whatever tests ran before) and a fresh one
    here = io.StringIO()
    with contextlib.redirect_stdout(here):
        exec(FINGERPRINT, {})
    fresh = subprocess.run(
        [sys.executable, "-c", FINGERPRINT], capture_output=True, text=True, check=True
    ).stdout
    assert here.getvalue() == fresh and len(fresh.strip()) == 64


# -- the native path: one mujoco.rollout call per action, bit-identical to the Python loop ------


def looping(**changes) -> sim.WalkerSim:
    """A sim that steps each action in Python: anything watching it takes the loop."""
    walker = sim.WalkerSim(**changes)
    walker.watch(lambda: None, period=validate_period(walker))
    return walker


def validate_period(walker: sim.WalkerSim) -> float:
    return 7 * walker.model.opt.timestep  # 7 steps: splits the chunks off their boundaries


def outcome(walker: sim.WalkerSim, step: tuple[int, float]) -> tuple:
    data = walker.data
    return (
        step,
        walker.last,
        data.qpos.tobytes(),
        data.qvel.tobytes(),
        data.qacc_warmstart.tobytes(),
        data.ctrl.tobytes(),
        data.time,
        data.ncon,
        data.contact.geom[: data.ncon].tobytes(),
        data.sensordata.tobytes(),
    )


def assert_same_runs(native: sim.WalkerSim, loop: sim.WalkerSim, episodes) -> int:
    """Run ``episodes`` (start state, actions) on both sims; every outcome must match."""
    assert native._observer is None and loop._observer is not None
    count = 0
    for start, actions in episodes:
        assert native.reset(start) == loop.reset(start)
        for action in actions:
            assert outcome(native, native.go(action)) == outcome(loop, loop.go(action))
            count += 1
    return count


def test_native_steps_are_bit_identical_to_the_loop_on_all_64_pairs():
    pairs = [(s, [a]) for s in range(table.N_STATES) for a in range(table.N_ACTIONS)]
    assert assert_same_runs(sim.WalkerSim(), looping(), pairs) == 64


def test_native_steps_are_bit_identical_to_the_loop_on_an_80_action_walk():
    from mjwalker.physics import trials

    policy = trials.table_walk_policy()
    walker = sim.WalkerSim()
    state, actions = walker.reset(1), []
    for _ in range(80):
        actions.append(int(policy[state]))
        state = table.TRANS[state][actions[-1]]
    assert assert_same_runs(walker, looping(), [(1, actions)]) == 80


def test_native_steps_are_bit_identical_to_the_loop_on_300_random_actions_with_noise():
    # Joint noise: the commanded targets of the leg that stays can differ from the read poses.
    # Half the action time (400 physics steps an action, chunked as its own: the 64 pairs and the
    # walk above take the default's 800), so that 300 actions cost 150 of the default's.
    rng = np.random.default_rng(18)
    episodes = [(int(rng.integers(16)), rng.integers(4, size=25).tolist()) for _ in range(12)]
    changes = {"seed": 5, "joint_noise": 0.2, "friction": 0.6, "action_time": 0.4}
    native, loop = sim.WalkerSim(**changes), looping(**changes)
    assert native.n_substeps == loop.n_substeps == 400
    assert assert_same_runs(native, loop, episodes) == 300


def test_a_fault_ends_the_native_path_as_it_ends_the_loop(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    ends = []
    for walker in (sim.WalkerSim(1), looping(state=1)):
        break_physics(walker)
        with pytest.raises(PhysicsError, match="BADQVEL"):
            walker.go(1)
        ends.append(
            (walker.data.qpos.tobytes(), walker.data.time, walker.data.warning.number.tobytes())
        )
    assert ends[0] == ends[1]
