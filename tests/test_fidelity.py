"""The body measured as an instrument (mjwalker.physics.fidelity): pushes within the legs' reach, no
flight, feet on and not in the floor, margins, a converged timestep, and physics variations."""

import dataclasses
import json
import math

import numpy as np
import pytest

from mjwalker.app import cli
from mjwalker.bodies.biped import BIPED
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import poses, settings, table
from mjwalker.lab.settings import EVALUATION_STEPS
from mjwalker.physics import fidelity, sim, trials, variations
from mjwalker.physics.model import load_model

MM = 1e-3


@pytest.fixture(scope="module")
def measured():
    """The default body's figures, its walk EVALUATION_STEPS (80) actions long, not WALK_STEPS'
    160: every claim below holds push by push and step by step."""
    return fidelity.measure(walk_steps=EVALUATION_STEPS)


CONVERGENCE_STEPS = 40  # the walk of each timestep's run


@pytest.fixture(scope="module")
def converged():
    """The timestep convergence's runs (the model's timestep, halved, halved again) and their
    figures, as the fidelity command batches them."""
    runs = variations.convergence_runs(halvings=2, steps=CONVERGENCE_STEPS)
    return runs, variations.gait_runs(runs)


def test_stroke_is_the_hip_travel_over_a_fixed_rolling_foot():
    # 2 x hip height over the foot centre x tan(th), plus the sphere rolling through 2 th
    expected = 2 * poses.STAND_HEIGHT * math.tan(poses.LEG_ANGLE) + poses.FOOT_RADIUS * (
        2 * poses.LEG_ANGLE
    )
    assert fidelity.stroke(load_model(), BIPED) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("name", ["biped", "hexapod"])
def test_every_push_from_rest_goes_as_far_as_its_legs_readings_say(name):
    walker = sim.WalkerSim(body=name)
    length = fidelity.stroke(walker.model, walker.layout)
    forward, back = (poses.pose_targets(p) for p in (table.Pose.DOWN_FORWARD, table.Pose.DOWN_BACK))
    for leg in range(len(walker.body.layout.legs)):  # every leg's targets travel one stroke
        travel = fidelity.leg_travel(walker.model, walker.layout, leg, forward, back)
        assert travel == pytest.approx(length)
    accounts = fidelity.push_accounts(walker)
    assert [(push.state, push.action) for push in accounts] == [(7, 1), (11, 1), (13, 3), (14, 3)]
    for push in accounts:
        # The servos carry the joints past their targets' difference (up to 2.5%); the hips go
        # where the joints took them over feet that barely slip, the tilt (hexapod) aside.
        assert 0.98 * length <= push.travel <= 1.025 * length
        assert abs(push.slip) <= 0.005 * length
        assert abs(push.residual) <= 0.25 * MM + 0.5 * push.tilt  # m: hips 0.49 m up
        assert push.dx <= 1.025 * length


def test_pushes_move_the_body_as_far_as_the_leg_carries_it(measured):
    walk, check = measured.walk, measured.check
    assert check.pushes.count == 4 and walk.pushes.count == EVALUATION_STEPS // 4
    for pushes in (check.pushes, walk.pushes):
        assert 0.9 <= pushes.stroke_ratio_min <= pushes.stroke_ratio_max <= 1.02
    per_push = walk.distance / walk.pushes.count / measured.stroke
    assert 0.9 <= per_push <= 1.02
    # quasi-static: the torso's peak acceleration is well inside what friction can give
    assert walk.pushes.friction_use < 0.7


def test_the_walk_never_leaves_the_ground_and_feet_neither_slide_nor_sink(measured):
    walk = measured.walk
    assert walk.agree == walk.steps == EVALUATION_STEPS and walk.falls == 0
    assert walk.physics_steps == EVALUATION_STEPS * 800 and walk.flight_steps == 0
    assert walk.pushes.slip_max <= 5 * MM and walk.pushes.slip_net_max <= 1 * MM
    assert max(walk.penetration_max, measured.check.penetration_max) <= 3 * MM


