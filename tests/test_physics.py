"""Every action's physics figures (mjwalker.physics.measure.ActionPhysics), the reward's terms and
the slides.

The figures come from the model's sensors, recorded at every physics step; here they are checked
against independent sums over the same steps (MjData's own fields, stepped in Python), against
the timestep halved, and against the soundness targets in every standing move.
"""

import itertools
import math

import mujoco
import numpy as np
import pytest

from mjwalker.bodies.biped import BIPED
from mjwalker.lab import poses, table
from mjwalker.lab.settings import SimSettings
from mjwalker.physics import sim, trials
from mjwalker.physics.action import action_controls
from mjwalker.physics.measure import ACCEL_WINDOW, CONTROL_PERIOD
from mjwalker.physics.rules import reward

FRICTION_G = 1.0 * 9.81  # m/s^2: friction 1 times gravity
STANDING_MOVES = [
    (s, a)
    for s in table.STANDING_STATES
    for a in range(table.N_ACTIONS)
    if table.MOVES[s][a] is not table.Move.FALL
]


def stepped_in_python(walker: sim.WalkerSim, state: int, action: int) -> dict:
    """One action from rest in ``state``, stepped one mj_step at a time, with its figures summed
    from MjData's fields (not the sensors): power from ``actuator_force`` and the joints' speed
    before each step, contacts from ``data.contact``, the torso's velocity from ``qvel``."""
    walker.reset(state)
    model, data, b = walker.model, walker.data, walker.body
    dofs = [model.joint(name).dofadr[0] for name in BIPED.joints]
    actuators = [model.actuator(name).id for name in BIPED.joints]
    controls = action_controls(b, state, action, walker.steps, walker.settings.slide)
    power, airborne, velocity = [], [], []
    for row in controls:
        speeds = data.qvel[dofs].copy()
        velocity.append([data.qvel[b.rootx], data.qvel[b.rootz]])
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        # actuator_force and the contacts are of the state the step started from
        power.append(data.actuator_force[actuators] * speeds)
        airborne.append(not (data.contact.geom[: data.ncon] == b.floor).any())
    dt = model.opt.timestep
    n = round(CONTROL_PERIOD / dt)
    work = 0.0
    for start in range(0, len(power), n):
        window = np.array(power[start : start + n])
        work += np.maximum(window.mean(axis=0), 0.0).sum() * len(window) * dt
    m = round(ACCEL_WINDOW / dt)
    means = [np.mean(velocity[i : i + m], axis=0) for i in range(0, len(velocity), m)]
    accel = max(np.linalg.norm(np.subtract(b, a)) for a, b in itertools.pairwise(means))
    return {"energy": work, "flight": float(np.mean(airborne)), "peak_accel": accel / (m * dt)}


@pytest.mark.parametrize(
    ("slide", "state", "action"),
    [("skim", 7, 1), ("skim", 1, 0), ("skim", 3, 1), ("sweep", 15, 1), ("sweep", 0, 3)],
)
def test_the_figures_agree_with_independent_sums_over_the_physics_steps(slide, state, action):
    walker = sim.WalkerSim(slide=slide)
    expected = stepped_in_python(walker, state, action)
    walker.reset(state)
    walker.go(action)
    moved = walker.last
    assert moved.energy == pytest.approx(expected["energy"], rel=0.02)
    assert moved.flight == pytest.approx(expected["flight"], abs=0.005)
    assert moved.peak_accel == pytest.approx(expected["peak_accel"], rel=0.02)


def test_a_hop_shows_in_the_figures():
    """The plain sweep's slide from feet together: in the air a fifth of the action, thrown at
    well over friction x g, its sweeping foot sliding a decimetre."""
    walker = sim.WalkerSim(15, slide="sweep")
    walker.go(1)
    assert walker.last.flight > 0.15
    assert walker.last.peak_accel > 1.5 * FRICTION_G
    assert max(walker.last.slip) > 0.05


