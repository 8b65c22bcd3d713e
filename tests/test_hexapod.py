"""The six-legged body (mjwalker.bodies.hexapod): its generated model, its tripods, its walk in 3D,
and
the statics of stage 2 (one leg at a time)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjwalker.app import cli
from mjwalker.bodies import hexapod, registry
from mjwalker.bodies.biped import BIPED
from mjwalker.bodies.hexapod import HEXAPOD
from mjwalker.bodies.layout import model_dir
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab import poses, table
from mjwalker.lab.settings import EVALUATION_STEPS, WALK_START
from mjwalker.physics import fidelity, statics, trials
from mjwalker.physics.measure import Body, orientation
from mjwalker.physics.model import gravity, load_model
from mjwalker.physics.sim import WalkerSim

MODELS = Path(__file__).resolve().parent.parent / "models"
SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


@pytest.fixture(scope="module")
def model():
    return load_model(body="hexapod")


@pytest.fixture(scope="module")
def walker():
    return WalkerSim(body="hexapod", seed=0)


@pytest.fixture(scope="module")
def checked(walker):
    return trials.check(walker)


@pytest.fixture(scope="module")
def walked(walker):
    """The table's walk, EVALUATION_STEPS (80) actions, with every physics step's tilt."""
    tilts = []
    walker.watch(lambda: tilts.append(walker.body.orientation()[3]), walker.model.opt.timestep)
    try:
        report = trials.walk(walker, trials.table_walk_policy(), EVALUATION_STEPS, WALK_START)
    finally:
        walker.watch(None)
    return report, np.array(tilts)


# -- the model -------------------------------------------------------------------------------------


def test_the_committed_model_is_what_the_generator_writes():
    assert (MODELS / "hexapod.xml").read_text() == hexapod.compose_robot().to_xml()
    assert (MODELS / "hexapod_scene.xml").read_text() == hexapod.compose_scene().to_xml()


def test_model_has_a_free_root_named_elements_and_its_sensors(model):
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and model.joint(0).name == "root"
    assert model.nu == 12 and [model.actuator(i).name for i in range(model.nu)] == (HEXAPOD.joints)
    assert all(model.geom(i).name for i in range(model.ngeom))
    assert all(model.body(i).name for i in range(1, model.nbody))
    assert all(model.site(i).name for i in range(model.nsite)) and (model.site_group == 5).all()
    assert [model.sensor(i).name for i in range(model.nsensor)] == list(HEXAPOD.sensors)
    assert np.all(np.abs(model.jnt_range[1:]) < np.pi)  # radians
    assert {"side", "perspective"} <= {model.camera(i).name for i in range(model.ncam)}


def test_home_keyframe_stands_in_state_3_on_six_feet(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    walker_body = Body(model, data, HEXAPOD)
    assert HEXAPOD.discretise(walker_body.joint_angles()) == 3
    np.testing.assert_allclose(walker_body.foot_heights(), 0.0, atol=2e-3)
    mujoco.mj_step(model, data, 500)  # it stays up on its own six feet
    weight = float(model.body_mass.sum()) * gravity(model)
    np.testing.assert_allclose(walker_body.foot_forces().sum(), weight, rtol=0.02)
    assert not walker_body.reading().down


def test_random_controls_over_every_actuator_range_raise_no_warning(model, tmp_path, monkeypatch):
    """Menagerie's model test, as tests/test_model.py runs it on the biped."""
    monkeypatch.chdir(tmp_path)
    assert model.actuator_ctrllimited.all() and model.nkey >= 1
    low, high = model.actuator_ctrlrange.T
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for key in range(model.nkey):
        mujoco.mj_resetDataKeyframe(model, data, key)
        controls = [rng.uniform(low, high) for _ in range(100)]
        for actuator in range(model.nu):
            for end in (low, high):
                ctrl = data.ctrl.copy()
                ctrl[actuator] = end[actuator]
                controls.append(ctrl)
        for ctrl in controls:
            data.ctrl[:] = ctrl
            mujoco.mj_step(model, data, 20)
            warned = [mujoco.mjtWarning(i).name for i in np.flatnonzero(data.warning.number)]
            assert not warned, f"keyframe {model.key(key).name}: MuJoCo warned {warned}"


def test_a_biped_scene_is_not_a_hexapod(tmp_path):
    with pytest.raises(Exception, match="not the hexapod walker model"):
        load_model(model_dir() / "scene.xml", body="hexapod")


# -- tripods ---------------------------------------------------------------------------------------


def test_tripods_are_the_tables_two_legs():
    a, b = hexapod.TRIPODS
    assert a == ("front_left", "middle_right", "rear_left")
    assert set(b) == set(hexapod.LEGS) - set(a)
    # each tripod straddles the body: legs on both sides, one at each station
    for tripod in hexapod.TRIPODS:
        assert {leg.split("_")[0] for leg in tripod} == set(hexapod.STATIONS)
        assert {leg.split("_")[1] for leg in tripod} == set(hexapod.SIDES)


