"""The command line (mjwalker.app.cli): options, JSON, one-line errors, files written."""

import json
import subprocess
import sys
from dataclasses import asdict, replace

import mujoco
import numpy as np
import pytest

import mjwalker
from mjwalker.app import cli
from mjwalker.core import files
from mjwalker.lab import table
from mjwalker.lab.settings import SimSettings


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json(capsys):
    code, out, _ = run(capsys, "solve", "--json")
    payload = json.loads(out)
    assert code == 0 and set(payload) >= {"policy", "value", "gamma", "cycle"}
    assert len(payload["policy"]) == 16 and len(payload["value"]) == 16
    assert len(payload["cycle"]) == 8 and payload["gamma"] == 0.9


def test_solve_report_shows_the_gait(capsys):
    code, out, _ = run(capsys, "solve", "--reward", "minimal")
    assert code == 0 and "gait cycle (4 steps" in out and "[==>]" in out


def test_learn_saves_a_policy_that_reads_back(capsys, tmp_path):
    out_file = tmp_path / "p.json"
    code, out, _ = run(capsys, "learn", "--seed", "0", "--out", str(out_file), "--json")
    payload = json.loads(out)
    assert code == 0 and payload["env"] == "table" and payload["steps"] == 10_000
    assert payload["eta"] == 0.5 and payload["epsilon"] == 0.3  # q_learning's defaults
    assert len(payload["Q"]) == 16 and all(len(row) == 4 for row in payload["Q"])
    assert payload["reward_per_step"] == pytest.approx(payload["optimal_reward_per_step"])
    assert files.read_policy(out_file).tolist() == payload["policy"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["solve", "--gamma", "1"], "gamma must be in (0, 1)"),
        (["solve", "--gamma", "x"], "not a number"),
        (["solve", "--reward", "fast"], "unknown reward preset"),
        (["solve", "--reward", "missing.json"], "not found"),
        (["solve", "--start", "16"], "state must be in 0..15"),
        (["learn", "--eta", "0"], "eta must be in (0, 1]"),
        (["learn", "--epsilon", "1.5"], "epsilon must be in [0, 1]"),
        (["learn", "--steps", "0"], "steps must be in 1..100000000"),
        (["learn", "--seed", "-3"], "seed must be >= 0, got -3"),
        (["learn", "--env", "sim", "--steps", "-5"], "steps must be in 1..100000000"),
        (["learn", "--q0", "inf"], "q0 must be in"),
        (["learn", "--method", "model"], "--method model learns from the sim: add --env sim"),
        (["learn", "--bodies", "2"], "--bodies is a sim option, unused on the table: add --env"),
        # sim settings on the table were once ignored without a word (issue 27)
        (
            [
                "learn",
                "--env",
                "table",
                "--fall-penalty",
                "5",
                "--body",
                "hexapod",
                "--slope",
                "10",
            ],
            "--fall-penalty, --body, --slope are sim options, unused on the table: add --env sim",
        ),
        (["learn", "--energy-cost-weight", "0"], "--energy-cost-weight is a sim option"),
        (["learn", "--threads", "2"], "--threads is a sim option, unused on the table"),
        (["learn", "--env", "sim", "--method", "model", "--bodies", "2"], "--bodies is for"),
        (["learn", "--env", "sim", "--bodies", "0"], "bodies must be in 1..1000"),
        (["learn", "--env", "sim", "--threads", "0"], "threads must be in 1..256"),
        (["walk-backwards"], "invalid choice"),
        (["walk", "--action-time", "0"], "action_time must be in (0, 10]"),
        (["walk", "--cycles", "0"], "cycles must be in 1..1000,"),
        (["walk", "--policy", "missing.json"], "policy file not found"),
        (["check", "--action-time", "-0.1"], "action_time must be in"),
        (["check", "--fall-penalty", "nan"], "fall_penalty must be in"),
        (["video", "--width", "0"], "width must be in 1..1280"),
        (["video", "--fps", "-1"], "fps must be in 1..240"),
        (["video", "--seconds", "0"], "seconds must be in"),
        (["video", "--seconds", "nan"], "seconds must be in"),
        (["view", "--seconds", "86401"], "seconds must be in (0, 86400]"),
        (["view", "--speed", "101"], "speed must be in [0.01, 100]"),
        # an empty output name once meant "write nothing" (learn exited 0) or the current folder
        (["learn", "--out", ""], "argument --out: the name is empty: name the file to write"),
        (["learn", "--plot", ""], "argument --plot: the name is empty"),
        (["solve", "--plot", ""], "argument --plot: the name is empty"),
        (["video", "--out", ""], "argument --out: the name is empty"),
        (["fidelity", "--out-dir", ""], "argument --out-dir: the name is empty: name the folder"),
        (["demo", "--out-dir", ""], "argument --out-dir: the name is empty: name the folder"),
        (["video", "--eta", "0.5"], "--eta: only with --learn"),
        (["video", "--learn", "--policy", "p.json"], "not allowed with argument --learn"),
        (["video", "--learn", "--steps", "100001"], "steps must be in 1..100000,"),
        (["view", "--learn", "--manual"], "--learn and --manual drive the robot each"),
        (["view", "--learn", "--policy", "p.json"], "not allowed with argument --learn"),
        (["view", "--eta", "0.5"], "--eta: only with --learn"),
        (["view", "--learn", "--steps", "100001"], "steps must be in 1..100000,"),
        (["view", "--learn", "--gamma", "1"], "gamma must be in (0, 1)"),
        (["view", "--skip", "100"], "--skip: only with --learn"),
        (["view", "--learn", "--skip", "0"], "skip must be in 1..100000,"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(capsys, argv, message):
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    _, err = capsys.readouterr()
    assert code == 2
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            ["learn", "--stpes", "5"],
            "mjwalker learn: error: unknown option --stpes; did you mean --steps? "
            "(see mjwalker learn --help)",
        ),
        (["learn", "--stpes=5"], "unknown option --stpes; did you mean --steps?"),
        (["learn", "--zzzzzz"], "mjwalker learn: error: unknown option --zzzzzz (see"),
        (["lern"], "mjwalker: error: unknown command 'lern'; did you mean learn? (see mjwalker"),
        (["learn", "--reward", "wlak"], "unknown reward preset 'wlak': use one of minimal, walk"),
        (["learn", "--reward", "wlak"], "16 rows of 4 numbers; did you mean walk?"),
        (["learn", "--env", "tabel"], "invalid choice: 'tabel'; did you mean table?"),
        (["walk", "--body", "hexapd"], "pose map file (.toml); did you mean hexapod?"),
        (["walk", "--slide", "swep"], "not 'swep'; did you mean sweep?"),
        (["--vesion"], "mjwalker: error: unknown option --vesion; did you mean --version? (see"),
    ],
)
def test_a_typo_gets_the_nearest_name_suggested(capsys, argv, line):
    try:
        code = cli.main(argv)
    except SystemExit as stop:
        code = stop.code
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and line in err


