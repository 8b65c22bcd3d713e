"""Learning and its figures (mjwalker.learning): on the table and in the sim."""

import numpy as np
import pytest

from mjwalker import learning, settings, solvers, table, trials
from mjwalker.errors import InvalidArgumentError
from mjwalker.settings import LAB_Q_SETTINGS, QSettings, q_settings


def test_q_settings_fill_defaults_per_env():
    assert q_settings("table") == LAB_Q_SETTINGS == QSettings()
    assert q_settings("sim", eta=0.2) == QSettings(3000, 0.2, 0.1, 0.0, 1.0)
    assert q_settings("table", steps=None, q0=0.5).q0 == 0.5


def test_learning_on_the_table_reaches_the_optimum():
    learnt = learning.learn_on_table("walk", seed=0)
    assert learnt.result.steps == 10_000 and learnt.value_gap < 1e-6
    assert learnt.gait.reward_per_step == learnt.optimal_gait.reward_per_step == 0.25
    again = solvers.q_learning(table.Environment(0, "walk"), 10_000, seed=0)
    np.testing.assert_array_equal(learnt.result.Q, again.Q)  # the same run as the solver's


@pytest.fixture(scope="module")
def reference():
    return trials.measure_gait(trials.table_walk_policy())


def test_model_identification_finds_the_split_stance_scoot(reference):
    walked = learning.learn_in_sim("model", reference=reference)
    from_rest = learning.learn_in_sim("model", walk_budget=0, reference=reference)
    assert walked.steps <= 128 and walked.model is not None and walked.result is None
    assert from_rest.steps == 64
    # In physics a both-down slide from a split stance drags the unloaded back foot: the 2-step
    # scoot 0 -> 3 -> 0 outpaces the table's 8-step walk, and the probes from rest already see it.
    for learnt in (walked, from_rest):
        gait = solvers.gait_cycle(learnt.policy, table.TRANS, settings.WALK_START)
        assert {table.classify(s, a) for s, a in zip(gait.cycle, gait.actions, strict=True)} == {
            table.Move.SLIDE
        }
        assert learnt.speed_ratio > 1.2 and learnt.walked.falls == 0
    q = walked.model.rew + 0.9 * walked.model.value[walked.model.trans]
    np.testing.assert_array_equal(walked.Q, q)
    np.testing.assert_array_equal(walked.policy, solvers.greedy(q))


def test_q_learning_in_the_sim_finds_a_walking_gait_on_a_small_budget(reference):
    settings = q_settings("sim", steps=1500, epsilon_final=0.1)  # constant epsilon
    learnt = learning.learn_in_sim("q", q_settings=settings, seed=3, reference=reference)
    assert learnt.steps == 1500 and learnt.result.steps == 1500
    assert learnt.walked.falls == 0 and learnt.walked.speed > 0.9 * reference.speed
    assert learnt.reference is reference


def test_interrupted_learning_in_the_sim_is_not_measured(monkeypatch):
    from mjwalker.sim import WalkerSim

    original = WalkerSim.go
    calls = {"n": 0}

    def go_then_interrupt(self, a):
        calls["n"] += 1
        if calls["n"] > 40:
            raise KeyboardInterrupt
        return original(self, a)

    monkeypatch.setattr(WalkerSim, "go", go_then_interrupt)
    learnt = learning.learn_in_sim("q", seed=0, stop_on_interrupt=True)
    assert learnt.interrupted and learnt.steps == 40
    assert learnt.walked is None and learnt.reference is None


def test_unknown_method_is_rejected():
    with pytest.raises(InvalidArgumentError, match="unknown method 'sarsa'"):
        learning.learn_in_sim("sarsa")
