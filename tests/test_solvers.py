import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import solvers, table

WALK, MINIMAL = table.REWARDS["walk"], table.REWARDS["minimal"]
WALK_CYCLE = [1, 2, 3, 7, 4, 8, 12, 13]


def rotations(cycle):
    return {tuple(cycle[i:] + cycle[:i]) for i in range(len(cycle))}


def mirrored(cycle):
    """The same gait with the legs swapped."""
    return [table.encode(table.decode(s)[::-1]) for s in cycle]


rewards = st.lists(st.floats(-10, 10, allow_nan=False), min_size=64, max_size=64)


@settings(max_examples=40, deadline=None)
@given(values=rewards, gamma=st.floats(0.05, 0.95))
def test_policy_iteration_satisfies_bellman_optimality(values, gamma):
    rew = np.array(values).reshape(16, 4)
    policy, value = solvers.policy_iteration(table.TRANS, rew, gamma)
    q = rew + gamma * value[np.array(table.TRANS)]
    scale = 1 + np.abs(rew).max() / (1 - gamma)
    np.testing.assert_allclose(value, q.max(axis=1), atol=1e-8 * scale)
    np.testing.assert_allclose(value, q[np.arange(16), policy], atol=1e-8 * scale)
    exact = solvers.evaluate(policy, table.TRANS, rew, gamma)
    np.testing.assert_allclose(value, exact, atol=1e-8 * scale)


@pytest.mark.parametrize("start", range(16))
def test_walk_preset_gives_the_alternating_gait_from_every_state(start):
    policy, _ = solvers.policy_iteration(table.TRANS, WALK, 0.9)
    gait = solvers.gait_cycle(policy, table.TRANS, start, WALK)
    assert len(gait.cycle) == 8 and gait.reward_per_step == pytest.approx(0.25)
    assert tuple(gait.cycle) in rotations(WALK_CYCLE) | rotations(mirrored(WALK_CYCLE))
    moves = [table.classify(s, a) for s, a in zip(gait.cycle, gait.actions, strict=True)]
    assert moves.count(table.Move.FORWARD_PUSH) == 2 and table.Move.SLIDE not in moves


def test_minimal_preset_gives_a_four_step_scoot_with_a_slide():
    policy, _ = solvers.policy_iteration(table.TRANS, MINIMAL, 0.9)
    gait = solvers.gait_cycle(policy, table.TRANS, 0, MINIMAL)
    moves = [table.classify(s, a) for s, a in zip(gait.cycle, gait.actions, strict=True)]
    assert len(gait.cycle) == 4 and gait.reward_per_step == pytest.approx(0.25)
    assert moves.count(table.Move.FORWARD_PUSH) == 1 and moves.count(table.Move.SLIDE) == 1


@pytest.mark.parametrize("gamma", [0.5, 0.99])
def test_discount_does_not_change_the_walk_reward_rate(gamma):
    policy, _ = solvers.policy_iteration(table.TRANS, WALK, gamma)
    assert solvers.gait_cycle(policy, table.TRANS, 0, WALK).reward_per_step == pytest.approx(0.25)


@pytest.mark.parametrize("gamma", [0, 1, -0.1, 1.5, float("nan")])
def test_gamma_outside_open_unit_interval_is_rejected(gamma):
    with pytest.raises(InvalidArgumentError, match=r"gamma must be in \(0, 1\)"):
        solvers.policy_iteration(table.TRANS, WALK, gamma)


def learned_rate(seed, **options):
    result = solvers.q_learning(table.Environment(0, WALK), 10_000, seed=seed, **options)
    return solvers.gait_cycle(result.policy, table.TRANS, 0, WALK).reward_per_step


def test_q_learning_defaults_find_the_optimal_gait_reliably():
    successes = sum(learned_rate(seed) == pytest.approx(0.25) for seed in range(20))
    assert successes >= 19


def test_q_learning_without_exploration_often_gets_stuck():
    successes = sum(learned_rate(seed, epsilon=0.0) == pytest.approx(0.25) for seed in range(20))
    assert successes <= 12