def test_every_standing_move_and_every_known_gait_is_sound(measured):
    moves = {move.move: move for move in measured.check.moves}
    assert set(moves) == {move.value for move in table.Move} | {"crouch"}
    assert sum(move.pairs for move in moves.values()) == 64
    for name, move in moves.items():
        assert move.sound is (None if name in ("fall", "crouch") else True), name
    assert moves["slide"].flight_max == 0.0 and abs(moves["slide"].dx_max) < 0.01
    judged = {gait.gait.split(":")[0]: gait for gait in measured.gaits}
    assert set(judged) == {"the 8-step walk", "the 4-step scoot", "the 2-step shuffle"}
    assert all(gait.sound for gait in judged.values())
    walk = judged["the 8-step walk"]
    assert walk.speed == pytest.approx(measured.walk.speed, rel=0.01)
    assert walk.cost_of_transport < judged["the 4-step scoot"].cost_of_transport


def test_the_sweep_slide_is_reported_unsound():
    walker = sim.WalkerSim(slide="sweep")
    moves = {move.move: move for move in fidelity.move_figures(walker, trials.check(walker))}
    assert moves["slide"].sound is False and moves["slide"].flight_max > 0.1
    assert all(m.sound is not False for name, m in moves.items() if name != "slide")


def test_fall_margins(measured):
    assert measured.check.agree == 64 and measured.check.falls_as_table
    assert measured.walk_margin >= 30 * MM and measured.crouch_margin >= 30 * MM


def test_halving_the_timestep_leaves_a_short_walk_where_it_was(converged):
    runs, found = converged
    assert [run.settings["timestep"] for run in runs] == [1e-3, 5e-4, 2.5e-4]
    for run in found:
        assert run["check_agree"] == 64 and run["walk_agree"] == 40 and run["falls"] == 0
        for key in ("speed", "distance_per_push"):
            assert run[key] == pytest.approx(found[0][key], rel=0.03), key


@pytest.mark.parametrize(
    "variation",
    [
        {"friction": 0.6, "slope": 5.0, "torso_mass_scale": 1.3, "kp_scale": 0.7},
        {"friction": 1.5, "slope": -5.0, "leg_mass_scale": 1.3, "kp_scale": 1.3},
        {"torso_mass_scale": 0.7, "leg_mass_scale": 0.7, "joint_noise": 0.02},
    ],
)
def test_corners_of_the_variation_ranges_still_walk(variation):
    figures = variations.gait_figures(40, seed=0, **variation)
    assert figures["check_agree"] == 64 and figures["walk_agree"] == 40 and figures["falls"] == 0


def test_physics_settings_change_the_model_relative_to_the_model_as_loaded():
    walker = sim.WalkerSim(friction=0.7, slope=10.0, torso_mass_scale=2.0, kp_scale=0.5)
    model, nominal = walker.model, load_model()
    for name in ("floor", "right_foot", "left_foot"):
        assert model.geom(name).friction[0] == 0.7
    g = np.linalg.norm(nominal.opt.gravity)
    np.testing.assert_allclose(
        model.opt.gravity, [-g * math.sin(math.radians(10)), 0, -g * math.cos(math.radians(10))]
    )
    torso = model.body("torso").id
    assert model.body_mass[torso] == 2 * nominal.body_mass[torso]
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 0.5 * nominal.actuator_gainprm[:, 0])
    walker.configure(torso_mass_scale=2.0)  # relative to the model as loaded: never compounds
    assert model.body_mass[torso] == 2 * nominal.body_mass[torso]
    assert walker.settings.friction == 0.7  # unchanged fields keep their values
    walker.configure(settings.SimSettings())
    assert model.geom("floor").friction[0] == nominal.geom("floor").friction[0]
    np.testing.assert_array_equal(model.opt.gravity, nominal.opt.gravity)


def test_timestep_setting_keeps_the_action_time():
    walker = sim.WalkerSim(timestep=0.0005)
    assert walker.model.opt.timestep == 0.0005 and walker.n_substeps == 1600
    assert walker.steps.chunk == 4  # targets still move every 2 ms


def test_an_action_too_short_for_the_timestep_names_the_minimum():
    with pytest.raises(InvalidArgumentError, match=r"too short .* use at least 0\.0"):
        sim.WalkerSim(action_time=0.003)


