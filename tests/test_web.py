"""The lab in a browser (mjwalker.app.web, web/): the exported data is current, and the page's
JavaScript (web/src/sim.js, lab.js, run in Node by web/test/parity.mjs, one process for the whole
module) gives Python's transitions, walks, control schedules, policies and gait names."""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from mjwalker.app import web
from mjwalker.bodies import registry
from mjwalker.lab import gaits, poses, solvers, table
from mjwalker.lab.settings import GAMMA, LAB_Q_SETTINGS, WALK_START

WEB = Path(__file__).resolve().parent.parent / "web"  # the checkout's page (tests run there)

NODE = shutil.which("node")
MUJOCO_JS = WEB / "node_modules" / "@mujoco" / "mujoco" / "mujoco.js"
needs_node = pytest.mark.skipif(
    NODE is None or not MUJOCO_JS.is_file(),
    reason="the page's JavaScript runs in Node 20 with web/node_modules: install nodejs and npm, "
    "then npm ci --prefix web",
)

WALK_STEPS = 80  # the biped's table walk (tests/test_browser.py walks 160 in Chromium)
CHECKED = ("biped", "hexapod", "dm_walker")  # every body of the lab's table, each 64 pairs
DX_TOLERANCE = 1e-9  # m
SEEDS = (0, 1)  # the JS Q-learning runs


def _rewards() -> list[tuple[np.ndarray, float]]:
    """Every preset and a few random matrices (some with ties: small integers), at some gammas."""
    rng = np.random.default_rng(28)
    cases = [(matrix, gamma) for matrix in table.REWARDS.values() for gamma in (GAMMA, 0.5, 0.99)]
    cases += [(rng.normal(size=(16, 4)), GAMMA) for _ in range(4)]
    cases += [(rng.integers(-1, 2, size=(16, 4)).astype(float), gamma) for gamma in (0.9, 0.3)]
    return cases


def _policies() -> list[tuple[list[int], int]]:
    rng = np.random.default_rng(6)
    known = [(named.policy.tolist(), named.start) for named in gaits.KNOWN_POLICIES]
    return known + [(rng.integers(0, 4, size=16).tolist(), int(rng.integers(16))) for _ in range(8)]


def _chunks() -> int:
    from mjwalker.physics.action import action_steps

    return action_steps(0.8, 0.001).chunks


def _request() -> dict:
    return {
        "bodies": {
            name: {"check": True, "walk": WALK_STEPS if name == "biped" else 0, "start": 1}
            for name in CHECKED
        },
        "schedules": list(CHECKED),
        "chunks": _chunks(),
        "solve": [{"rew": rew.tolist(), "gamma": gamma} for rew, gamma in _rewards()],
        "qlearning": [
            {
                "seed": seed,
                "steps": LAB_Q_SETTINGS.steps,
                "eta": LAB_Q_SETTINGS.eta,
                "epsilon": LAB_Q_SETTINGS.epsilon,
                "gamma": GAMMA,
                "reward": "walk",
            }
            for seed in SEEDS
        ],
        "name": _policies(),
    }


def _python_answers() -> dict:
    from mjwalker.physics import trials
    from mjwalker.physics.sim import WalkerSim

    answers = {}
    for name in CHECKED:
        walker = WalkerSim(body=name)
        answers[name] = {"check": trials.check(walker)}
    answers["biped"]["walk"] = trials.table_walk(steps=WALK_STEPS)  # from WALK_START
    return answers


@pytest.fixture(scope="module")
def answers(tmp_path_factory) -> tuple[dict, dict]:
    """The JavaScript lab's answers (one Node process) and Python's, computed meanwhile."""
    if NODE is None or not MUJOCO_JS.is_file():
        pytest.skip("no node or web/node_modules")
    request = tmp_path_factory.mktemp("web") / "request.json"
    request.write_text(json.dumps(_request()))
    with (
        request.open() as stdin,
        subprocess.Popen(
            [NODE, str(WEB / "test" / "parity.mjs")],
            stdin=stdin,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=WEB,
        ) as node,
    ):
        ours = _python_answers()  # while Node works
        out, err = node.communicate(timeout=300)
    assert node.returncode == 0, err
    return json.loads(out), ours