def test_a_tripod_reads_as_a_pose_only_when_its_legs_agree():
    legs = [table.Pose.DOWN_FORWARD] * 3 + [table.Pose.UP_BACK] * 3
    angles = np.concatenate([poses.pose_targets(pose) for pose in legs])
    assert HEXAPOD.discretise(angles) == table.encode([3, 1])
    assert not HEXAPOD.split(angles)
    angles[0:2] = poses.pose_targets(table.Pose.UP_FORWARD)  # one leg of tripod A lifts
    assert HEXAPOD.split(angles)
    assert HEXAPOD.discretise(angles) == table.encode([3, 1])  # read by its majority


def test_body_reads_orientation_from_the_free_root():
    roll, pitch, yaw, tilt = orientation(
        [math.cos(0.05), 0.0, 0.0, math.sin(0.05)]  # 0.1 rad about z
    )
    assert yaw == pytest.approx(0.1) and roll == pitch == tilt == pytest.approx(0.0)
    roll, _, _, tilt = orientation([math.cos(0.1), math.sin(0.1), 0.0, 0.0])
    assert roll == pytest.approx(0.2) and tilt == pytest.approx(0.2)


# -- the check and the walk ------------------------------------------------------------------------


def test_check_agrees_64_of_64_and_falls_exactly_at_the_tables_fall_pairs(walker, checked):
    assert trials.agreement(checked) == table.N_STATES * table.N_ACTIONS
    assert trials.falls_as_table(checked)
    assert not any(row.split for row in checked)
    # every standing move of the check is sound (no flight, no jolt: falls and the crouch are
    # excepted, as on the biped), the backward pushes too
    assert max(row.flight for row in checked if row.move is not table.Move.FALL) == 0.0
    moves = fidelity.move_figures(walker, checked)
    assert all(move.sound for move in moves if move.sound is not None)
    assert {move.move for move in moves if move.sound} >= {"forward push", "backward push"}


def test_the_tripod_walk_holds_its_targets(walker, walked):
    report, tilts = walked
    assert report.agree == report.steps == EVALUATION_STEPS and report.falls == 0
    assert report.flight_fraction == 0.0
    stroke = fidelity.stroke(walker.model, walker.layout)
    assert 0.9 <= report.distance_per_push / stroke <= 1.02
    assert tilts.max() <= 0.05  # rad, at every physics step
    assert abs(report.sideways) <= 0.01 * report.distance  # drift
    assert abs(report.yaw) <= 0.02 * report.distance / 10.0  # rad per 10 m
    # The tripod walks as fast as the railed biped, within 5%.
    assert report.speed == pytest.approx(trials.table_walk().speed, rel=0.05)  # the biped's