def test_joint_noise_comes_from_the_seeded_generator():
    def walk(seed):
        walker = sim.WalkerSim(joint_noise=0.3, seed=seed)
        return trials.walk(walker, trials.table_walk_policy(), 24, 1)

    assert walk(4).states == walk(4).states != walk(5).states
    assert walk(4).agree < 24  # 0.3 rad of noise misreads some states
    walker = sim.WalkerSim(joint_noise=0.3)
    walker.reset(1, seed=4)  # reseeding a sim reseeds its noise
    assert trials.walk(walker, trials.table_walk_policy(), 24, 1).states == walk(4).states


def test_gymnasium_env_randomises_physics_at_each_reset():
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env

    env = gym.make("mjwalker/WalkerSim-v0", randomise=True, action_time=0.4)
    check_env(env.unwrapped)
    _, first = env.reset(seed=11)
    _, second = env.reset()
    _, again = env.reset(seed=11)
    assert first["variation"] == again["variation"] != second["variation"]
    for name, (low, high) in settings.VARIATION_RANGES.items():
        assert low <= first["variation"][name] <= high
    varied = env.unwrapped.sim.settings
    assert varied.action_time == 0.4 and varied.friction == again["variation"]["friction"]
    env.close()


def test_dm_env_steps_the_varied_physics():
    import mjwalker.clients.dm

    env = mjwalker.clients.dm.load(seed=0, friction=0.8, slope=-3.0)
    model = env.physics.model
    assert model.geom_friction[model.name2id("floor", "geom"), 0] == 0.8
    assert model.opt.gravity[0] > 0  # downhill: gravity leans forward
    env.reset()
    walker = sim.WalkerSim(0, friction=0.8, slope=-3.0)
    assert env.step(1).reward == pytest.approx(walker.go(1)[1], abs=1e-9)


def test_fidelity_command_writes_the_map_and_the_figures(
    capsys, tmp_path, monkeypatch, measured, converged
):
    def default_body(body):  # the module's fidelity.measure(), made once
        assert body == "biped"
        return measured

    monkeypatch.setattr(variations, "measure", default_body)
    monkeypatch.setattr(variations, "SWEEPS", {"friction": [0.5, 1.0]})
    swept, drawn = variations.sweep_runs, variations.random_runs
    # the module's convergence runs, and 16-action walks: the two frictions, the one variation
    monkeypatch.setattr(variations, "convergence_runs", lambda: converged[0])
    monkeypatch.setattr(variations, "sweep_runs", lambda: swept(steps=16))
    monkeypatch.setattr(
        variations,
        "random_runs",
        lambda count, seed: [dataclasses.replace(r, steps=16) for r in drawn(count, seed)],
    )
    runs, found = converged
    batched, known = variations.gait_runs, dict(zip(map(repr, runs), found, strict=True))

    def gait_runs(runs, nthread, body):  # the convergence runs' figures, as the module found them
        fresh = iter(batched([run for run in runs if repr(run) not in known], nthread, body))
        return [known[repr(run)] if repr(run) in known else next(fresh) for run in runs]

    monkeypatch.setattr(variations, "gait_runs", gait_runs)
    code = cli.main(["fidelity", "--variations", "1", "--out-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0 and "kinematic stroke" in out and "random variations: 1/1" in out
    figures = json.loads((tmp_path / "fidelity.json").read_text())
    assert figures["walk"]["flight_steps"] == 0 and len(figures["convergence"]) == 3
    assert figures["convergence"][2] == {"timestep": 2.5e-4, **found[2]}
    assert [run["value"] for run in figures["sweeps"]["friction"]] == [0.5, 1.0]
    assert (tmp_path / "fidelity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_gait_runs_in_one_batch_are_bit_identical_to_one_at_a_time_at_any_thread_count():
    runs = [
        variations.GaitRun({"friction": 0.6, "joint_noise": 0.05}, 16, seed=3),
        variations.GaitRun({"action_time": 0.4}, 8),  # 400 physics steps an action, not 800
        *(dataclasses.replace(run, steps=16) for run in variations.random_runs(1, seed=1)),
    ]
    one_at_a_time = [variations.gait_figures(r.steps, r.seed, **r.settings) for r in runs]
    assert variations.gait_runs(runs, nthread=1) == one_at_a_time
    assert variations.gait_runs(runs, nthread=2) == one_at_a_time
