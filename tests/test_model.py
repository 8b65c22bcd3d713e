"""The MJCF model itself (models/), checked the MuJoCo Menagerie way."""

import subprocess
import sys
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjwalker.bodies.biped import BIPED
from mjwalker.bodies.layout import model_dir
from mjwalker.core.errors import ModelNotFoundError
from mjwalker.lab import poses
from mjwalker.physics.measure import Body
from mjwalker.physics.model import gravity, load_model


@pytest.fixture
def model():
    return load_model()


def test_model_compiles_with_named_elements_radians_and_implicitfast(model):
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


def warnings_raised(data) -> list[str]:
    return [mujoco.mjtWarning(i).name for i in np.flatnonzero(data.warning.number)]


def test_random_controls_over_every_actuator_range_raise_no_warning(model, tmp_path, monkeypatch):
    """Menagerie's model test: from every keyframe, step with random controls drawn over each
    actuator's full ctrlrange (and with each actuator at both ends), and fail on any warning."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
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
            assert not warnings_raised(data), (
                f"keyframe {model.key(key).name}: MuJoCo warned {', '.join(warnings_raised(data))}"
            )


def test_home_keyframe_stands_in_state_3(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    walker_body = Body(model, data, BIPED)
    assert poses.discretise(walker_body.joint_angles()) == 3
    np.testing.assert_allclose(walker_body.foot_heights(), 0.0, atol=2e-3)
    # STAND_HEIGHT is the hip's height over the centre of a down leg's foot
    foot_centres = walker_body.foot_heights() + poses.FOOT_RADIUS
    np.testing.assert_allclose(walker_body.torso_z() - foot_centres, poses.STAND_HEIGHT, atol=2e-3)


def test_missing_model_is_a_clear_error(tmp_path):
    with pytest.raises(ModelNotFoundError, match="not found"):
        load_model(tmp_path / "nope.xml")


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


def test_every_measurement_is_a_named_sensor(model):
    assert [model.sensor(i).name for i in range(model.nsensor)] == BIPED.sensors
    assert all(model.site(i).name for i in range(model.nsite))
    assert (model.site_group == 5).all()  # hidden in pictures: renders stay as they were


def without_sensors(tmp_path: Path) -> mujoco.MjModel:
    folder = tmp_path / "models"
    folder.mkdir()
    for name in ("scene.xml", "walker.xml"):
        text = (model_dir() / name).read_text()
        start, end = text.find("<sensor>"), text.find("</sensor>")
        if start >= 0:
            text = text[:start] + text[end + len("</sensor>") :]
        (folder / name).write_text(text)
    return mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))


def test_sensors_leave_the_physics_bit_identical(model, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bare = without_sensors(tmp_path)
    assert bare.nsensor == 0 and bare.nq == model.nq
    low, high = model.actuator_ctrlrange.T
    controls = np.random.default_rng(1).uniform(low, high, (100, model.nu))
    ends = []
    for m in (model, bare):
        data = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, data, m.key("home").id)
        for ctrl in controls:
            data.ctrl[:] = ctrl
            mujoco.mj_step(m, data, 20)
        ends.append((data.qpos.tobytes(), data.qvel.tobytes(), data.qacc_warmstart.tobytes()))
    assert ends[0] == ends[1]


def test_body_reads_its_sensors(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, 500)  # stand still on both feet
    walker_body = Body(model, data, BIPED)
    # Both feet carry the body's weight, shared between them.
    weight = float(model.body_mass.sum()) * gravity(model)
    np.testing.assert_allclose(walker_body.foot_forces().sum(), weight, rtol=0.02)
    assert walker_body.actuator_forces().tobytes() == data.actuator_force.tobytes()
    np.testing.assert_allclose(walker_body.sensor("torso_linvel"), 0.0, atol=1e-3)  # at rest
    # One step behind qpos: the sensors describe the state the last step started from.
    mujoco.mj_forward(model, data)
    angles = [walker_body.sensor(f"{joint}_pos")[0] for joint in BIPED.joints]
    assert np.array(angles).tobytes() == walker_body.joint_angles().tobytes()
    assert walker_body.sensor("torso_pos")[0] == walker_body.x_position()
