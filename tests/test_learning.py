"""Learning and its figures (mjwalker.learning): on the table and in the sim."""

import numpy as np
import pytest

from mjwalker import gaits, learning, solvers, table, trials
from mjwalker.errors import InvalidArgumentError
from mjwalker.settings import LAB_Q_SETTINGS, QSettings, SimSettings, q_settings
from mjwalker.sim import WalkerSim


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


def test_model_identification_finds_a_sound_gait_and_says_which(reference):
    walked = learning.learn_in_sim("model", reference=reference)
    from_rest = learning.learn_in_sim("model", walk_budget=0, reference=reference)
    assert walked.steps <= 128 and walked.model is not None and walked.result is None
    assert from_rest.steps == 64
    # A skimmed slide moves nothing, so with the mission's reward the scoot (slide, lift, push,
    # lower: one push in four actions) ties the walk (two in eight), as on the table.
    for learnt in (walked, from_rest):
        assert gaits.story(learnt.gait) == "the 4-step scoot: slide, lift, push, lower"
        assert not gaits.is_table_gait(learnt.gait)
        assert learnt.speed_ratio == pytest.approx(1.0, abs=0.03) and learnt.walked.falls == 0
        assert learnt.walked.flight_fraction <= 0.01 and learnt.walked.peak <= 14.7
    summary = walked.summary()
    assert summary["gait"] == "the 4-step scoot: slide, lift, push, lower"
    assert summary["is_table_gait"] is False
    assert summary["cost_of_transport"] > summary["table_walk"]["cost_of_transport"]
    q = walked.model.rew + 0.9 * walked.model.value[walked.model.trans]
    np.testing.assert_array_equal(walked.Q, q)
    np.testing.assert_array_equal(walked.policy, solvers.greedy(q))


def test_an_energy_cost_makes_model_identification_learn_the_table_walk(reference):
    """The scoot's skim costs more work than the walk's swing: charged for energy, the learner
    takes the walk."""
    costed = SimSettings(energy_cost_weight=0.01)
    learnt = learning.learn_in_sim("model", settings=costed, reference=reference)
    assert gaits.is_table_gait(learnt.gait) and learnt.walked.falls == 0
    assert learnt.walked.speed == pytest.approx(reference.speed)
    # the probes' rewards are the mission's minus the weight times each action's energy
    rows = trials.check(WalkerSim())
    energy = np.array([row.energy for row in rows]).reshape(table.N_STATES, table.N_ACTIONS)
    plain = learning.learn_in_sim("model", walk_budget=0, reference=reference)
    np.testing.assert_allclose(learnt.model.probed_rew, plain.model.probed_rew - 0.01 * energy)


def test_q_learning_in_the_sim_finds_a_walking_gait_on_a_small_budget(reference):
    settings = q_settings("sim", steps=1500, epsilon_final=0.1)  # constant epsilon
    learnt = learning.learn_in_sim("q", q_settings=settings, seed=3, reference=reference)
    assert learnt.steps == 1500 and learnt.result.steps == 1500
    assert learnt.walked.falls == 0 and learnt.walked.speed > 0.9 * reference.speed
    assert learnt.reference is reference


def test_q_learning_charged_for_energy_learns_the_table_walk(reference):
    settings = q_settings("sim", steps=1500)
    costed = SimSettings(energy_cost_weight=0.01)
    learnt = learning.learn_in_sim(
        "q", q_settings=settings, seed=3, settings=costed, reference=reference
    )
    assert gaits.is_table_gait(learnt.gait) and learnt.walked.falls == 0
    assert learnt.walked.cost_of_transport == pytest.approx(reference.cost_of_transport)
    assert learnt.summary()["settings"]["energy_cost_weight"] == 0.01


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
