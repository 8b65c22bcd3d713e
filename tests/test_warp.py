"""The Warp engine (mjwalker.warp) against the C engine, on Warp's CPU device.

Warp computes in float32, the C engine in float64, so the figures agree within tolerances, not
bit for bit (docs/warp.md: Tolerances). The module stays small, as CI compiles Warp's kernels
for the CPU device on a fresh machine: one model; fidelity's gait runs of three bodies (the
default body and two physics variations) on Warp (their 64 check pairs from rest as 192 bodies,
then their 80-action table walks as 3), while the C engine makes the same runs in a process
beside it; and one small learning run on each engine. Warp compiles each kernel
module once a process, the modules on all cores at once (mjwalker.warp.engine.preload). On a
shared 2-core machine the module took 51 s with a cold kernel cache (46 s by pytest's count)
and 17 s with a warm one (docs/warp.md: Kernel compilation).
"""

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np
import pytest

from mjwalker.app import cli
from mjwalker.core.errors import InvalidArgumentError
from mjwalker.lab.settings import SIM_Q_SETTINGS
from mjwalker.physics import trials, variations
from mjwalker.physics.variations import GaitRun
from mjwalker.warp import INSTALL, WarpBatch, available

needs_warp = pytest.mark.skipif(not available(), reason=INSTALL)

# m: the largest difference of one action's dx (from rest) between the engines: float32 holds
# them to about 1e-6 m (of dx up to 0.37 m)
DX_TOLERANCE = 1e-5
# m: the 80-action walk's distance (about 7 m)
WALK_TOLERANCE = 1e-4
WALK_ACTIONS = 80
# Physics variations of the default body (as fidelity draws them: lab.settings.VARIATION_RANGES),
# each at the default timestep, so that every world steps in one group.
VARIATIONS = [
    {"friction": 0.7, "torso_mass_scale": 1.25, "kp_scale": 0.8, "slope": 4.0},
    {"friction": 1.4, "leg_mass_scale": 0.75, "kp_scale": 1.2, "slope": -3.0, "joint_noise": 0.02},
]
BODIES = [{}, *VARIATIONS]
# fidelity's gait runs of the three bodies, each seeded (its reading noise) with its index
RUNS = [GaitRun(body, WALK_ACTIONS, seed=k) for k, body in enumerate(BODIES)]
# what variations.gait_figures gives of a run
FIGURES = {"check_agree", "walk_agree", "walk_steps", "falls", "speed", "distance_per_push"}


@pytest.fixture(scope="module")
def engines():
    """The runs on Warp (mjwalker.warp.gaits.gaits, fidelity --engine warp's) and on the C engine
    (gaits.on_the_c_engine: variations.gait_runs's, in full), the C engine's in a process beside
    this one once Warp has compiled its kernels (on the core Warp's CPU device leaves idle)."""
    from mjwalker.warp import gaits

    WarpBatch(1, device="cpu").close()  # Warp compiles its kernels first, on every core
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as aside:
        reference = aside.submit(gaits.on_the_c_engine, RUNS, 1)
        found = gaits.gaits(RUNS, device="cpu")
        return found, reference.result()


@needs_warp
def test_every_pair_from_rest_gives_the_c_engines_next_state_and_fall(engines):
    found, reference = engines
    rows, expected = found[0].rows, reference[0].rows
    assert [(row.state, row.action) for row in rows] == [(r.state, r.action) for r in expected]
    assert [row.next_state for row in rows] == [row.next_state for row in expected]
    assert [row.fell for row in rows] == [row.fell for row in expected]
    assert [row.expected for row in rows] == [row.expected for row in expected]
    dx = np.array([row.dx for row in expected])
    assert np.abs(np.array([row.dx for row in rows]) - dx).max() < DX_TOLERANCE
    # the action's physics figures, from float32 sensor logs: energy within 0.1 mJ of up to ~1 J
    energy = np.array([row.energy for row in expected])
    assert np.abs(np.array([row.energy for row in rows]) - energy).max() < 1e-4
    reward = np.array([row.reward for row in expected])
    assert np.abs(np.array([row.reward for row in rows]) - reward).max() < DX_TOLERANCE


@needs_warp
def test_each_variation_gives_its_walkersims_check(engines):
    found, reference = engines
    for k in range(1, len(BODIES)):
        rows, expected = found[k].rows, reference[k].rows
        assert [row.next_state for row in rows] == [row.next_state for row in expected], k
        assert [row.fell for row in rows] == [row.fell for row in expected], k
        dx = np.array([row.dx for row in expected])
        assert np.abs(np.array([row.dx for row in rows]) - dx).max() < DX_TOLERANCE, k


