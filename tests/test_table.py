import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import table
from mjwalker.lab.table import Move, Pose

# The lab's literal table, with row 6 as it should read: text extraction garbled it in the seed.
LAB_TRANS = (
    (1, 3, 4, 12),
    (0, 2, 5, 13),
    (3, 1, 6, 14),
    (2, 0, 7, 15),
    (5, 7, 0, 8),
    (4, 6, 1, 9),
    (7, 5, 2, 10),
    (6, 4, 3, 11),
    (9, 11, 12, 4),
    (8, 10, 13, 5),
    (11, 9, 14, 6),
    (10, 8, 15, 7),
    (13, 15, 8, 0),
    (12, 14, 9, 1),
    (15, 13, 10, 2),
    (14, 12, 11, 3),
)


def test_derived_table_is_the_lab_table():
    assert table.TRANS == LAB_TRANS
    assert table.TRANS[6] == (7, 5, 2, 10)


def test_encoding_is_right_plus_four_left():
    for state in range(16):
        right, left = table.decode(state)
        assert state == right + 4 * left == table.encode((right, left))


def test_a_decoded_state_is_checked_each_time():
    # decode remembers what it decoded, and (True, 2) is an equal key to (1, 2): still refused
    assert table.decode(1, 2) == (Pose.UP_BACK, Pose.DOWN_BACK)
    for bad in (True, 16, -1, 1.0):
        with pytest.raises(InvalidArgumentError, match="state"):
            table.decode(bad, 2)


def test_pose_codes():
    assert [p.label for p in Pose] == ["down&back", "up&back", "up&forward", "down&forward"]
    assert [table.toggle_up_down(p) for p in Pose] == [1, 0, 3, 2]
    assert [table.toggle_back_forward(p) for p in Pose] == [3, 2, 1, 0]


def test_every_action_changes_one_leg_and_is_its_own_inverse():
    for state in range(16):
        for action in range(4):
            after = table.TRANS[state][action]
            assert table.TRANS[after][action] == state
            changed = [
                b != a for a, b in zip(table.decode(state), table.decode(after), strict=True)
            ]
            assert changed == [action < 2, action >= 2]
            leg = action // 2
            move = (leg, table.decode(state)[leg], table.decode(after)[leg])
            assert table.leg_move(state, action) == table.LEG_MOVES[state][action] == move


def test_quadruped_rules_generalise():
    trans = table.transition_table(4)
    assert len(trans) == 256 and len(trans[0]) == 8
    assert table.transition_table(1) == ((1, 3), (0, 2), (3, 1), (2, 0))
    assert all(trans[trans[s][a]][a] == s for s in range(256) for a in range(8))


EXPECTED_PAIRS = {
    Move.FORWARD_PUSH: [(7, 1), (11, 1), (13, 3), (14, 3)],
    Move.BACKWARD_PUSH: [(1, 3), (2, 3), (4, 1), (8, 1)],
    Move.FALL: [(1, 2), (2, 2), (4, 0), (7, 0), (8, 0), (11, 0), (13, 2), (14, 2)],
    Move.SLIDE: [(s, a) for s in (0, 3, 12, 15) for a in (1, 3)],
}


@pytest.mark.parametrize("move", list(EXPECTED_PAIRS))
def test_move_classification(move):
    assert table.pairs_of(move) == EXPECTED_PAIRS[move]


def test_every_pair_has_exactly_one_move():
    counts = {move: len(table.pairs_of(move)) for move in Move}
    assert sum(counts.values()) == 64
    assert counts[Move.LIFT] == 8 and counts[Move.LOWER] == 16 and counts[Move.SWING] == 16


def test_reward_presets():
    minimal, walk = table.REWARDS["minimal"], table.REWARDS["walk"]
    assert minimal.shape == walk.shape == (16, 4)
    for s, a in EXPECTED_PAIRS[Move.FORWARD_PUSH]:
        assert minimal[s, a] > 0 and walk[s, a] > 0
    for s, a in EXPECTED_PAIRS[Move.FALL] + EXPECTED_PAIRS[Move.BACKWARD_PUSH]:
        assert minimal[s, a] < 0 and walk[s, a] < 0
    for s, a in EXPECTED_PAIRS[Move.SLIDE]:
        assert minimal[s, a] == 0 and walk[s, a] < 0
    with pytest.raises(ValueError):
        walk[0, 0] = 5.0  # presets are read-only


def test_environment_is_the_lab_interface():
    env = table.Environment(state=7, rew="walk")
    assert env.go(1) == (4, 1.0)
    assert env.state == 4
    assert env.go(0) == (5, -1.0)  # lifting the last down leg: a fall


@pytest.mark.parametrize("bad", [4, -1, 1.0, True, None, float("nan"), "1", np.float64(2)])
def test_environment_rejects_bad_actions(bad):
    env = table.Environment()
    with pytest.raises(InvalidArgumentError, match="action"):
        env.go(bad)
    assert env.state == 0


@given(start=st.integers(0, 15), sequence=st.lists(st.integers(0, 3), min_size=1, max_size=40))
def test_environment_follows_the_table_and_the_reward_matrix(start, sequence):
    env = table.Environment(start)
    for a in sequence:
        state = env.state
        assert env.go(a) == (table.TRANS[state][a], table.REWARDS["walk"][state, a])


def test_environment_accepts_numpy_integers():
    assert table.Environment().go(np.int64(0)) == (1, 0.0)


@pytest.mark.parametrize("bad", [16, -1, 2.5])
def test_environment_rejects_bad_states(bad):
    with pytest.raises(InvalidArgumentError, match="state"):
        table.Environment(state=bad)


def test_unknown_preset_names_the_choices():
    with pytest.raises(InvalidArgumentError, match=r"unknown reward preset 'fast'.*minimal, walk"):
        table.rewards("fast")
