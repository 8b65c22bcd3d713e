"""The scripts in scripts/, run on tiny settings."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjwalker.physics.sim import WalkerSim

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def test_experiments_run_end_to_end_on_tiny_settings(tmp_path):
    subprocess.run(
        [
            *(sys.executable, str(SCRIPTS / "experiments.py"), "--quick"),
            *("--threads", "2", "--out", str(tmp_path)),
        ],
        check=True,
        capture_output=True,
    )
    for name in (
        "learning_curves.png",
        "learning_curves.csv",
        "epsilon.csv",
        "simplest_rewards.csv",
        "pruned_rewards.csv",
        "fastest_policy.json",
        "reward_weights.csv",
        "energy_weight.png",
        "summary.md",
        *(f"{spec}-quick.db" for spec in ("epsilon", "energy", "flight")),  # the specs' runs
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = (tmp_path / "summary.md").read_text()
    assert "| epsilon | table | sim, q0 = 0 | sim, q0 = 1 |" in summary
    assert "simplest reward" in summary and "Pruning the walk preset" in summary


# One test a script, so that pytest-xdist's workers can run them side by side.
@pytest.mark.parametrize("script", ["bench.py", "bench_learning.py", "bench_clients.py"])
def test_benchmarks_run_on_tiny_settings(tmp_path, script):
    out = tmp_path / f"{script}.json"
    result = subprocess.run(
        [sys.executable, str(SCRIPTS / script), "--quick", "--json", str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    assert "target" in result.stdout and out.stat().st_size > 0, script
    if script == "bench.py":
        figures = json.loads(out.read_text())
        assert {"sim loop: go() vs raw mj_step", "rendering: lean vs default"} <= set(figures)


def load_script(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_short_soak_is_healthy(tmp_path):
    report_path = tmp_path / "soak.json"
    subprocess.run(
        [sys.executable, str(SCRIPTS / "soak.py"), "--steps", "200", "--json", report_path],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    report = json.loads(report_path.read_text())
    assert report["steps"] == 200 and report["faults"] == report["warnings"] == 0
    # 177 of the 200 here; the floor is 62.5% of the steps, as 250 of 400 was
    assert report["non_fall_agree"] == report["non_fall_steps"] > 125
    assert report["falls"] > 0  # random actions do fall, and the sim reports it


def test_soak_counts_the_faults_and_warnings_it_meets(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder on warnings
    walker = WalkerSim()
    go = walker.go

    def go_breaking_on_the_30th(action):
        if go_breaking_on_the_30th.calls == 30:
            walker.data.qvel[:] = np.nan  # MuJoCo warns mjWARN_BADQVEL on the next step
        go_breaking_on_the_30th.calls += 1
        return go(action)

    go_breaking_on_the_30th.calls = 0
    walker.go = go_breaking_on_the_30th
    report = load_script("soak").soak(100, seed=0, walker=walker)
    assert report["faults"] == 1 and report["warnings"] >= 1
    assert list(report["fault_messages"]) == [
        "MuJoCo warned mjWARN_BADQVEL: reset() the sim; if it recurs, use a shorter timestep or "
        "gentler gains in the model"
    ]
    assert report["agree"] == 99  # every other transition went on after the reset
