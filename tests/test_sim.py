import subprocess
import sys
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjwalker import sim, solvers, table, trials
from mjwalker.errors import InvalidArgumentError, ModelNotFoundError
from mjwalker.table import Move

CROUCH_STATES = {5, 6, 9, 10}  # both legs up: the body rests on its bent legs


@pytest.fixture(scope="module")
def walker():
    return sim.WalkerSim()


@pytest.fixture(scope="module")
def rows(walker):
    return trials.check(walker)


def test_model_compiles_with_named_elements_radians_and_implicitfast():
    model = sim.load_model()
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    names = {model.joint(i).name for i in range(model.njnt)}
    assert names == {"rootx", "rootz", "right_hip", "right_knee", "left_hip", "left_knee"}
    assert [model.actuator(i).name for i in range(model.nu)] == [
        "right_hip",
        "right_knee",
        "left_hip",
        "left_knee",
    ]
    assert np.all(np.abs(model.jnt_range) < np.pi)  # radians, not degrees
    assert all(model.geom(i).name for i in range(model.ngeom))
    assert all(model.body(i).name for i in range(1, model.nbody))


def test_home_keyframe_stands_in_state_3():
    model = sim.load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    body = sim.Body(model, data)
    assert sim.discretise(body.joint_angles()) == 3
    np.testing.assert_allclose(body.foot_heights(), 0.0, atol=2e-3)


def test_missing_model_is_a_clear_error(tmp_path):
    with pytest.raises(ModelNotFoundError, match="not found"):
        sim.load_model(tmp_path / "nope.xml")


@pytest.mark.parametrize("state", range(16))
def test_pose_targets_discretise_back_to_their_state(state):
    targets = np.concatenate([sim.pose_targets(p) for p in table.decode(state)])
    assert sim.discretise(targets) == state


def test_discretisation_thresholds():
    forward_down = sim.joint_targets(0.05, 0.0)
    back_down = sim.joint_targets(-0.05, 0.0)
    assert sim.leg_pose(*forward_down) is table.Pose.DOWN_FORWARD
    assert sim.leg_pose(*back_down) is table.Pose.DOWN_BACK
    just_up = (0.2 + sim.UP_THRESHOLD + 0.01, -2 * (sim.UP_THRESHOLD + 0.01))
    just_down = (0.2 + sim.UP_THRESHOLD - 0.01, -2 * (sim.UP_THRESHOLD - 0.01))
    assert sim.leg_pose(*just_up) is table.Pose.UP_FORWARD
    assert sim.leg_pose(*just_down) is table.Pose.DOWN_FORWARD
    # A down leg mid-stroke bends most, and still reads as down.
    assert sim.down_bend(0.0) < sim.UP_THRESHOLD < sim.UP_BEND


def test_down_leg_keeps_the_hip_level_through_a_stroke():
    for leg_angle in np.linspace(-sim.LEG_ANGLE, sim.LEG_ANGLE, 9):
        bend = sim.down_bend(leg_angle)
        height = 2 * sim.LINK_LENGTH * np.cos(bend) * np.cos(leg_angle)
        assert height == pytest.approx(sim.STAND_HEIGHT)


@pytest.mark.parametrize("state", range(16))
def test_reset_rests_on_the_floor(walker, state):
    walker.reset(state)
    feet, torso = walker.body.floor_contacts()
    assert walker.state == state and not torso
    for leg, pose in enumerate(table.decode(state)):
        if state in CROUCH_STATES:
            assert feet[leg]  # the crouch: both bent legs carry the body
        else:
            assert feet[leg] == (not pose.up)
    assert (walker.body.torso_z() < sim.FALL_HEIGHT) == (state in CROUCH_STATES)


def test_all_64_transitions_agree_with_the_table(rows):
    assert [(r.state, r.action) for r in rows if r.sim != r.expected] == []


def dx_of(rows, move):
    return {(r.state, r.action): r.dx for r in rows if r.move == move.value}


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
    """Both-down slides and the both-up crouch are not still, as the table pretends."""
    slides = dx_of(rows, Move.SLIDE)
    # From a split stance, sweeping the front foot back pushes the body forward (the back foot
    # slides), and sweeping the back foot forward pushes it back.
    assert slides[(3, 1)] > 0.15 and slides[(12, 3)] > 0.15
    assert slides[(3, 3)] < -0.15 and slides[(12, 1)] < -0.15
    # With both feet together, a slide only shuffles the body.
    assert all(abs(slides[(s, a)]) < 0.15 for s in (0, 15) for a in (1, 3))
    # Lowering a leg out of the crouch stands the body up on it and tips it along the leg.
    lowers = dx_of(rows, Move.LOWER)
    assert all(abs(lowers[(s, a)]) > 0.05 for s in CROUCH_STATES for a in (0, 2))


@pytest.fixture(scope="module")
def walk_policy():
    return solvers.policy_iteration(table.TRANS, table.REWARDS["walk"], 0.9).policy


def test_walk_gait_walks_continuously(walker, walk_policy):
    walked = trials.walk(walker, walk_policy, trials.transitions_for(walk_policy, 1, 20), 1)
    assert walked.transitions == 160 and walked.forward_pushes == 40
    assert walked.agree == walked.transitions and walked.falls == 0
    assert walked.distance_per_push >= 0.25
    assert not any(w.number for w in walker.data.warning)


def test_same_inputs_give_bit_identical_results(walk_policy):
    first, second = sim.WalkerSim(), sim.WalkerSim()
    a = trials.walk(first, walk_policy, 40, 1)
    b = trials.walk(second, walk_policy, 40, 1)
    assert a.dx == b.dx and first.data.qpos.tobytes() == second.data.qpos.tobytes()
    again = trials.walk(first, walk_policy, 40, 1)  # a reset restores the same rest state
    assert again.dx == a.dx


def test_info_describes_the_transition(walker):
    walker.reset(7)
    state, reward = walker.go(1)
    info = walker.info
    assert state == info["next_state"] == info["expected"] == 4
    assert reward == pytest.approx(info["dx"]) and info["x"] == pytest.approx(info["dx"])
    assert info["foot_contacts"] == (True, False) and not info["fell"]
    walker.go(2)  # lower the left leg
    walker.reset(4)
    _, reward = walker.go(0)  # lift the last down leg: a fall
    assert walker.info["fell"] and reward == pytest.approx(walker.info["dx"] - walker.fall_penalty)


@pytest.mark.parametrize("bad", [4, -1, 0.5, None, "1", True])
def test_bad_actions_are_rejected(walker, bad):
    walker.reset(0)
    with pytest.raises(InvalidArgumentError, match="action"):
        walker.go(bad)


def test_bad_settings_are_rejected():
    with pytest.raises(InvalidArgumentError, match="action_time"):
        sim.WalkerSim(action_time=0)
    with pytest.raises(InvalidArgumentError, match="state"):
        sim.WalkerSim(state=16)


def test_models_ship_inside_the_wheel(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(tmp_path),
            str(Path(__file__).resolve().parent.parent),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("mjwalker-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {"mjwalker/models/scene.xml", "mjwalker/models/walker.xml"} <= set(names)


def test_random_reset_draws_a_standing_state_from_the_seed(walker):
    drawn = [walker.reset("random", seed=seed) for seed in range(12)]
    assert set(drawn) <= set(sim.STANDING_STATES) and len(set(drawn)) > 3
    assert walker.reset("random", seed=5) == walker.reset("random", seed=5)
    with pytest.raises(InvalidArgumentError, match="state"):
        walker.reset("anywhere")
