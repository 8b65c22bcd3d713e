import json
import subprocess
import sys

import pytest

from mjwalker import cli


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
    assert len(payload["Q"]) == 16 and all(len(row) == 4 for row in payload["Q"])
    assert payload["reward_per_step"] == pytest.approx(payload["optimal_reward_per_step"])
    from mjwalker.files import read_policy

    assert read_policy(out_file).tolist() == payload["policy"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["solve", "--gamma", "1"], "gamma must be in (0, 1)"),
        (["solve", "--gamma", "x"], "not a float"),
        (["solve", "--reward", "fast"], "unknown reward preset"),
        (["solve", "--reward", "missing.json"], "not found"),
        (["solve", "--start", "16"], "state must be in 0..15"),
        (["learn", "--eta", "0"], "eta must be in (0, 1]"),
        (["learn", "--epsilon", "1.5"], "epsilon must be in [0, 1]"),
        (["learn", "--steps", "0"], "steps must be in >= 1"),
        (["learn", "--seed", "-3"], "seed must be in >= 0"),
        (["walk-backwards"], "invalid choice"),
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


def test_module_entry_point_runs_without_traceback():
    result = subprocess.run(
        [sys.executable, "-m", "mjwalker", "solve", "--gamma", "2"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2 and result.stderr.count("\n") == 1


def test_demo_writes_what_it_says(capsys, tmp_path):
    code, out, _ = run(capsys, "demo", "--out-dir", str(tmp_path))
    assert code == 0
    for name in ("policy.json", "gait.png"):
        assert (tmp_path / name).is_file() and str(tmp_path / name) in out


def test_learn_in_the_sim_by_model_identification(capsys, tmp_path):
    out_file = tmp_path / "sim.json"
    code, out, _ = run(
        capsys, "learn", "--env", "sim", "--method", "model", "--out", str(out_file), "--json"
    )
    payload = json.loads(out)
    assert code == 0 and payload["transitions"] <= 128 and payload["wall_s"] > 0
    assert payload["speed_ratio"] >= 0.9 and payload["falls"] == 0
    assert payload["differences"]["transitions"] == []
    code, out, _ = run(capsys, "walk", "--policy", str(out_file), "--json")
    assert code == 0 and json.loads(out)["speed"] == pytest.approx(payload["speed"], rel=0.05)


def test_learn_in_the_sim_by_q_learning_reports_transitions(capsys):
    code, out, _ = run(capsys, "learn", "--env", "sim", "--steps", "200", "--seed", "0", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["method"] == "q" and payload["transitions"] == 200
    assert len(payload["Q"]) == 16 and payload["q0"] == 1.0 and payload["epsilon"] == 0.1


def test_model_method_needs_the_sim(capsys):
    code, _, err = run(capsys, "learn", "--method", "model")
    assert code == 2 and "--env sim" in err
