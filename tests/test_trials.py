"""The body against the table (mjwalker.physics.trials): the 64-pair check and continuous walks."""

import pytest

from mjwalker.lab import table
from mjwalker.lab.table import Move
from mjwalker.physics import sim, trials

CROUCH_STATES = {5, 6, 9, 10}


@pytest.fixture(scope="module")
def walker():
    return sim.WalkerSim()


@pytest.fixture(scope="module")
def rows(walker):
    return trials.check(walker)


def test_all_64_transitions_agree_with_the_table(rows):
    assert len(rows) == 64 and trials.agreement(rows) == 64
    assert [(r.state, r.action) for r in rows if r.next_state != r.expected] == []


def test_rows_name_their_move_typed_and_in_json(rows):
    assert all(row.move is table.classify(row.state, row.action) for row in rows)
    assert rows[0].summary()["move"] == rows[0].move.value == "lift"


def dx_of(rows, move):
    return {(r.state, r.action): r.dx for r in rows if r.move is move}


def test_forward_pushes_move_forward(rows):
    assert min(dx_of(rows, Move.FORWARD_PUSH).values()) >= 0.15


def test_backward_pushes_move_back(rows):
    assert max(dx_of(rows, Move.BACKWARD_PUSH).values()) <= -0.15


def test_lifts_and_lowers_barely_move_the_body(rows):
    for move in (Move.LIFT, Move.LOWER):
        standing = {k: dx for k, dx in dx_of(rows, move).items() if k[0] not in CROUCH_STATES}
        assert max(map(abs, standing.values())) < 0.05, move


def test_every_fall_pair_is_reported_as_a_fall_and_nothing_else_is(rows):
    falls = {(r.state, r.action) for r in rows if r.fell}
    assert falls == set(table.pairs_of(Move.FALL))


def test_what_the_sim_does_where_the_table_story_differs(rows):
    """Skimmed slides stay put, as the table's slides do; the both-up crouch is not still."""
    # The sweeping foot skims a few mm over the floor: the body stays over the other foot.
    assert max(map(abs, dx_of(rows, Move.SLIDE).values())) < 0.01
    # Lowering a leg out of the crouch stands the body up on it and tips it along the leg, and
    # swinging a leg in the crouch drags the body.
    lowers = dx_of(rows, Move.LOWER)
    assert all(abs(lowers[(s, a)]) > 0.02 for s in CROUCH_STATES for a in (0, 2))
    swings = dx_of(rows, Move.SWING)
    assert all(abs(swings[(s, a)]) > 0.2 for s in CROUCH_STATES for a in (1, 3))


def test_a_plain_sweep_slides_as_the_old_body_did():
    """The plain "sweep" slide, kept for comparison: the sweeping leg catches the floor and
    throws the body, from a split stance a full stroke."""
    swept = sim.WalkerSim(slide="sweep")
    slides = {}
    for s, a in table.pairs_of(Move.SLIDE):
        swept.reset(s)
        swept.go(a)
        slides[(s, a)] = swept.last
    assert slides[(3, 1)].dx > 0.3 and slides[(12, 3)].dx > 0.3
    assert slides[(3, 3)].dx < -0.2 and slides[(12, 1)].dx < -0.2
    assert max(moved.flight for moved in slides.values()) > 0.1  # it hops


def test_walk_gait_walks_continuously(walker):
    walked = trials.walk_cycles(walker, trials.table_walk_policy(), 10, 1)
    assert walked.steps == 80 and walked.forward_pushes == 20
    assert walked.agree == walked.steps and walked.falls == 0
    assert walked.distance_per_push >= 0.25
    assert walked.distance == pytest.approx(sum(walked.dx))
    assert walked.speed == pytest.approx(walked.distance / (80 * walker.action_time))
    assert not any(w.number for w in walker.data.warning)


def test_gait_cache_walks_each_table_path_once():
    gaits = trials.GaitCache(steps=16)  # two cycles of the walk: the length is the cache's own
    policy = trials.table_walk_policy()
    other = policy.copy()
    other[0] = (policy[0] + 1) % 4  # state 0 is off the walk's path from state 1
    first = gaits.measure(policy)
    assert gaits.measure(other) is first and len(gaits) == 1
    assert first == trials.measure_gait(policy, steps=16) and first.steps == 16


def test_the_table_walk_is_walked_once_a_process_unless_the_body_is_a_users_file():
    from mjwalker.bodies import registry
    from mjwalker.lab.settings import SimSettings

    settings = SimSettings(friction=0.9)
    fresh = trials.measure_gait(trials.table_walk_policy(), settings, steps=16)
    reference = trials.table_walk(settings, 16)
    assert (reference.states, reference.dx, reference.energy) == (
        fresh.states,
        fresh.dx,
        fresh.energy,
    )
    assert (
        trials.table_walk(settings, 16) is reference and trials.table_walk(settings, 8).steps == 8
    )
    user_file = SimSettings(body=str(registry.shipped_maps()["dm_walker"]))  # it may be edited
    assert trials.table_walk(user_file, 8) is not trials.table_walk(user_file, 8)