def test_q_learning_values_approach_the_optimal_values():
    result = solvers.q_learning(table.Environment(0, WALK), 10_000, seed=0)
    _, value = solvers.policy_iteration(table.TRANS, WALK, 0.9)
    np.testing.assert_allclose(result.Q.max(axis=1), value, atol=0.05)


def test_q_learning_is_deterministic_per_seed_and_records_its_history():
    first = solvers.q_learning(table.Environment(), 500, seed=3)
    second = solvers.q_learning(table.Environment(), 500, seed=3)
    np.testing.assert_array_equal(first.Q, second.Q)
    assert first.states.shape == (501,) and first.actions.shape == first.rewards.shape == (500,)
    assert all(
        table.TRANS[s][a] == n
        for s, a, n in zip(first.states[:-1], first.actions, first.states[1:], strict=True)
    )
    curve = first.reward_rate(window=50)
    assert curve.shape == (500,) and curve[-1] == pytest.approx(first.rewards[-50:].mean())


def test_q_learning_only_uses_go_and_state():
    class Ring:
        """Five states in a ring; action 1 moves on and pays 1, action 0 stays and pays 0."""

        n_states, n_actions = 5, 2

        def __init__(self):
            self.state = 0

        def go(self, a):
            self.state = (self.state + a) % 5
            return self.state, float(a)

    result = solvers.q_learning(Ring(), 2000, seed=0)
    assert result.policy.tolist() == [1] * 5


def test_progress_callback_counts_every_step():
    seen = []
    solvers.q_learning(
        table.Environment(), 2500, seed=0, on_progress=seen.append, progress_every=1000
    )
    assert seen == [1000, 1000, 500]


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("eta", 0.0, "eta"),
        ("eta", 1.5, "eta"),
        ("epsilon", -0.1, "epsilon"),
        ("epsilon", 2, "epsilon"),
        ("gamma", 1.0, "gamma"),
        ("seed", -1, "seed"),
    ],
)
def test_q_learning_rejects_bad_hyperparameters(option, value, message):
    with pytest.raises(InvalidArgumentError, match=message):
        solvers.q_learning(table.Environment(), 10, **{option: value})


def test_q_learning_interrupt_raises_unless_asked_to_stop():
    class Interrupting(table.Environment):
        def go(self, a):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        solvers.q_learning(Interrupting(), 10)
    result = solvers.q_learning(Interrupting(), 10, stop_on_interrupt=True)
    assert result.interrupted and result.steps == 0 and result.states.tolist() == [0]


def test_q_learning_rejects_zero_steps():
    with pytest.raises(InvalidArgumentError, match="steps"):
        solvers.q_learning(table.Environment(), 0)


def test_rollout_and_gait_cycle_prefix():
    policy = [0, 1, 0, 2, 3, 1, 0, 1, 2, 2, 0, 1, 0, 3, 3, 0]  # the walk preset's policy
    assert solvers.rollout(policy, table.TRANS, 0, 3) == [0, 1, 2, 3]
    gait = solvers.gait_cycle(policy, table.TRANS, 0, WALK)
    assert gait.prefix == [0] and gait.cycle == WALK_CYCLE


def test_a_table_checked_once_solves_evaluates_and_walks_as_the_functions_do():
    rew = table.REWARDS["walk"]
    mdp = solvers.MDP.checked(table.TRANS, rew, 0.9)
    solved = mdp.solve()
    expected = solvers.policy_iteration(table.TRANS, rew, 0.9)
    assert np.array_equal(solved.policy, expected.policy)
    assert np.array_equal(solved.value, expected.value)
    assert np.array_equal(
        mdp.evaluate(solved.policy), solvers.evaluate(solved.policy, table.TRANS, rew, 0.9)
    )
    assert mdp.gait(solved.policy, 1) == solvers.gait_cycle(solved.policy, table.TRANS, 1, rew)
    with pytest.raises(InvalidArgumentError, match="gamma"):
        solvers.MDP.checked(table.TRANS, rew, 1.0)
    with pytest.raises(InvalidArgumentError, match="policy"):
        mdp.evaluate([0] * 15)