@pytest.fixture(scope="module")
def js(answers) -> dict:
    return answers[0]


@pytest.fixture(scope="module")
def py(answers) -> dict:
    return answers[1]


# -- the export ------------------------------------------------------------------------------


def test_the_committed_export_is_current(tmp_path):
    """web/data is what mjwalker web --export writes now: re-export it and compare bytes."""
    written = web.export(tmp_path)
    names = sorted(path.name for path in written)
    assert names == sorted(path.name for path in (WEB / "data").iterdir()), (
        "web/data is stale: run mjwalker web --export web/data"
    )
    for path in written:
        assert path.read_bytes() == (WEB / "data" / path.name).read_bytes(), (
            f"web/data/{path.name} is stale: run mjwalker web --export web/data"
        )


def test_the_export_holds_every_table_body_and_the_labs_definitions():
    data = json.loads((WEB / "data" / "lab.json").read_text())
    assert data["body_names"] == registry.table_bodies()
    assert data["table"]["trans"] == [list(row) for row in table.TRANS]
    assert data["rewards"]["walk"] == table.REWARDS["walk"].tolist()
    assert data["slides"]["skim"]["lift"] == poses.SLIDE_DESIGNS["skim"].lift
    biped = data["bodies"]["biped"]
    assert biped["state_targets"][5] == registry.get("biped").pose_targets((1, 1)).tolist()
    assert {g["name"] for g in data["gaits"]["known"]} == set(gaits.KNOWN_GAITS.values())


def test_the_compiled_models_are_the_ones_python_steps():
    """Each BODY.mjb loads (in Python) into the model WalkerSim steps, array for array."""
    import mujoco

    from mjwalker.physics.model import load_model

    for name in registry.table_bodies():
        exported = mujoco.MjModel.from_binary_path(str(WEB / "data" / f"{name}.mjb"))
        stepped = load_model(body=name)
        for field in ("body_mass", "geom_size", "geom_friction", "body_quat", "actuator_gainprm"):
            assert np.array_equal(getattr(exported, field), getattr(stepped, field)), (name, field)
        assert exported.opt.timestep == stepped.opt.timestep


# -- physics parity --------------------------------------------------------------------------------


@needs_node
@pytest.mark.parametrize("body", CHECKED)
def test_every_pair_from_rest_gives_pythons_transition(js, py, body):
    ours, theirs = py[body]["check"], js["bodies"][body]["check"]
    assert len(theirs) == len(ours) == 64
    for row, other in zip(ours, theirs, strict=True):
        pair = (row.state, row.action)
        assert (other["state"], other["action"]) == pair
        assert other["next_state"] == row.next_state, pair
        assert other["fell"] == row.fell, pair
        assert other["split"] == row.split, pair
        assert abs(other["dx"] - row.dx) <= DX_TOLERANCE, pair
        assert abs(other["reward"] - row.reward) <= DX_TOLERANCE, pair
        for name in ("energy", "flight", "peak_accel", "tilt", "y_position", "yaw"):
            assert other[name] == pytest.approx(getattr(row, name), rel=1e-9, abs=1e-9), (
                pair,
                name,
            )
        assert other["slip"] == pytest.approx(list(row.slip), rel=1e-9, abs=1e-9), pair


@needs_node
def test_the_tables_walk_covers_pythons_distance(js, py):
    ours, theirs = py["biped"]["walk"], js["bodies"]["biped"]["walk"]
    assert theirs["states"] == ours.states
    assert theirs["falls"] == ours.falls
    assert abs(theirs["distance"] - ours.distance) <= DX_TOLERANCE
    assert ours.steps == WALK_STEPS and ours.distance > 5  # it walks