def test_the_walks_figures_hold_at_half_the_timestep():
    policy = trials.table_walk_policy()
    coarse, fine = (
        trials.walk(sim.WalkerSim(timestep=dt), policy, 40, 1) for dt in (0.001, 0.0005)
    )
    for figure in ("speed", "cost_of_transport", "peak"):
        assert getattr(fine, figure) == pytest.approx(getattr(coarse, figure), rel=0.03), figure
    assert sum(fine.energy) == pytest.approx(sum(coarse.energy), rel=0.03)
    assert coarse.flight_fraction == fine.flight_fraction == 0.0


def test_every_standing_move_from_rest_is_sound_with_skimmed_slides():
    """At most 1% of an action in the air and torso peaks of at most 1.5 x friction x g, in every
    move from rest with a leg down but the falls."""
    walker = sim.WalkerSim()
    for state, action in STANDING_MOVES:
        walker.reset(state)
        walker.go(action)
        moved = walker.last
        assert moved.flight <= 0.01, (state, action)
        assert moved.peak_accel <= 1.5 * FRICTION_G, (state, action)
        if table.MOVES[state][action] is table.Move.SLIDE:
            assert abs(moved.dx) < 0.01  # the body stays over the stance foot


def test_the_slide_designs_differ_only_in_the_slides():
    designs = {name: sim.WalkerSim(slide=name) for name in poses.SLIDE_DESIGNS}
    for state in range(table.N_STATES):
        for action in range(table.N_ACTIONS):
            ends = set()
            for walker in designs.values():
                walker.reset(state)
                walker.go(action)
                ends.add(walker.data.qpos.tobytes())
            sliding = table.MOVES[state][action] is table.Move.SLIDE
            assert len(ends) == (len(designs) if sliding else 1), (state, action)


def test_the_reward_terms_add_up_and_the_default_is_the_missions_reward():
    walker = sim.WalkerSim()
    for state, action in [(7, 1), (1, 2), (0, 1)]:
        walker.reset(state)
        walker.go(action)
        moved = walker.last
        terms = (moved.reward_forward, moved.reward_fall, moved.reward_energy, moved.reward_flight)
        assert moved.reward == sum(terms)
        # bit for bit: displacement plus the fall term, nothing else
        assert moved.reward == reward(moved.dx, moved.fell, 1.0)
        assert moved.reward_forward == moved.dx and moved.reward_energy == 0.0


def test_the_weights_weigh_each_term():
    weights = SimSettings(
        forward_reward_weight=2.0, energy_cost_weight=0.05, flight_cost_weight=3.0, slide="sweep"
    )
    plain, weighted = sim.WalkerSim(slide="sweep"), sim.WalkerSim(settings=weights)
    for walker in (plain, weighted):
        walker.reset(15)
        walker.go(1)  # a hop: every term is non-zero but the fall's
    a, b = plain.last, weighted.last
    assert (a.dx, a.energy, a.flight) == (b.dx, b.energy, b.flight)  # the same physics
    assert b.reward_forward == 2.0 * a.dx
    assert b.reward_energy == -0.05 * a.energy < 0
    assert b.reward_flight == -3.0 * a.flight < 0
    assert b.reward == pytest.approx(2.0 * a.dx - 0.05 * a.energy - 3.0 * a.flight)


def test_a_fall_is_charged_the_fall_penalty():
    walker = sim.WalkerSim(fall_penalty=0.7)
    state, action = table.pairs_of(table.Move.FALL)[0]
    walker.reset(state)
    walker.go(action)
    assert walker.last.fell and walker.last.reward_fall == -0.7


def test_the_cost_of_transport_is_work_per_weight_and_distance():
    walker = sim.WalkerSim()
    walked = trials.walk(walker, trials.table_walk_policy(), 16, 1)
    mass = walker.model.body_mass.sum()
    assert walker.weight == pytest.approx(mass * 9.81)
    assert walked.cost_of_transport == pytest.approx(
        sum(walked.energy) / (walker.weight * walked.distance)
    )
    assert 0.5 < walked.cost_of_transport < 1.0
    policy = np.zeros(16, int)
    policy[4], policy[7] = 1, 2  # push back, then lower
    backwards = trials.walk(walker, policy, 2, 4)
    assert backwards.distance < 0 and math.isinf(backwards.cost_of_transport)
