"""README.md's Python examples run as they are written, and CI runs README's test command (the
figures in its prose come from the scripts and commands it names, not from these tests)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(), flags=re.DOTALL | re.MULTILINE)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("number", range(len(BLOCKS)))
def test_readme_example_runs(number, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[number], f"README.md python block {number + 1}", "exec"), {})


def test_ci_runs_readmes_test_command():
    (setup,) = re.findall(r"^## Set-up\n.*?^```bash\n(.*?)^```", README.read_text(), re.S | re.M)
    test_command = setup.splitlines()[1].split("#")[0].strip()
    assert test_command.startswith("pip install") and test_command.endswith("&& pytest")
    ci = (README.parent / ".ci" / "run").read_text()
    assert test_command.replace("pip install", "pip install -q") in ci