@needs_node
@pytest.mark.parametrize("body", CHECKED)
def test_the_control_schedule_is_pythons(js, body):
    """sim.js's easing of every move, plain and as each slide design moves a sliding leg, is
    mjwalker.lab.poses.ease_schedule's, to the last bits of rounding."""
    plan = registry.get(body)
    shape = plan.legs[plan.groups[0][0]].shape
    chunks = _chunks()
    for move in js["schedules"][body]:
        start, end = move["start"], move["end"]
        expected = poses.ease_schedule(start, end, chunks, None, shape)
        np.testing.assert_allclose(move["plain"], expected, rtol=0, atol=1e-14)
        for name, design in poses.SLIDE_DESIGNS.items():
            expected = poses.ease_schedule(start, end, chunks, design, shape)
            np.testing.assert_allclose(move["slides"][name], expected, rtol=0, atol=1e-14)


# -- the lab without physics ----------------------------------------------------------------------


@needs_node
def test_the_table_and_its_moves_are_pythons(js):
    assert js["trans"] == [list(row) for row in table.TRANS]
    assert js["classify"] == [[move.name for move in row] for row in table.MOVES]


@needs_node
def test_policy_iteration_gives_the_identical_policy(js):
    cases = _rewards()
    assert len(js["solve"]) == len(cases)
    for policy, (rew, gamma) in zip(js["solve"], cases, strict=True):
        assert policy == solvers.policy_iteration(table.TRANS, rew, gamma).policy.tolist()


@needs_node
def test_seeded_q_learning_learns_a_gait_python_names(js):
    named = set(gaits.KNOWN_GAITS.values())
    for learnt in js["qlearning"]:
        gait = solvers.gait_cycle(learnt["policy"], table.TRANS, WALK_START)
        assert gaits.gait_name(gait) in named
        assert learnt["name"] == gaits.gait_name(gait)
        assert learnt["story"] == gaits.story(gait)


@needs_node
def test_gaits_are_named_as_python_names_them(js):
    for answer, (policy, start) in zip(js["name"], _policies(), strict=True):
        gait = solvers.gait_cycle(policy, table.TRANS, start)
        assert answer["cycle"] == gait.cycle
        assert answer["name"] == gaits.gait_name(gait)
        assert answer["story"] == gaits.story(gait)


@needs_node
def test_bad_input_is_refused_with_a_message(js):
    nan, epsilon = js["refused"]
    assert nan is not None and "NaN" in nan
    assert epsilon is not None and "epsilon" in epsilon


# -- the server and the command -----------------------------------------------------------------


def test_the_server_serves_the_page_on_localhost_only():
    httpd = web.server(0, WEB)
    host, port = httpd.server_address[:2]
    assert host == "127.0.0.1"
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/data/lab.json") as response:
            assert json.loads(response.read())["format"] == web.FORMAT
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/src/sim.js") as response:
            assert response.headers["Content-Type"].startswith("text/javascript")
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join()


def test_the_page_pins_the_mujoco_python_steps_and_three_exactly():
    import mujoco

    package = json.loads((WEB / "package.json").read_text())
    lock = json.loads((WEB / "package-lock.json").read_text())
    assert package["dependencies"] == {"@mujoco/mujoco": mujoco.__version__, "three": "0.187.0"}
    for name, version in package["dependencies"].items():
        assert lock["packages"][f"node_modules/{name}"]["version"] == version


def test_mjwalker_web_export_writes_the_data(tmp_path, capsys):
    from mjwalker.app import cli

    assert cli.main(["web", "--export", str(tmp_path / "data")]) == 0
    assert (tmp_path / "data" / "lab.json").read_bytes() == (WEB / "data" / "lab.json").read_bytes()
    assert "wrote" in capsys.readouterr().out
