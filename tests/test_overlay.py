"""What ``view --learn`` writes over the picture (mjwalker.clients.live.overlay_lines, the viewer's
names of states and actions) and its skip in chunks, without a window."""

import mujoco
import numpy as np

from mjwalker.app import reports
from mjwalker.bodies import registry
from mjwalker.clients import live, viewer
from mjwalker.lab import table
from mjwalker.lab.settings import SIM_Q_SETTINGS, SimSettings
from mjwalker.physics import sim

TRIPODS = registry.get("hexapod").leg_names


def table_learner(seed=0):
    return live.LiveLearner(
        table.Environment(0, "walk"), seed=seed, **live.learner_options(SIM_Q_SETTINGS)
    )


def test_a_skip_in_chunks_learns_what_one_skip_learns_and_tells_its_progress():
    chunked, whole = table_learner(), table_learner()
    progress = [live.skip_line(done, 500) for done in chunked.skipping(500)]
    assert whole.skip(500) == 500
    assert progress[:3] == [("skipping", f"{done}/500 actions") for done in (50, 100, 150)]
    assert len(progress) == 500 // live.SKIP_CHUNK and progress[-1][1] == "500/500 actions"
    assert np.array_equal(chunked.Q, whole.Q) and chunked.state == whole.state
    assert chunked.steps == whole.steps == 500 and chunked.last == whole.last
    # the same random draws from here on: the same next actions
    assert [chunked.step() for _ in range(50)] == [whole.step() for _ in range(50)]


def test_a_stopped_skip_in_chunks_stops_where_one_skip_stops():
    chunked, whole = table_learner(), table_learner()
    assert list(chunked.skipping(500, stop=lambda: chunked.steps == 120)) == [50, 100, 120]
    assert whole.skip(500, stop=lambda: whole.steps == 120) == 120
    assert np.array_equal(chunked.Q, whole.Q) and chunked.last == whole.last


def test_the_reward_row_names_the_action_it_belongs_to():
    learner = live.LiveLearner(table.Environment(0, "walk"), seed=0)
    assert dict(live.overlay_lines(learner))["reward"] == "none yet"
    learner.skip(2)  # seed 0: a0 from state 0, then a2 (explored) from state 1 into a crouch
    assert dict(live.overlay_lines(learner))["reward"] == "of a2 left up/down from state 1: -1.000"


def test_the_biped_s_actions_keep_table_1_s_names():
    assert tuple(table.action_name(action) for action in range(4)) == table.ACTION_NAMES
    assert table.describe_state(3) == "3  (right down&forward, left down&back)"


def test_the_hexapod_s_overlays_name_its_tripods_as_learn_does():
    # learn names the policy table's columns by the body's leg names
    header = reports.policy_table([0] * 16, leg_names=TRIPODS).splitlines()[0]
    assert TRIPODS == ("tripod_a", "tripod_b") and all(name in header for name in TRIPODS)
    assert [table.action_name(action, TRIPODS) for action in range(4)] == [
        "tripod_a up/down",
        "tripod_a back/forward",
        "tripod_b up/down",
        "tripod_b back/forward",
    ]
    walker = sim.WalkerSim(0, seed=0, settings=SimSettings(body="hexapod"))
    learner = live.LiveLearner(walker, seed=0)
    learner.step()  # seed 0: a0 from state 0
    lines = dict(live.overlay_lines(learner))
    assert lines["state, action"] == "0 -> a0 tripod_a up/down (lift), greedy"
    assert lines["reward"].startswith("of a0 tripod_a up/down from state 0: ")
    shown = viewer.Viewer(walker)._overlay(mujoco)  # view --body hexapod --manual
    state_and_last, keys = (f"{labels}\n{values}" for _, _, labels, values in shown)
    assert f"{walker.state}  (tripod_a " in state_and_last and ", tripod_b " in state_and_last
    assert "a2 tripod_b up/down" in keys
    assert not any(side in text for text in (state_and_last, keys) for side in ("right ", "left "))