def test_a_walk_that_goes_nowhere_has_no_cost_of_transport(capsys, tmp_path):
    # action 3 everywhere swings a leg to and fro: 0.4 mm in two cycles, once "cost of
    # transport 1403.26 (26.7 J)"
    path = tmp_path / "still.json"
    path.write_text(json.dumps({"policy": [3] * 16}))
    code, out, _ = run(capsys, "walk", "--policy", str(path), "--cycles", "2")
    assert code == 0 and "\nno forward motion (26.7 J), 0.0% of the time in the air" in out
    assert "cost of transport" not in out


def test_a_policy_and_a_reward_file_are_named_where_swapped(capsys, tmp_path):
    policy, reward, csv = tmp_path / "p.json", tmp_path / "r.json", tmp_path / "r.csv"
    assert run(capsys, "learn", "--steps", "10", "--seed", "0", "--out", str(policy))[0] == 0
    reward.write_text(json.dumps(table.rewards("walk").tolist()))
    csv.write_text("\n".join(",".join(map(str, row)) for row in table.rewards("walk")))
    for argv, line in [
        (["solve", "--reward", policy], f"{policy} is a policy file (it has a policy), not a "),
        (["walk", "--policy", reward], f"{reward} is a reward matrix (16 rows of 4 numbers), "),
        (["walk", "--policy", csv], "and a .csv is read as a reward matrix: pass it as --reward"),
    ]:
        code, _, err = run(capsys, *map(str, argv))
        assert code == 2 and err.count("\n") == 1 and line in err


def help_of(capsys, command):
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    return capsys.readouterr().out


