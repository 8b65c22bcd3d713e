"""WalkerBatch (mjwalker.physics.batch): many bodies, each bit-identical to its own WalkerSim."""

import numpy as np
import pytest

from mjwalker.core.errors import InvalidArgumentError, PhysicsError
from mjwalker.lab import settings
from mjwalker.physics import sim
from mjwalker.physics.batch import WalkerBatch

VARIATIONS = [
    {},
    {"friction": 0.7, "slope": 3.0},
    {"joint_noise": 0.2},
    {"torso_mass_scale": 1.2, "kp_scale": 0.8},
    {"leg_mass_scale": 1.3, "timestep": 0.0005},
]
ACTIONS = np.random.default_rng(18).integers(4, size=(30, len(VARIATIONS)))


def run(batch: WalkerBatch) -> list:
    batch.reset(1)
    record = []
    for actions in ACTIONS:
        states, rewards = batch.go(actions)
        record.append(
            (
                states.tobytes(),
                rewards.tobytes(),
                batch.last.x_position.tobytes(),
                batch.last.fell.tobytes(),
            )
        )
        record.append(b"".join(w.data.qpos.tobytes() + w.data.qvel.tobytes() for w in batch.sims))
    return record


BATCH = {"seed": 9, "variations": VARIATIONS, "fall_penalty": 2}


@pytest.fixture(scope="module")
def threaded():
    """A batch of the VARIATIONS stepped on two threads through ACTIONS, and its record (two
    tests read it)."""
    with WalkerBatch(len(VARIATIONS), nthread=2, **BATCH) as batch:
        yield batch, run(batch)


def test_thread_count_never_changes_a_result(threaded):
    one = run(WalkerBatch(len(VARIATIONS), nthread=1, **BATCH))
    assert threaded[1] == one


def test_each_body_is_bit_identical_to_its_own_walkersim(threaded):
    batch, _ = threaded
    for i, variation in enumerate(VARIATIONS):
        walker = sim.WalkerSim(1, seed=batch.seeds[i], fall_penalty=2, **variation)
        steps = [walker.go(int(action)) for action in ACTIONS[:, i]]
        assert steps[-1] == (batch.states[i], batch.last.reward[i]) and len(steps) == len(ACTIONS)
        assert walker.data.qpos.tobytes() == batch.sims[i].data.qpos.tobytes()
        assert walker.last.x_position == batch.last.x_position[i]
        assert walker.last.energy == batch.last.energy[i]
        assert walker.last.slip == tuple(batch.last.slip[i])
    assert batch.last.dx.shape == (len(VARIATIONS),) and batch.last.fell.dtype == bool
    assert batch.last.slip.shape == (len(VARIATIONS), 2)


def test_the_reward_weights_reach_every_body():
    with WalkerBatch(2, nthread=1, seed=1, energy_cost_weight=0.1) as batch:
        batch.reset(7)
        _, rewards = batch.go([1, 1])  # a forward push each
    last = batch.last
    np.testing.assert_array_equal(last.reward_energy, -0.1 * last.energy)
    np.testing.assert_array_equal(rewards, last.dx + last.reward_fall + last.reward_energy)


def test_drawn_variations_and_random_starts_come_from_the_seed():
    rng = np.random.default_rng(2)
    variations = [settings.draw_variation(rng) for _ in range(3)]
    starts = [WalkerBatch(3, nthread=1, seed=5, variations=variations) for _ in "ab"]
    assert starts[0].seeds == starts[1].seeds
    assert starts[0].reset("random").tolist() == starts[1].reset("random").tolist()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: WalkerBatch(0), "n must be"),
        (lambda: WalkerBatch(2, variations=[{}]), "variations has 1 entries for 2 bodies"),
        (lambda: WalkerBatch(2, variations=[{}, {"friction": -1}]), r"^body 1: friction"),
        (lambda: WalkerBatch(2, nthread=1).go([0, 7]), r"^body 1: action"),
        (lambda: WalkerBatch(2, nthread=1).go([0]), "actions has 1 entries for 2 bodies"),
        (lambda: WalkerBatch(2, nthread=1).reset([1, 99]), r"^body 1: state"),
    ],
)
def test_bad_input_is_one_line_naming_the_body(make, message):
    with pytest.raises(InvalidArgumentError, match=message) as error:
        make()
    assert "\n" not in str(error.value)


def test_a_fault_names_its_body_and_the_others_act(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    batch = WalkerBatch(3, nthread=2)
    batch.reset(1)
    batch.sims[2].data.qvel[:] = np.nan
    with pytest.raises(PhysicsError, match=r"^body 2: MuJoCo warned"):
        batch.go([1, 1, 1])
    assert [w.last.next_state for w in batch.sims[:2]] == [2, 2]


def test_parked_bodies_hold_no_data_and_rebuild_it_bit_for_bit():
    """Between calls a body keeps no MjData: its data, rebuilt when read, is the data of its
    own WalkerSim, contacts, sensors and warm start included."""
    batch = WalkerBatch(len(VARIATIONS), nthread=2, seed=3, variations=VARIATIONS)
    batch.reset(1)
    assert all(body.parked for body in batch.sims)
    for actions in ACTIONS[:12]:
        batch.go(actions)
    assert all(body.parked for body in batch.sims)
    for i, variation in enumerate(VARIATIONS):
        walker = sim.WalkerSim(1, seed=batch.seeds[i], **variation)
        for action in ACTIONS[:12, i]:
            walker.go(int(action))
        rebuilt, own = batch.sims[i].data, walker.data
        assert not batch.sims[i].parked  # reading data gives it one of its own
        for name in ("qpos", "qvel", "qacc_warmstart", "ctrl", "sensordata", "xpos", "time"):
            assert (
                np.asarray(getattr(rebuilt, name)).tobytes()
                == np.asarray(getattr(own, name)).tobytes()
            ), name
        assert rebuilt.ncon == own.ncon
        assert rebuilt.contact.geom[: own.ncon].tolist() == own.contact.geom[: own.ncon].tolist()
        batch.sims[i].go(1)  # and acts on as its twin does
        assert batch.sims[i].go(0) == (walker.go(1), walker.go(0))[1]


def test_bodies_of_one_settings_share_a_model_until_one_is_configured():
    batch = WalkerBatch(4, nthread=2, seed=6, variations=[{}, {}, {"slope": 2.0}, {}])
    models = [body.model for body in batch.sims]
    assert models[0] is models[1] is models[3] and models[2] is not models[0]
    batch.sims[1].configure(slope=-3.0)  # its own model now; the others keep theirs
    assert batch.sims[1].model is not models[0] and batch.sims[0].model.opt.gravity[0] == 0.0
    batch.reset(1)
    states, rewards = batch.go([1, 1, 1, 1])
    for i, changes in enumerate([{}, {"slope": -3.0}, {"slope": 2.0}, {}]):
        walker = sim.WalkerSim(1, seed=batch.seeds[i], **changes)
        assert walker.go(1) == (states[i], rewards[i])
