import json
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def test_experiments_run_end_to_end_on_tiny_settings(tmp_path):
    subprocess.run(
        [sys.executable, str(SCRIPTS / "experiments.py"), "--quick", "--out", str(tmp_path)],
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
        "summary.md",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = (tmp_path / "summary.md").read_text()
    assert "| epsilon | table | sim, q0 = 0 | sim, q0 = 1 |" in summary
    assert "simplest reward" in summary and "Pruning the walk preset" in summary


def test_benchmarks_run_on_tiny_settings(tmp_path):
    for script in ("bench.py", "bench_learning.py"):
        out = tmp_path / f"{script}.json"
        result = subprocess.run(
            [sys.executable, str(SCRIPTS / script), "--quick", "--json", str(out)],
            check=True,
            capture_output=True,
            text=True,
        )
        assert "target" in result.stdout and out.stat().st_size > 0, script
    figures = json.loads((tmp_path / "bench.py.json").read_text())
    assert {"sim loop: go() vs raw mj_step", "rendering: lean vs default"} <= set(figures)
