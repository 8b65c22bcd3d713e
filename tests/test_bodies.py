"""Every registered body, by one set of tests (as MuJoCo Menagerie tests every model): it loads
with every element the sim reads, its servos hold it over each actuator's range without a MuJoCo
warning, it rests in each standing state and reads back that state, and the lab's checks hold as
its entry below says. A body is added by its module or pose map and one entry here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjwalker.app import cli
from mjwalker.bodies import registry
from mjwalker.bodies.layout import model_dir
from mjwalker.core.errors import InvalidArgumentError, InvalidModelError
from mjwalker.lab import table
from mjwalker.physics import trials
from mjwalker.physics.model import load_model
from mjwalker.physics.sim import WalkerSim


@dataclass(frozen=True)
class Entry:
    """What a body must do under the lab's checks from rest (``check``) and the table's walk."""

    agree: int  # of the 64 (state, action) pairs, those whose sim next state is the table's
    falls_as_table: bool  # exactly the table's 8 fall pairs fall
    walks: bool  # the table's 8-step walk goes forward, every transition as the table's


ENTRIES = {
    "biped": Entry(agree=64, falls_as_table=True, walks=True),
    "hexapod": Entry(agree=64, falls_as_table=True, walks=True),
    "dm_walker": Entry(agree=64, falls_as_table=True, walks=True),
}
TABLE_BODIES = registry.table_bodies()


def test_every_body_has_an_entry():
    assert sorted(TABLE_BODIES) == sorted(ENTRIES)
    assert set(registry.names()) == {*ENTRIES, "hexapod_legs"}


@pytest.mark.parametrize("name", registry.names())
def test_the_model_holds_the_body_and_its_servos_hold_each_actuators_range(name):
    plan = registry.get(name)
    model = load_model(body=name, textures=False)
    data = mujoco.MjData(model)
    assert model.nu == len(plan.joints) and model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    for actuator in plan.joints:
        joint = model.joint(actuator)
        low, high = joint.range if joint.limited[0] else (-1.0, 1.0)
        for target in (low, high, 0.5 * (low + high)):
            data.ctrl[model.actuator(actuator).id] = target
            mujoco.mj_step(model, data, 300)
            assert not data.warning.number.any(), (actuator, target)
            assert np.isfinite(data.qpos).all()
    gains = model.actuator_gainprm[:, 0]
    assert (gains > 0).all() and (model.actuator_biasprm[:, 1] == -gains).all()  # servos


@pytest.mark.parametrize("name", TABLE_BODIES)
def test_it_rests_in_each_standing_state_and_reads_it_back(name):
    walker = WalkerSim(body=name, seed=0)
    for state in table.STANDING_STATES:
        assert walker.reset(state) == state
        reading = walker.body.reading()
        assert walker.layout.discretise(reading.joint_angles) == state
        assert not reading.down and any(reading.foot_contacts), state


@pytest.fixture(scope="module", params=TABLE_BODIES)
def checked(request):
    walker = WalkerSim(body=request.param, seed=0)
    return request.param, trials.check(walker)


def test_the_check_from_rest_is_as_the_entry_says(checked):
    name, rows = checked
    entry = ENTRIES[name]
    assert trials.agreement(rows) == entry.agree
    assert trials.falls_as_table(rows) == entry.falls_as_table
    assert all(row.flight < 0.01 for row in rows), "a move in the air"


@pytest.mark.parametrize("name", TABLE_BODIES)
def test_the_table_walk_is_as_the_entry_says(name):
    walker = WalkerSim(body=name, seed=0)
    report = trials.walk_cycles(walker, trials.table_walk_policy(), 3, start=1)
    walks = report.distance > 0 and report.falls == 0 and report.agree == report.steps
    assert walks == ENTRIES[name].walks


# -- pose maps -------------------------------------------------------------------------------------

DM_WALKER = model_dir() / "dm_walker.toml"


def test_the_dm_walker_is_read_from_the_installed_package_not_copied():
    plan = registry.get("dm_walker")
    assert Path(plan.scene).parts[-3:] == ("dm_control", "suite", "walker.xml")
    assert not any("planar walker" in path.read_text() for path in model_dir().glob("*.xml"))
    model = load_model(body="dm_walker")
    assert model.opt.timestep == 0.001 and model.nu == 6
    assert model.actuator("right_ankle").gainprm[0] == 3000  # the map's own
    assert model.actuator("right_hip").gainprm[0] == load_model().actuator("right_hip").gainprm[0]
    thigh = model.geom("right_thigh")
    assert thigh.contype[0] == thigh.conaffinity[0] == 0  # only the feet and torso touch


def test_a_pose_map_file_is_a_body_everywhere(tmp_path):
    import gymnasium as gym

    from mjwalker.clients import dm
    from mjwalker.physics.batch import WalkerBatch

    mapped = _map(tmp_path)
    walker = WalkerSim(body=str(mapped), seed=0, state=1)
    assert walker.go(1)[0] == 2
    env = gym.make("mjwalker/WalkerSim-v0", body=str(mapped))
    assert env.reset(seed=0, options={"state": 1})[0] == 1
    assert env.step(1)[0] == 2
    environment = dm.load(seed=0, body=mapped, start_state=1)
    assert environment.reset().observation["joint_angles"].shape == (6,)
    with WalkerBatch(2, body=str(mapped), state=1, nthread=1) as batch:
        assert batch.go([1, 1])[0].tolist() == [2, 2]


def _map(folder: Path, replace: dict[str, str] | None = None) -> Path:
    """The shipped dm_walker map in ``folder``, its text changed as ``replace`` says."""
    text = DM_WALKER.read_text()
    for old, new in (replace or {}).items():
        assert old in text
        text = text.replace(old, new)
    path = folder / "mine.toml"
    path.write_text(text)
    return path


BAD_MAPS = {
    "unknown joint": ({'"right_knee"': '"right_kneee"'}, "no joint 'right_kneee'"),
    "angle out of range": (
        {"down_back = [0.1133, -0.3369": "down_back = [0.1133, 0.5"},
        "outside its range",
    ),
    "a leg without a foot": ({'foot = "right_foot"\n': ""}, "has no foot"),
    "unknown foot": ({'foot = "right_foot"': 'foot = "right_shoe"'}, "no foot geom 'right_shoe'"),
    "missing model": ({"dm_control:suite/walker.xml": "nowhere.xml"}, "not found"),
    "bad toml": ({"[fall]": "[fall"}, "not a TOML pose map"),
    "does not compile": ({"dm_control:suite/walker.xml": "broken.xml"}, "MuJoCo cannot load"),
}


@pytest.mark.parametrize("case", sorted(BAD_MAPS))
def test_a_bad_pose_map_is_one_line_and_exit_code_2(case, tmp_path, capsys):
    changes, message = BAD_MAPS[case]
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body></mujoco>")
    path = _map(tmp_path, changes)
    with pytest.raises((InvalidArgumentError, InvalidModelError), match=message):
        WalkerSim(body=str(path))
    assert _exit_code(["check", "--body", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and "Traceback" not in "\n".join(err)
    assert len(err) == 1 or err[0].startswith("usage:")  # argparse's one line follows its usage


def _exit_code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as stopped:  # argparse's own exit
        return int(stopped.code)


def test_a_missing_pose_map_is_one_line(tmp_path, capsys):
    assert _exit_code(["walk", "--body", str(tmp_path / "none.toml")]) == 2
    assert "pose map not found" in capsys.readouterr().err


@pytest.mark.parametrize("name", registry.names())
def test_a_pickled_sim_keeps_its_body_and_model_when_configured(name):
    import pickle

    restored = pickle.loads(pickle.dumps(WalkerSim(body=name, seed=0)))
    assert restored.layout == registry.get(name)
    nominal = restored._nominal
    restored.configure(fall_penalty=2.0)  # the same body: nothing to load again
    assert restored._nominal is nominal
