import os

# The one place tests pick the GL backend: before any test module imports mujoco, which fixes its
# backend at import, headless EGL.
os.environ.setdefault("MUJOCO_GL", "egl")

from functools import partial

import pytest
from hypothesis import settings

# CI runs the same examples every time (a failure there must reproduce); local runs explore anew.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


# The modules whose tests take longest (pytest --durations), run first: pytest-xdist hands out
# work in collection order, so that a long module collected last (alphabetically) would keep one
# worker busy while the other waits.
SLOW_FIRST = ["test_warp", "test_viewer", "test_notebook", "test_hexapod", "test_browser",
              "test_web", "test_scripts", "test_fidelity", "test_learning"]  # fmt: skip


def pytest_collection_modifyitems(items):
    """Under pytest-xdist (pyproject's addopts: -n auto --dist loadgroup), the tests that share a
    module-scoped fixture run on one worker, so that the fixture (a walk, a check, a probe) is
    built once rather than once a worker; the other tests go to whichever worker is free, the
    slowest modules' first (SLOW_FIRST)."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        defs = getattr(info, "name2fixturedefs", {}) if info is not None else {}
        if any(d.scope == "module" for chain in defs.values() for d in chain):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))

    def rank(item) -> int:
        module = item.nodeid.split("::")[0].rsplit("/", 1)[-1].removesuffix(".py")
        return SLOW_FIRST.index(module) if module in SLOW_FIRST else len(SLOW_FIRST)

    items.sort(key=rank)  # stable: each module's tests keep their order


@pytest.fixture
def short_walks(monkeypatch):
    """Learning in the sim (``learn --env sim``, the demo) walks the learnt gait and the table's
    one 8-step cycle each to measure them, not EVALUATION_STEPS' ten: for the tests of what the
    commands learn, record and say, which read no walk's figures."""
    from mjwalker.app import learning

    shortened = partial(learning.learn_in_sim, evaluation_steps=8)
    monkeypatch.setattr(learning, "learn_in_sim", shortened)