@needs_warp
def test_the_table_walk_covers_the_c_engines_distance(engines):
    found, reference = engines
    for k, gait in enumerate(reference):  # the default body, then each variation
        on_warp, walked = found[k].walked, gait.walked
        assert walked.steps == on_warp.steps == WALK_ACTIONS
        assert abs(on_warp.distance - walked.distance) < WALK_TOLERANCE, k
        assert on_warp.states == walked.states, k  # every state read, so its agreement
        assert on_warp.agree == walked.agree and on_warp.falls == walked.falls, k
        assert on_warp.forward_pushes == walked.forward_pushes, k
        assert abs(on_warp.sim_time - walked.sim_time) < 1e-9, k
    assert reference[0].walked.distance > 1.0  # it walked


@needs_warp
def test_fidelitys_runner_gives_each_variations_figures(engines):
    """fidelity --engine warp's figures of each variation (variations.gait_runs's): the check's
    agreement, the walk's agreement, steps and falls equal; its speed and distance a push
    within the walk's tolerance over its sim time and pushes."""
    found, reference = engines
    for k, gait in enumerate(reference):
        rows, walked, figures = gait.rows, gait.walked, found[k].figures()
        assert set(figures) == FIGURES, k
        assert figures["check_agree"] == trials.agreement(rows), k
        assert figures["walk_agree"] == walked.agree and figures["falls"] == walked.falls, k
        assert figures["walk_steps"] == walked.steps, k
        assert abs(figures["speed"] - walked.speed) < WALK_TOLERANCE / walked.sim_time, k
        per_push = WALK_TOLERANCE / walked.forward_pushes
        assert abs(figures["distance_per_push"] - walked.distance_per_push) < per_push, k


@needs_warp
def test_learning_on_warp_learns_as_on_the_c_engine(engines):
    """``learn_in_sim`` of 4 bodies on Warp's CPU device against the same run on the C engine:
    the same figures, of the same types; the same transitions seen (next states and falls are
    the C engine's, above), so the same policy, and Q within 1e-4: float32 moves each reward
    by about 1e-6, which could change the policy only where two actions' values tie to that
    (none does here). The learnt gait is walked on the C engine on both."""
    from mjwalker.app import learning

    q = replace(SIM_Q_SETTINGS, steps=32)
    runs = [
        learning.learn_in_sim(q_settings=q, seed=5, bodies=4, evaluation_steps=16, **engine)
        for engine in ({"engine": "warp", "device": "cpu"}, {})
    ]
    warp, c = (run.summary() for run in runs)
    assert warp.pop("engine") == "warp" and "engine" not in c
    assert {key: type(value) for key, value in warp.items()} == {
        key: type(value) for key, value in c.items()
    }
    assert warp["steps"] == c["steps"] == 32 and warp["bodies"] == 4
    assert runs[0].result.states.tolist() == runs[1].result.states.tolist()
    assert warp["policy"] == c["policy"] and warp["gait"] == c["gait"]
    assert np.abs(np.array(warp["Q"]) - np.array(c["Q"])).max() < 1e-4
    assert warp["speed"] == c["speed"]
    assert runs[0].record()["engine"] == "warp" and "engine" not in runs[1].record()


def test_learn_passes_the_engine_on(monkeypatch):
    """``learn --env sim --bodies 4 --engine warp --device cpu`` learns on Warp's CPU device;
    without --engine, on the C engine, called as before there were two."""
    from mjwalker.app import learning

    seen = []

    class Stop(Exception):
        pass

    def learn_in_sim(*args, **options):
        seen.append(options)
        raise Stop

    monkeypatch.setattr(learning, "learn_in_sim", learn_in_sim)
    argv = ["learn", "--env", "sim", "--bodies", "4", "--steps", "8", "--seed", "1"]
    if available():
        with pytest.raises(Stop):
            cli.main([*argv, "--engine", "warp", "--device", "cpu"])
        options = seen.pop()
        assert options["engine"] == "warp" and options["device"] == "cpu"
    with pytest.raises(Stop):
        cli.main(argv)
    assert "engine" not in seen[-1] and "device" not in seen[-1]


