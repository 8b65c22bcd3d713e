"""Q-learning a step at a time (mjwalker.clients.live): the same rule as q_learning, and its
keys."""

import numpy as np
import pytest

from mjwalker.clients import live
from mjwalker.core import validate
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.core.text import a_or_an
from mjwalker.lab import solvers, table
from mjwalker.lab.settings import SIM_Q_SETTINGS
from mjwalker.physics import trials


def learner(**options):
    return live.LiveLearner(table.Environment(0, "walk"), **options)


@pytest.mark.parametrize(
    "options",
    [
        {"steps": 10_000, "seed": 0},
        {"steps": 10_000, "seed": 3, "epsilon": 0.0},
        {"steps": 3000, "seed": 5, **SIM_Q_SETTINGS.options()},  # epsilon falling
        {"steps": 70_000, "seed": 1, "eta": 0.2, "epsilon": 0.5},  # past one chunk of draws
    ],
)
def test_it_learns_exactly_what_q_learning_learns(options):
    steps, seed = options.pop("steps"), options.pop("seed")
    result = solvers.q_learning(table.Environment(0, "walk"), steps, seed=seed, **options)
    live_learner = learner(steps=steps, seed=seed, **options)
    taken = [live_learner.step() for _ in range(steps)]
    assert np.array_equal(live_learner.Q, result.Q)  # bit for bit
    assert [step.action for step in taken] == result.actions.tolist()
    assert [step.explored for step in taken] == result.explored.tolist()
    assert np.array_equal(live_learner.greedy_policy(), result.policy)


def test_after_its_steps_it_goes_on_with_fresh_draws_and_the_final_epsilon():
    going_on = learner(steps=100, seed=0, epsilon=0.5, epsilon_final=0.1)
    assert going_on.epsilon == 0.5
    first = [going_on.step().action for _ in range(100)]
    assert going_on.epsilon == 0.1
    second = [going_on.step().action for _ in range(100)]
    assert first != second and going_on.steps == 200


def test_settings_can_change_between_steps_and_are_checked():
    changing = learner(seed=0, epsilon=0.3, epsilon_final=0.0, steps=1000)
    changing.skip(10)
    changing.epsilon = 0.5  # ends epsilon's fall
    changing.skip(500)
    assert changing.epsilon == 0.5
    changing.eta, changing.gamma = 0.1, 0.5
    for name, value in (("epsilon", 1.5), ("eta", 0.0), ("gamma", 1.0)):
        with pytest.raises(InvalidArgumentError, match=name):
            setattr(changing, name, value)


def test_reset_q_starts_again():
    resetting = learner(seed=0, q0=1.0)
    resetting.skip(300)
    resetting.reset_q()
    assert resetting.steps == 0 and resetting.last is None
    assert np.array_equal(resetting.Q, np.ones((16, 4)))
    assert resetting.recent_speed() is None


def test_the_gait_and_its_measured_speed():
    walker = live.LiveLearner(table.Environment(1, "walk"), seed=0, steps=20_000)
    walker.skip(20_000)
    gait = walker.gait(1)
    assert live.gait_name(gait) == "the 8-step walk"
    assert (
        live.describe_gait(gait) == "the 8-step walk (1 -> 2 -> 3 -> 7 -> 4 -> 8 -> 12 -> 13 -> 1)"
    )
    assert walker.gait_speed(gait) is None  # no body, no speed in m/s


def test_gaits_are_named_whichever_leg_goes_first():
    walk = solvers.gait_cycle(trials.table_walk_policy(), table.TRANS, 1)
    assert live.gait_name(walk) == "the 8-step walk"
    right = solvers.Gait([], [0, 3], [1, 1], float("nan"))
    left = solvers.Gait([], [0, 12], [3, 3], float("nan"))
    assert live.gait_name(right) == live.gait_name(left) == "the 2-step shuffle"
    assert live.gait_name(solvers.Gait([], [9, 8], [3, 3], 0.0)) == "a 2-step gait"


@pytest.mark.parametrize(("length", "name"), [(8, "an 8-step gait"), (11, "an 11-step gait")])
def test_an_unknown_gait_takes_the_right_article(length, name):
    # once "a 8-step gait"; no gait of the lab's 16 states runs to 18, so text.a_or_an says it
    assert live.gait_name(solvers.Gait([], list(range(length)), [3] * length, 0.0)) == name
    assert a_or_an("18-step gait") == "an 18-step gait" and a_or_an("0.8 ms") == "a 0.8 ms"


def code(name):
    return next(key.code for key in live.KEYS if key.name == name)


def test_keys_change_the_settings_within_their_bounds():
    controls = live.LearnControls(learner(seed=0, epsilon=0.1, eta=0.3, gamma=0.9))
    assert controls.apply(code("Up")) == "epsilon +0.05" and controls.learner.epsilon == 0.15
    for _ in range(30):
        controls.apply(code("Up"))
        controls.apply(code("Left"))
        controls.apply(code("Page_Up"))
    assert controls.learner.epsilon == 1.0 and controls.learner.eta == 0.05
    assert controls.learner.gamma == 0.99  # gamma stays below 1
    for _ in range(30):
        controls.apply(code("Down"))
        controls.apply(code("Right"))
        controls.apply(code("Page_Down"))
    assert controls.learner.epsilon == 0.0 and controls.learner.eta == 1.0
    assert controls.learner.gamma == 0.05
    assert controls.apply(32) is None  # Space is MuJoCo's


def test_speed_pause_skip_and_reset_keys():
    controls = live.LearnControls(learner(seed=0), speed=0.5)
    controls.apply(code("End"))
    assert controls.speed == 0.5  # the slowest is where it started
    speeds = []
    for _ in range(len(live.SPEEDS) + 2):
        controls.apply(code("Home"))
        speeds.append(controls.speed)
    assert speeds[0] == 1.0 and speeds[-1] == live.FULL_SPEED
    assert live.speed_label(controls.speed) == "full speed"
    controls.apply(code("Return"))
    assert controls.paused and controls.settings_line().endswith("; paused")
    controls.apply(code("Insert"))
    controls.apply(code("Insert"))
    controls.apply(code("Delete"))
    assert controls.skips == 2 and controls.reset


def test_the_keys_are_none_of_mujocos():
    # MuJoCo's viewer binds letters, digits, Space, Backspace, Escape, Tab, brackets, - and =
    taken = {32, 259, 256, 258, 45, 61, 91, 93} | set(range(48, 58)) | set(range(65, 91))
    assert not {key.code for key in live.KEYS} & taken
    assert len({key.code for key in live.KEYS}) == len(live.KEYS)


def test_the_overlay_names_what_happens():
    watched = learner(seed=0)
    assert dict(live.overlay_lines(watched))["state, action"] == "none yet"
    watched.skip(5)
    lines = dict(live.overlay_lines(watched))
    assert lines["actions learnt"] == "5" and lines["epsilon"] == "0.30"
    assert "greedy" in lines["state, action"] or "exploring" in lines["state, action"]
    assert lines["greedy gait"].endswith(")")


def test_a_bad_env_is_refused():
    with pytest.raises(TypeError, match=r"env\.state"):
        live.LiveLearner(object())
    with pytest.raises(InvalidArgumentError, match="steps"):
        learner(steps=validate.MAX_STEPS + 1)
