"""The Python examples of README.md and of the docs' pages (docs/*.md) run as they are written,
and CI runs README's test command (the figures in their prose come from the scripts and commands
they name, not from these tests)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))


def python_blocks(page: Path) -> list[str]:
    """The page's fenced ```python blocks that start a line (indented ones are fragments)."""
    return re.findall(r"^```python\n(.*?)^```", page.read_text(), flags=re.DOTALL | re.MULTILINE)


EXAMPLES = [
    (page, number, block)
    for page in [README, *DOCS]
    for number, block in enumerate(python_blocks(page))
]


def test_readme_has_python_examples():
    assert len(python_blocks(README)) >= 1


def test_the_docs_have_python_examples():
    assert len(DOCS) >= 2 and sum(len(python_blocks(page)) for page in DOCS) >= 2


@pytest.mark.parametrize(
    ("page", "number", "block"),
    EXAMPLES,
    ids=[f"{page.relative_to(ROOT)}:{number + 1}" for page, number, _ in EXAMPLES],
)
def test_python_example_runs(page, number, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(block, f"{page.relative_to(ROOT)} python block {number + 1}", "exec"), {})


def test_ci_runs_readmes_test_command():
    (setup,) = re.findall(r"^## Set-up\n.*?^```bash\n(.*?)^```", README.read_text(), re.S | re.M)
    test_command = setup.splitlines()[1].split("#")[0].strip()
    assert test_command.startswith("pip install") and test_command.endswith("&& pytest")
    ci = (README.parent / ".ci" / "run").read_text()
    assert test_command.replace("pip install", "pip install -q") in ci