def sections(text):
    """The help's sections by their titles ("options", "lab", "physics", ...)."""
    found, title = {}, None
    for line in text.splitlines():
        if line and not line.startswith(" ") and line.endswith(":"):
            title = line[:-1]
            found[title] = ""
        elif title is not None:
            found[title] += line + "\n"
    return found


COMMANDS = ["solve", "learn", "check", "walk", "video", "view", "fidelity", "demo"]


@pytest.mark.parametrize("command", COMMANDS)
def test_each_commands_help_groups_its_options_and_shows_its_own_defaults(capsys, command):
    help_text = help_of(capsys, command)
    grouped = sections(help_text)
    assert grouped["options"].split() == [
        "-h,",
        "--help",
        "show",
        "this",
        "help",
        "message",
        "and",
        "exit",
    ]
    assert set(grouped) - {"usage: mjwalker " + command} <= {
        "options",
        "lab",
        "learning",
        "body",
        "physics",
        "output",
    }
    assert "hexapod_legs" not in help_text  # the commands take the lab's 16 states only
    if command in ("video", "view"):  # they learn in the sim only: once "10000 on the table"
        assert " on the table, " not in help_text and "(default: 3000)" in grouped["learning"]
    if command in ("check", "walk"):  # no exploration there: the seed draws the reading noise
        assert "random seed: the sim's --joint-noise" in grouped["learning"]
        assert "exploration" not in help_text
    if command != "solve" and command != "demo" and command != "fidelity":
        assert "--slope" in grouped["physics"] and "--body" in grouped["body"]


def test_learns_help_says_what_a_reward_does_in_the_sim(capsys):
    grouped = sections(help_of(capsys, "learn"))
    assert "Given with --env sim, each transition gets R[s, a] of the pair" in " ".join(
        grouped["lab"].split()
    )
    assert "(default: 10000 on the table, 3000 in the sim)" in " ".join(grouped["learning"].split())