def test_the_engine_options_are_one_line_errors(capsys, monkeypatch):
    import mjwalker.warp.batch as batch

    code = cli.main(["learn", "--env", "sim", "--bodies", "2", "--device", "cpu"])
    assert code == 2
    assert (
        capsys.readouterr()
        .err.strip()
        .endswith("--device is for the Warp engine: add --engine warp")
    )
    code = cli.main(["learn", "--env", "sim", "--engine", "warp"])
    assert code == 2 and "add --bodies N" in capsys.readouterr().err
    monkeypatch.setattr(batch, "available", lambda: False)
    monkeypatch.setattr("mjwalker.warp.available", lambda: False)
    for argv in (["learn", "--env", "sim", "--bodies", "2"], ["fidelity"]):
        assert cli.main([*argv, "--engine", "warp"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.endswith(INSTALL), argv


@needs_warp
def test_a_device_warp_cannot_use_is_one_line(capfd):
    """A device Warp does not know, and (on a machine without a GPU) cuda: one line, exit 2,
    Warp's own native lines about the missing driver held back."""
    argv = ["learn", "--env", "sim", "--bodies", "2", "--engine", "warp", "--device"]

    def refused(device):
        code = cli.main([*argv, device])
        err = capfd.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1 and f"device {device!r}" in err, err

    refused("nowhere")  # first, so that the command is what starts Warp where nothing has
    import warp as wp

    if not wp.is_cuda_available():
        refused("cuda")


def test_fidelity_passes_the_warp_runner_on(monkeypatch, tmp_path):
    """``fidelity --engine warp --device cpu`` runs the variations by mjwalker.warp.gaits on
    the CPU device; without --engine, by the C engine (no runner)."""
    seen = []

    class Stop(Exception):
        pass

    def full(**options):
        seen.append(options)
        raise Stop

    monkeypatch.setattr(variations, "full", full)
    if available():
        with pytest.raises(Stop):
            cli.main(
                ["fidelity", "--engine", "warp", "--device", "cpu", "--out-dir", str(tmp_path)]
            )
        runner = seen.pop()["runner"]
        assert runner.func.__module__ == "mjwalker.warp.gaits" and runner.keywords == {
            "device": "cpu"
        }
    with pytest.raises(Stop):
        cli.main(["fidelity", "--out-dir", str(tmp_path)])
    assert "runner" not in seen.pop()


@needs_warp
def test_bad_arguments_are_one_line():
    with pytest.raises(InvalidArgumentError, match="device 'nowhere'"):
        WarpBatch(1, device="nowhere")


def test_without_the_extra_it_says_how_to_install_it(monkeypatch):
    import mjwalker.warp.batch as batch

    monkeypatch.setattr(batch, "available", lambda: False)
    with pytest.raises(InvalidArgumentError) as raised:
        WarpBatch(1, device="cpu")
    assert str(raised.value) == INSTALL
    assert INSTALL == 'the Warp engine needs MuJoCo Warp: pip install "mjwalker[gpu]"'


def test_a_sweeps_engine_warp_goes_to_the_learners(monkeypatch, tmp_path):
    """A spec's ``engine = "warp"`` (with ``device`` and, for learner q, ``bodies``) reaches
    learn_in_sim and fidelity's Warp runner (the numbers are theirs, tested above); runs
    without it are called as before; a key that does not fit is one line naming it."""
    from mjwalker.app import learning, sweep
    from mjwalker.core.errors import InvalidFileError
    from mjwalker.warp import gaits

    seen = []

    class Stop(Exception):
        pass

    def stop(*args, **options):
        seen.append((args, options))
        raise Stop

    monkeypatch.setattr(learning, "learn_in_sim", stop)
    monkeypatch.setattr(gaits, "gait_runs", stop)
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[[grid]]\nlearner = "q"\nengine = "warp"\ndevice = "cpu"\nbodies = 4\nseed = 1\n'
        '[[grid]]\nlearner = "variation"\nengine = "warp"\nfriction = 0.8\nseed = 2\n'
        '[[grid]]\nlearner = "q"\nseed = 3\n'
    )
    q_warp, variation_warp, q_c = sweep.load_spec(spec).runs
    for run in (q_warp, variation_warp, q_c):
        with pytest.raises(Stop):
            sweep.execute(run)
    (_, q), (walks, options), (_, c) = seen
    assert (q["engine"], q["device"], q["bodies"]) == ("warp", "cpu", 4)
    (walk,) = walks[0]
    assert walk.settings == {"friction": 0.8} and walk.seed == 2 and options["device"] is None
    assert not {"engine", "device", "bodies"} & set(c)
    for grid, said in (
        ('learner = "model"\nengine = "warp"', 'engine = "warp" is for learner q or variation'),
        ('learner = "q"\nengine = "warp"', "add bodies = N"),
        ('learner = "q"\ndevice = "cpu"', "device is for the Warp engine"),
        ('learner = "q"\nengine = "gpu"', "engine = 'gpu'"),
    ):
        spec.write_text(f"[[grid]]\n{grid}\n")
        with pytest.raises(InvalidFileError, match=said):
            sweep.load_spec(spec)