def test_info_and_json_carry_the_free_bodys_figures(capsys):
    code = cli.main(["check", "--body", "hexapod", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == 0 and payload["agree"] == 64 and payload["settings"]["body"] == "hexapod"
    assert {"y_position", "roll", "pitch", "yaw", "tilt", "split"} <= set(payload["rows"][0])


def test_bad_body_is_one_line_and_exit_code_2(capsys):
    with pytest.raises(SystemExit) as stopped:  # argparse's own exit, with its one line
        cli.main(["walk", "--body", "octopod"])
    assert stopped.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown body 'octopod'" in err
    assert cli.main(["check", "--body", "hexapod_legs"]) == 2
    assert "hexapod_stage2.py" in capsys.readouterr().err


def test_gym_dm_and_batch_take_the_body():
    import gymnasium as gym

    from mjwalker.clients import dm
    from mjwalker.physics.batch import WalkerBatch

    env = gym.make("mjwalker/WalkerSim-v0", body="hexapod")
    state, _ = env.reset(seed=0, options={"state": 1})
    state, _, _, _, info = env.step(1)
    assert state == 2 and {"y_position", "roll", "pitch", "yaw"} <= set(info)
    environment = dm.load(seed=0, body="hexapod", start_state=1)
    assert environment.reset().observation["joint_angles"].shape == (12,)
    assert int(environment.step(1).observation["state"]) == 2
    with WalkerBatch(2, nthread=2, body="hexapod") as bodies:
        bodies.reset(1)
        states, _ = bodies.go([1, 0])
    assert states.tolist() == [2, 0]


def test_the_biped_keeps_its_rail_and_zero_free_body_figures():
    walker = WalkerSim(seed=0)
    walker.go(1)
    info = walker.info
    assert walker.layout is BIPED
    assert info["y_position"] == info["roll"] == info["pitch"] == info["yaw"] == 0.0
    with pytest.raises(InvalidArgumentError, match="unknown body 'tripod'"):
        WalkerSim(body="tripod")


# -- stage 2: one leg at a time --------------------------------------------------------------------


def test_support_margin_of_a_polygon():
    square = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    assert hexapod.support_margin([0, 0], square) == pytest.approx(1.0)
    assert hexapod.support_margin([0.5, 0], square) == pytest.approx(0.5)
    assert hexapod.support_margin([2, 0], square) == pytest.approx(-1.0)
    assert hexapod.support_margin([0, 0], square[:2]) == -math.inf  # two feet: no polygon
    collinear = np.array([[0, 0], [1, 0], [2, 0]], dtype=float)
    assert hexapod.support_margin([1, 0], collinear) == -math.inf


@pytest.fixture(scope="module")
def derived():
    return statics.derive(load_model(body="hexapod", textures=False))


def test_statics_derived_table_of_six_legs(derived):
    n_legs = 6
    assert derived.falls.shape == (4096, 12) and derived.trans == table.transition_table(n_legs)
    all_down = table.encode([table.Pose.DOWN_BACK] * n_legs)
    assert derived.standing[all_down] and not derived.falls[all_down].any()
    # a tripod stands, and lifting one of its legs tips it
    a_down = table.encode([0, 0, 0, 1, 1, 1])
    assert derived.standing[a_down]
    assert all(derived.falls[a_down, 2 * leg] for leg in range(3))
    # the crouch (no leg down) and a body on two feet do not stand
    assert not derived.standing[table.encode([1] * n_legs)]
    assert not derived.standing[table.encode([0, 0, 1, 1, 1, 1])]
    # the table's own fall rule is a special case: lifting the last down leg
    for state, action in [(s, a) for s in range(0, 4096, 97) for a in range(12)]:
        if table.classify(state, action, n_legs) is table.Move.FALL and derived.standing[state]:
            assert derived.falls[state, action]


def test_stage_2_probes_follow_the_statics_on_a_sample(derived):
    from mjwalker.physics import stage2

    pairs = [
        (table.encode([0] * 6), 0),  # lift a leg from six down: stands
        (table.encode([0, 0, 0, 1, 1, 1]), 0),  # lift a leg of the standing tripod: falls
        (table.encode([0, 0, 0, 1, 1, 1]), 7),  # swing an up leg over the tripod: stands
        (table.encode([0, 0, 0, 0, 1, 1]), 7),  # swing over four feet: stands
    ]
    run = stage2.probe(pairs, nthread=2, bodies=4)
    fell = {(p.state, p.action): p.fell for p in run.probes}
    assert fell == {(s, a): bool(derived.falls[s, a]) for s, a in pairs}
    assert [fell[pair] for pair in pairs] == [False, True, False, False]
    assert all(stage2.agrees(p, derived) for p in run.probes)


def test_scripts_check_the_model_and_draw_the_pictures(tmp_path):
    done = subprocess.run([sys.executable, str(SCRIPTS / "make_hexapod.py"), "--check"])
    assert done.returncode == 0
    subprocess.run(
        [
            sys.executable,
            str(SCRIPTS / "pictures.py"),
            "--out",
            str(tmp_path),
            "--walk-actions",
            "16",
        ],
        check=True,
        capture_output=True,
    )
    for name in (*(f"{body}.png" for body in registry.table_bodies()), "hexapod_walk.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_a_video_of_the_hexapod_from_its_3d_camera(tmp_path):
    from mjwalker.clients import render
    from mjwalker.lab.settings import SimSettings

    recorded = render.record_walk(
        trials.table_walk_policy(),
        tmp_path / "hexapod.gif",
        seconds=1.6,
        width=64,
        height=48,
        camera=HEXAPOD.camera,
        settings=SimSettings(body="hexapod"),
    )
    assert recorded["frames"] == 48 and (tmp_path / "hexapod.gif").stat().st_size > 0


def test_walks_take_a_policy_of_the_bodys_own_table():
    walker = WalkerSim(body="hexapod_legs", seed=0)
    assert (walker.n_states, walker.n_actions) == (4096, 12)
    standing = table.encode([table.Pose.DOWN_BACK] * 6)
    policy = np.zeros(4096, dtype=int)
    policy[standing] = 0  # lift the front left leg: five feet still down
    walked = trials.walk(walker, policy, 1, standing)
    assert walked.agree == 1 and walked.falls == 0
    with pytest.raises(InvalidArgumentError, match="4096 actions"):
        trials.walk(walker, [0] * 16, 1, standing)


def test_learning_in_the_sim_names_the_tripods_and_walks_the_hexapod(capsys, short_walks):
    code = cli.main(["learn", "--env", "sim", "--method", "model", "--body", "hexapod"])
    out = capsys.readouterr().out
    assert code == 0
    header = next(line for line in out.splitlines() if line.startswith("state "))
    assert header.split()[:3] == ["state", "tripod_a", "tripod_b"]
    assert "right" not in header and "left" not in header
    learnt = next(line for line in out.splitlines() if line.startswith("learnt: "))
    assert " 0 falls" in learnt and "0.0% in the air" in learnt