def test_module_entry_point_runs_without_traceback():
    result = subprocess.run(
        [sys.executable, "-m", "mjwalker", "solve", "--gamma", "2"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2 and result.stderr.count("\n") == 1


def test_sim_settings_are_options_of_every_sim_command(capsys):
    code, out, _ = run(
        capsys, "check", "--fall-penalty", "0.5", "--action-time", "0.6", "--slope", "2", "--json"
    )
    payload = json.loads(out)
    assert code == 0 and payload["settings"] == asdict(
        SimSettings(action_time=0.6, fall_penalty=0.5, slope=2.0)
    )
    assert payload["action_time"] == 0.6
    falls = [row for row in payload["rows"] if row["fell"]]
    assert {row["move"] for row in falls} == {"fall"} and len(falls) == 8
    for command in ("learn", "walk", "video"):
        with pytest.raises(SystemExit):
            cli.main([command, "--help"])
        out = capsys.readouterr().out
        assert "--action-time" in out and "--fall-penalty" in out, command
        assert "--friction" in out and "--joint-noise" in out, command


def test_demo_writes_what_it_says(capsys, tmp_path, monkeypatch, short_walks):
    # Its learning, walks and films shortened (snapshot.py records the demo as shipped); its
    # check is the demo's own.
    from mjwalker.app import demo

    small = {"width": 160, "height": 120}
    lapse_film = replace(demo.DEMO_LAPSE_FILM, seconds=0.8, **small)
    monkeypatch.setattr(demo, "DEMO_SIM_Q", replace(demo.DEMO_SIM_Q, steps=100))
    monkeypatch.setattr(demo, "DEMO_LAPSE", replace(demo.DEMO_LAPSE, steps=12))
    monkeypatch.setattr(demo, "DEMO_LAPSE_FIRST", 1)
    monkeypatch.setattr(demo, "DEMO_CYCLES", 2)  # the walks on both bodies: 16 actions
    monkeypatch.setattr(demo, "DEMO_FILM", replace(demo.DEMO_FILM, seconds=1.6, **small))
    monkeypatch.setattr(demo, "DEMO_LAPSE_FILM", lapse_film)
    code, out, _ = run(capsys, "demo", "--out-dir", str(tmp_path))
    assert code == 0
    for name in (
        "policy.json",
        "gait.png",
        "policy_grid.png",
        "learning.png",
        "sim_policy.json",
        "walk.mp4",
        "learning.mp4",
    ):
        assert (tmp_path / name).stat().st_size > 0 and f"wrote {tmp_path / name}" in out
    assert "64/64 agree" in out and out.count("16/16 agree, 0 falls") == 2  # biped, hexapod
    assert len(files.read_policy(tmp_path / "sim_policy.json")) == 16


def test_learn_in_the_sim_by_model_identification(capsys, tmp_path):
    out_file = tmp_path / "sim.json"
    code, out, _ = run(
        capsys, "learn", "--env", "sim", "--method", "model", "--out", str(out_file), "--json"
    )
    payload = json.loads(out)
    assert code == 0 and payload["method"] == "model"
    assert 64 < payload["steps"] <= 128 and "transitions" not in payload and payload["wall_s"] > 0
    assert payload["speed_ratio"] == payload["speed"] / payload["table_walk_speed"]
    assert set(payload["differences"]) == {
        "transitions",
        "rewards_by_move",
        "walking_corrections",
    }
    code, out, _ = run(capsys, "walk", "--policy", str(out_file), "--json")
    assert code == 0 and json.loads(out)["speed"] == pytest.approx(payload["speed"], rel=0.05)


def test_learn_in_the_sim_by_q_learning_reports_its_settings(capsys, short_walks):
    code, out, _ = run(capsys, "learn", "--env", "sim", "--steps", "20", "--seed", "0", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["method"] == "q" and payload["steps"] == 20
    assert len(payload["Q"]) == 16
    assert (payload["eta"], payload["epsilon"], payload["epsilon_final"], payload["q0"]) == (
        0.3,
        0.1,
        0.0,
        1.0,
    )


RECORDED = {"seed", "gamma", "eta", "epsilon", "epsilon_final", "q0", "steps", "env", "body"}


def test_a_policy_file_records_how_to_learn_it_again(capsys, tmp_path):
    first, again = tmp_path / "first.json", tmp_path / "again.json"
    code, out, _ = run(capsys, "learn", "--steps", "500", "--out", str(first))
    seed = int(out.split("seed ", 1)[1].split(")", 1)[0])  # drawn, told and used: not "None"
    recorded = json.loads(first.read_text())
    assert code == 0 and recorded["seed"] == seed and set(recorded) >= RECORDED | {"settings"}
    assert (recorded["steps"], recorded["gamma"], recorded["eta"], recorded["q0"]) == (
        500,
        0.9,
        0.5,
        0.0,
    )
    assert recorded["body"] is recorded["settings"] is None  # the table has no body
    assert recorded["versions"] == {"mjwalker": mjwalker.__version__, "mujoco": mujoco.__version__}
    assert run(capsys, "learn", "--steps", "500", "--seed", str(seed), "--out", str(again))[0] == 0
    repeated = json.loads(again.read_text())
    assert (repeated["policy"], repeated["Q"]) == (recorded["policy"], recorded["Q"])


def test_a_policy_learnt_in_the_sim_records_the_body_and_the_settings(
    capsys, tmp_path, short_walks
):
    path = tmp_path / "sim.json"
    argv = ["learn", "--env", "sim", "--steps", "30", "--seed", "4", "--slope", "1"]
    code, out, _ = run(capsys, *argv, "--out", str(path))
    recorded = json.loads(path.read_text())
    assert code == 0 and ", seed 4\n" in out and set(recorded) >= RECORDED
    assert "walked continuously for 8 actions from state 1" in out  # the walk it measured
    assert recorded["method"] == "q" and recorded["body"] == "biped"
    assert recorded["settings"] == asdict(SimSettings(slope=1.0))
    assert (recorded["seed"], recorded["epsilon_final"], recorded["q0"]) == (4, 0.0, 1.0)


def test_a_reward_file_rewards_learning_in_the_sim_pair_by_pair(
    capsys, tmp_path, monkeypatch, short_walks
):
    # --reward with --env sim was refused ("--reward is the table's"); now each transition gets
    # R[s, a] of the pair the sim observed
    from mjwalker.physics.sim import WalkerSim

    reward = np.random.default_rng(0).uniform(-1, 1, (16, 4))
    path = tmp_path / "r.json"
    path.write_text(json.dumps(reward.tolist()))
    steps, go = [], WalkerSim.go

    def observed(self, action):
        state = self.state
        next_state, got = go(self, action)
        steps.append((state, action, got, self.last.reward_source, self.last.reward_sim))
        return next_state, got

    monkeypatch.setattr(WalkerSim, "go", observed)
    argv = ["learn", "--env", "sim", "--steps", "40", "--seed", "2", "--reward", str(path)]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and f", seed 2, rewarded by the table's reward {path}\n" in out
    assert len(steps) >= 40 and {source for *_, source, _ in steps} == {"table"}
    assert all(got == reward[state, action] for state, action, got, *_ in steps)
    assert any(got != sim for *_, got, _, sim in steps)  # the sim's own reward, kept apart


def test_without_a_reward_file_the_sim_rewards_as_before():
    from mjwalker.clients.envs import WalkerSimEnv

    env = WalkerSimEnv()
    env.reset(seed=0)
    for action in (0, 3, 1, 2):
        _, reward, *_, info = env.step(action)
        assert info["reward_source"] == "sim" and reward == info["reward_sim"]
        assert reward == info["reward_forward"] + info["reward_fall"]
    env.close()


def test_an_old_policy_file_without_the_record_still_reads(tmp_path):
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"format": files.POLICY_FORMAT, "policy": [1] * 16, "steps": 9}))
    assert files.read_policy(path).tolist() == [1] * 16


