"""The package's layers: a module imports only from its own layer or those below it, so no import
runs back up and there is no cycle between layers (docs/interfaces.md: Python)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "mjwalker"
LAYERS = ["core", "lab", "bodies", "physics", "warp", "clients", "course", "app"]


def imported(path: Path) -> list[str]:
    """The mjwalker modules ``path`` imports, at its top or inside functions."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append(node.module)
        elif isinstance(node, ast.Import):
            found.extend(alias.name for alias in node.names)
    return [name for name in found if name.startswith("mjwalker.")]


def test_every_module_is_in_a_layer():
    assert sorted(
        p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"
    ) == sorted(LAYERS)
    assert {p.name for p in PACKAGE.glob("*.py")} == {"__init__.py", "__main__.py"}


@pytest.mark.parametrize("layer", LAYERS)
def test_no_import_runs_back_up(layer):
    allowed = set(LAYERS[: LAYERS.index(layer) + 1])
    for path in sorted((PACKAGE / layer).glob("*.py")):
        upward = [name for name in imported(path) if name.split(".")[1] not in allowed]
        assert not upward, f"{path.relative_to(PACKAGE)} imports {upward}"
