"""Learning and its figures (mjwalker.app.learning): on the table and in the sim."""

import numpy as np
import pytest

from mjwalker.app import learning
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import gaits, solvers, table
from mjwalker.lab.settings import LAB_Q_SETTINGS, QSettings, SimSettings, q_settings
from mjwalker.physics import trials
from mjwalker.physics.sim import WalkerSim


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
    return trials.table_walk()  # as learn_in_sim measures it: once a process


@pytest.fixture(scope="module")
def from_rest(reference):
    """Model identification from the 64 probes alone, without walking (two tests read it)."""
    return learning.learn_in_sim("model", walk_budget=0, reference=reference)


def test_model_identification_finds_a_sound_gait_and_says_which(reference, from_rest):
    walked = learning.learn_in_sim("model", reference=reference)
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


def test_an_energy_cost_makes_model_identification_learn_the_table_walk(reference, from_rest):
    """The scoot's skim costs more work than the walk's swing: charged for energy, the learner
    takes the walk."""
    costed = SimSettings(energy_cost_weight=0.01)
    learnt = learning.learn_in_sim("model", settings=costed, reference=reference)
    assert gaits.is_table_gait(learnt.gait) and learnt.walked.falls == 0
    assert learnt.walked.speed == pytest.approx(reference.speed)
    # the probes' rewards are the mission's minus the weight times each action's energy
    rows = trials.check(WalkerSim())
    energy = np.array([row.energy for row in rows]).reshape(table.N_STATES, table.N_ACTIONS)
    plain = from_rest.model.probed_rew  # the same probes, uncharged
    np.testing.assert_allclose(learnt.model.probed_rew, plain - 0.01 * energy)


def test_q_learning_in_the_sim_finds_a_walking_gait_on_a_small_budget(reference):
    settings = q_settings("sim", steps=200, epsilon_final=0.1)  # constant epsilon
    learnt = learning.learn_in_sim("q", q_settings=settings, seed=3, reference=reference)
    assert learnt.steps == 200 and learnt.result.steps == 200
    assert learnt.walked.falls == 0 and learnt.walked.speed > 0.9 * reference.speed
    assert learnt.reference is reference


def test_q_learning_charged_for_energy_learns_the_table_walk(reference):
    # A small budget: of seeds 0 to 15, only seed 7 has settled on the walk after 300 steps (2 and
    # 7 after 500), so that this can fail.
    settings = q_settings("sim", steps=300)
    costed = SimSettings(energy_cost_weight=0.01)
    learnt = learning.learn_in_sim(
        "q", q_settings=settings, seed=7, settings=costed, reference=reference
    )
    assert gaits.is_table_gait(learnt.gait) and learnt.walked.falls == 0
    assert learnt.walked.cost_of_transport == pytest.approx(reference.cost_of_transport)
    assert learnt.summary()["settings"]["energy_cost_weight"] == 0.01


def test_interrupted_learning_in_the_sim_is_not_measured(monkeypatch):
    from mjwalker.physics.sim import WalkerSim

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


SIM_Q = {"eta": 0.3, "epsilon": 0.2, "epsilon_final": 0.0, "q0": 1.0}


def test_one_body_of_a_batch_learns_exactly_as_q_learning_does():
    from mjwalker.physics.batch import WalkerBatch
    from mjwalker.physics.sim import WalkerSim

    with WalkerBatch(1, nthread=1, seed=7, state=3) as batch:
        batched = solvers.q_learning_batch(batch, 60, seed=11, **SIM_Q)
    alone = solvers.q_learning(WalkerSim(3, seed=batch.seeds[0]), 60, seed=11, **SIM_Q)
    for name in ("Q", "states", "actions", "rewards", "explored"):
        np.testing.assert_array_equal(getattr(batched, name), getattr(alone, name))


def test_bodies_explore_into_one_table_in_body_order_whatever_the_threads():
    from mjwalker.physics.batch import WalkerBatch

    runs = []
    for nthread in (1, 2):
        with WalkerBatch(3, nthread=nthread, seed=7) as batch:
            runs.append(solvers.q_learning_batch(batch, 50, seed=11, **SIM_Q))
            ends = batch.states
    one, two = runs
    for name in ("Q", "states", "actions", "rewards", "explored"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    assert one.steps == 51 and one.states.shape == (54,)  # rounded up to whole rounds of 3
    # Replayed from the history alone, body by body in each round, the table is the result.
    q = [[1.0] * 4 for _ in range(16)]
    for t, (action, reward) in enumerate(zip(one.actions, one.rewards, strict=True)):
        solvers.q_update(q, one.states[t], action, reward, one.states[t + 3], 0.3, 0.9)
    np.testing.assert_array_equal(np.array(q), one.Q)
    np.testing.assert_array_equal(one.states[:3], [0, 0, 0])  # the bodies' start states
    np.testing.assert_array_equal(one.states[-3:], ends)  # where each body's last one ended


# Actions each learnt gait is walked in the tests that compare runs rather than judge gaits: one
# 8-step cycle in place of EVALUATION_STEPS' ten (walks compared, not judged).
SHORT_WALK = 8


def test_learn_in_sim_with_bodies_is_reproducible_and_labelled(reference):
    q = q_settings("sim", steps=40)
    short = {"reference": reference, "evaluation_steps": SHORT_WALK}
    runs = [
        learning.learn_in_sim("q", q_settings=q, seed=2, bodies=4, nthread=n, **short)
        for n in (1, 2)
    ]
    np.testing.assert_array_equal(runs[0].Q, runs[1].Q)
    assert runs[0].steps == 40 and runs[0].summary()["bodies"] == 4
    one = learning.learn_in_sim("q", q_settings=q, seed=2, **short)
    assert one.bodies == 1 and "bodies" not in one.summary()
    with pytest.raises(InvalidArgumentError, match="several bodies learn by Q-learning"):
        learning.learn_in_sim("model", bodies=2)


def test_seeds_learnt_together_are_each_the_run_alone(reference):
    q = q_settings("sim", steps=40)
    short = {"reference": reference, "evaluation_steps": SHORT_WALK}
    together = learning.learn_seeds_in_sim([4, 5], q_settings=q, nthread=2, **short)
    for learnt in together:
        alone = learning.learn_in_sim("q", q_settings=q, seed=learnt.seed, **short)
        for name in ("Q", "states", "actions", "rewards", "explored"):
            np.testing.assert_array_equal(getattr(learnt.result, name), getattr(alone.result, name))
        assert learnt.walked == alone.walked and learnt.steps == alone.steps == 40
        assert learnt.walked.steps == SHORT_WALK
