import numpy as np
import pytest

from mjwalker import identify, sim, solvers, table, trials


@pytest.fixture(scope="module")
def walker():
    return sim.WalkerSim()


def test_batched_probing_is_bit_identical_to_one_at_a_time(walker):
    assert identify.probe(walker) == trials.check(walker)


def test_two_threads_give_the_same_probes(walker):
    pairs = [(7, 1), (4, 0), (12, 3), (5, 2)]
    assert identify.probe(walker, pairs, nthread=2) == identify.probe(walker, pairs, nthread=1)


def test_probes_leave_the_sim_usable(walker):
    identify.probe(walker, [(7, 1)])
    assert walker.state == walker.start_state and walker.go(0)[0] == table.TRANS[0][0]


@pytest.fixture(scope="module")
def identified(walker):
    return identify.identify(walker)


def test_identification_uses_at_most_128_transitions(identified):
    assert identified.transitions <= 128
    np.testing.assert_array_equal(identified.trans, np.array(table.TRANS))
    assert identified.differences()["transitions"] == []


def test_identified_rewards_follow_the_moves(identified):
    moves = identified.differences()["rewards_by_move"]
    assert moves["forward push"]["min"] > 0.3 and moves["backward push"]["max"] < -0.3
    assert moves["fall"]["max"] < -0.2  # the fall penalty


def test_from_rest_probes_alone_prefer_a_shuffle_that_walking_corrects(walker, identified):
    from_rest = identify.identify(walker, walk_budget=0)
    walk_policy = solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy
    speed = {
        name: trials.walk(sim.WalkerSim(), policy, 80, 1).speed
        for name, policy in (
            ("rest", from_rest.policy),
            ("walked", identified.policy),
            ("table", walk_policy),
        )
    }
    assert speed["rest"] < 0.8 * speed["table"]
    assert speed["walked"] >= 0.9 * speed["table"]
    assert identified.walked_pairs  # walking corrected some rewards


def test_q_learning_in_the_sim_finds_a_walking_gait_on_a_small_budget():
    result = solvers.q_learning(sim.WalkerSim(), 1500, epsilon=0.1, q0=1.0, seed=3)
    walked = trials.walk(sim.WalkerSim(), result.policy, 80, 1)
    assert walked.falls == 0 and walked.speed > 0.3
