"""constraints.txt, the known-good resolve README's test command installs, within pyproject's
bounds."""

from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

tomllib = pytest.importorskip("tomllib")  # Python 3.11+

ROOT = Path(__file__).resolve().parent.parent
TESTED_EXTRAS = ("test", "run-notebook", "browser", "gpu")  # what README's test command installs


def pins() -> dict[str, Requirement]:
    lines = (ROOT / "constraints.txt").read_text().splitlines()
    pinned = [Requirement(line) for line in lines if line and not line.startswith("#")]
    return {canonicalize_name(pin.name): pin for pin in pinned}


def declared() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    listed = project["dependencies"] + [r for name in TESTED_EXTRAS for r in extras[name]]
    return [r for r in map(Requirement, listed) if canonicalize_name(r.name) != "mjwalker"]


def pinned_version(pin: Requirement) -> str:
    (specifier,) = pin.specifier
    assert specifier.operator == "==", pin
    return specifier.version


def test_every_constraint_is_one_exact_version_for_the_python_it_was_resolved_on():
    for pin in pins().values():
        pinned_version(pin)
        assert pin.marker is not None and "python_version" in str(pin.marker), pin


def test_the_constraints_satisfy_pyprojects_bounds():
    pinned = pins()
    for requirement in declared():
        if requirement.marker is not None and not requirement.marker.evaluate({"extra": ""}):
            continue  # not for this Python (tomli before 3.11): nothing here installs it
        name = canonicalize_name(requirement.name)
        assert name in pinned, f"{name} is not in constraints.txt: refresh it"
        version = pinned_version(pinned[name])
        assert requirement.specifier.contains(version), (requirement, version)


def test_the_license_file_is_the_mit_license_pyproject_names():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    text = (ROOT / "LICENSE").read_text()
    assert project["license"] == "MIT" and text.startswith("MIT License\n")
    assert "Permission is hereby granted, free of charge" in text and 'PROVIDED "AS IS"' in text


def test_the_notebook_extra_opens_runs_and_converts_the_notebook():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    notebook = {
        canonicalize_name(Requirement(r).name) for r in extras["optional-dependencies"]["notebook"]
    }
    assert {
        "jupyterlab",
        "nbconvert",
        "mjwalker",
    } <= notebook  # mjwalker[run-notebook]: nbclient...
