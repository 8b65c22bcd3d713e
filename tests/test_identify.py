"""Model identification (mjwalker.physics.identify): batched probes and the identified tables."""

import numpy as np
import pytest

from mjwalker.lab import table
from mjwalker.physics import identify, sim, trials
from mjwalker.physics.rules import reward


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
    assert identified.steps <= 128
    np.testing.assert_array_equal(identified.trans, np.array(table.TRANS))
    assert identified.differences()["transitions"] == []


def test_identified_rewards_are_the_sims_rewards(walker, identified):
    moves = identified.differences()["rewards_by_move"]
    assert moves["forward push"]["min"] > 0.3 and moves["backward push"]["max"] < -0.3
    probes = {(row.state, row.action): row for row in trials.check(walker)}
    for (s, a), row in probes.items():
        assert identified.probed_rew[s, a] == reward(row.dx, row.fell, walker.fall_penalty)
    assert identified.probed_rew[4, 0] < -0.9  # a fall pays the penalty


def test_walking_corrects_the_rewards_of_the_pairs_it_walks(identified):
    from_rest = identified.probed_rew
    assert identified.walked_pairs  # walking corrected some rewards
    corrections = identified.differences()["walking_corrections"]
    assert set(corrections) == {f"{s},{a}" for s, a in identified.walked_pairs}
    for s, a in identified.walked_pairs:
        assert corrections[f"{s},{a}"]["from_rest"] == from_rest[s, a]