def test_interrupted_learning_saves_what_was_learnt(capsys, tmp_path, monkeypatch):
    calls = {"n": 0}
    original = table.Environment.go

    def go_then_interrupt(self, a):
        calls["n"] += 1
        if calls["n"] > 1234:
            raise KeyboardInterrupt
        return original(self, a)

    monkeypatch.setattr(table.Environment, "go", go_then_interrupt)
    out = tmp_path / "policy.json"
    out.write_text("an older file")
    code = cli.main(["learn", "--seed", "0", "--out", str(out)])
    _, err = capsys.readouterr()
    saved = json.loads(out.read_text())
    assert code == 130 and "after 1234 of 10000 steps" in err and str(out) in err
    assert saved["steps"] == 1234 and saved["interrupted"] and len(saved["policy"]) == 16
    assert [p.name for p in tmp_path.iterdir()] == ["policy.json"]  # no temporary left


def test_help_loads_no_physics():
    # the parser is built from mjwalker.lab.settings, which imports no MuJoCo: --help answers at
    # once
    code = (
        "import sys\n"
        "from mjwalker.app import cli\n"
        "for argv in (['--help'], ['--version'], *([name, '--help'] for name in cli.COMMANDS)):\n"
        "    try:\n"
        "        cli.main(argv)\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print('mujoco' in sys.modules, 'dm_control' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.splitlines()[-1] == "False False"


def test_version_names_mjwalker_and_the_mujoco_it_steps(capsys):
    import mujoco

    import mjwalker

    with pytest.raises(SystemExit) as ended:
        cli.main(["--version"])
    assert ended.value.code == 0
    assert (
        capsys.readouterr().out
        == f"mjwalker {mjwalker.__version__} (MuJoCo {mujoco.__version__})\n"
    )


def test_learn_with_bodies_gives_one_table_whatever_the_threads(capsys, short_walks):
    argv = ["learn", "--env", "sim", "--steps", "30", "--seed", "4", "--bodies", "3", "--json"]
    payloads = []
    for threads in ("1", "2"):
        code, out, _ = run(capsys, *argv, "--threads", threads)
        payloads.append(json.loads(out))
        assert code == 0
    one, two = payloads
    assert one["bodies"] == 3 and one["steps"] == 30 and one["Q"] == two["Q"]
    code, out, _ = run(capsys, "learn", "--env", "sim", "--steps", "30", "--seed", "4")
    assert code == 0 and "of 3 bodies" not in out


def test_the_json_of_a_walk_that_goes_nowhere_is_json(capsys, tmp_path):
    still = tmp_path / "still.json"
    files.write_policy(still, [3] * 16)  # swing the left leg forward, then nothing
    assert cli.main(["walk", "--policy", str(still), "--cycles", "1", "--json"]) == 0
    walked = json.loads(capsys.readouterr().out, parse_constant=pytest.fail)  # no NaN, Infinity
    assert walked["cost_of_transport"] is None and abs(walked["distance"]) < 1e-3
